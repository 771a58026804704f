//! Start/stop misuse against the real processes: stop without start, two starts, a bad name, guiding
//! without teach mode, and the plant killed mid-recording (stop still writes what was recorded and says
//! what happened).

#[path = "teaching/mod.rs"]
mod common;

use std::time::Duration;

use protocol::msg::robot::{ModeRequest, ModeStatus, RobotState};
use protocol::query::{get_json, QueryError};
use protocol::recording::McapFile;
use protocol::zenoh::Session;
use protocol::Keys;
use serde_json::{json, Value};

async fn query(session: &Session, key: &str, body: Option<Value>) -> Result<Value, QueryError> {
    match body {
        Some(b) => get_json(session, key, Some(("reach/Json", &b)), Duration::from_secs(60)).await,
        None => get_json::<(), _>(session, key, None, Duration::from_secs(60)).await,
    }
}

fn kind(r: Result<Value, QueryError>) -> (String, String) {
    let e = r.expect_err("an error reply");
    let reply = e.remote().unwrap_or_else(|| panic!("a remote error, got {e}"));
    (reply.kind.clone(), reply.error.clone())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn misuse_gets_clear_replies_and_loses_no_data() {
    let mut world = common::World::start().await;
    let s = &world.session;
    let keys = Keys::default();

    let (k, e) = kind(query(s, &keys.teach("stop"), None).await);
    assert_eq!(k, "bad_request");
    assert!(e.contains("not recording"), "{e}");
    let (k, e) = kind(query(s, &keys.teach("start"), Some(json!({"name": "../escape"}))).await);
    assert!(k == "bad_request" && e.contains("not valid"), "{k}: {e}");
    let (k, _) = kind(query(s, &keys.teach("start"), None).await);
    assert_eq!(k, "bad_request");
    // The human refuses to guide an arm that is not in teach mode.
    let (k, e) = kind(query(s, &keys.human("guide"), Some(json!({"movement": "reach-a"}))).await);
    assert!(k == "bad_request" && e.contains("teach mode"), "{k}: {e}");
    let (k, e) = kind(query(s, &keys.human("guide"), Some(json!({"movement": "nope"}))).await);
    assert!(k == "bad_request" && e.contains("no movement \"nope\""), "{k}: {e}");
    // A request may name only scenario files of the allowed directories: any other file is refused
    // unread (it once answered with a parse error quoting the file's first line).
    let secret = tempfile::NamedTempFile::new().unwrap();
    std::fs::write(secret.path(), "root:x:0:0:secret\n").unwrap();
    for file in [secret.path().to_str().unwrap(), "/etc/passwd", "scenarios/../Cargo.toml"] {
        let req = json!({"scenario": file, "movement": "reach-a"});
        let (k, e) = kind(query(s, &keys.human("guide"), Some(req)).await);
        assert!(k == "bad_request" && e.contains("scenario files are read only from"), "{file}: {k}: {e}");
        assert!(!e.contains("root:") && !e.contains("[workspace]"), "{file}: {e}");
    }

    // Put the arm at the start of reach-a, start, and start again.
    let scenario = plant_sim::human::Scenario::load(&common::default_scenario()).unwrap();
    let start_q = scenario.movement("reach-a").unwrap().points[0].clone();
    let reset = ModeRequest::reset(&start_q);
    let _: ModeStatus =
        get_json(s, &keys.mode(), Some(("reach/ModeRequest", &reset)), Duration::from_secs(5)).await.unwrap();
    query(s, &keys.teach("start"), Some(json!({"name": "cut-short"}))).await.unwrap();
    let (k, e) = kind(query(s, &keys.teach("start"), Some(json!({"name": "other"}))).await);
    assert!(k == "busy" && e.contains("already recording \"cut-short\""), "{k}: {e}");

    // Guide in the background; kill the plant once the recorder has 1500 states (1.2 s into the movement).
    let guide = {
        let s = s.clone();
        let key = keys.human("guide");
        tokio::spawn(async move { query(&s, &key, Some(json!({"movement": "reach-a"}))).await })
    };
    let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
    let recorded = loop {
        let st = query(s, &keys.teach("status"), None).await.unwrap();
        let n = st["samples"].as_u64().unwrap();
        if n >= 1500 {
            break n;
        }
        assert!(tokio::time::Instant::now() < deadline, "the recording does not progress: {st}");
        tokio::time::sleep(Duration::from_millis(2)).await;
    };
    world.plant.kill();
    let (k, e) = kind(guide.await.unwrap());
    assert!(k == "unavailable" && e.contains("robot is gone"), "{k}: {e}");
    // The recorder notices the silence, and stop still finalizes what it has.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    let st = query(s, &keys.teach("status"), None).await.unwrap();
    assert!(st["warnings"][0].as_str().unwrap().contains("stopped publishing"), "{st}");
    let stats = query(s, &keys.teach("stop"), None).await.unwrap();
    eprintln!("stop after the plant died: {stats}");
    let warnings: Vec<&str> =
        stats["warnings"].as_array().unwrap().iter().map(|w| w.as_str().unwrap()).collect();
    assert!(warnings.iter().any(|w| w.contains("stopped publishing")), "{warnings:?}");
    assert!(warnings.iter().any(|w| w.contains("could not switch the robot back to hold")), "{warnings:?}");
    assert!(stats["stored"].as_bool().unwrap());
    let raw = stats["raw_samples"].as_u64().unwrap();
    assert!(raw >= recorded, "{raw} < {recorded}");
    let file = McapFile::open(&world.data_dir.path().join("recordings/cut-short.mcap")).unwrap();
    assert_eq!(file.cdr_messages::<RobotState>("reach/robot/lwr/state").unwrap().len() as u64, raw);

    // Without a robot, start says so.
    let (k, e) = kind(query(s, &keys.teach("start"), Some(json!({"name": "no-robot"}))).await);
    assert!(k == "unavailable" && e.contains("robot"), "{k}: {e}");
    // And a name that exists is refused unless overwriting.
    let (k, e) = kind(query(s, &keys.teach("start"), Some(json!({"name": "cut-short"}))).await);
    assert!(k == "conflict" && e.contains("overwrite"), "{k}: {e}");
}
