//! `reach::record` (what `reach record` runs): every publication under reach/** during a run goes into one
//! MCAP file, one channel per key, each with its schema.

mod support;

use std::time::Duration;

use protocol::client::ExecutorClient;
use protocol::msg::executor::Controller;
use protocol::msg::executor::RunOptions;
use protocol::recording::McapFile;
use reach::experiment::run;
use reach::stages::workspace_root;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_run_is_recorded_with_a_schema_on_every_channel() {
    let (world, data) = support::world(&[]).await;
    support::store_short_reach(&world).await;

    let path = data.path().join("all.mcap");
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let (session, key, p) = (world.session.clone(), world.keys.everything(), path.clone());
    let recorder = tokio::spawn(async move {
        reach::record::record(&session, &key, &p, async {
            let _ = stop_rx.await;
        })
        .await
    });
    tokio::time::sleep(Duration::from_millis(200)).await;
    let exec = ExecutorClient::new(&world.session, &world.keys);
    let job = run(&exec, "short", 1.0, Controller::High, &RunOptions::default(), false).await.unwrap();
    tokio::time::sleep(Duration::from_millis(200)).await;
    stop_tx.send(()).unwrap();
    let report = recorder.await.unwrap().unwrap();
    eprintln!("{report:?}");
    assert!(job.tracking.is_some());

    let file = McapFile::open(&path).unwrap();
    let channels = file.channels().unwrap();
    let schema_of = |topic: &str| {
        channels.iter().find(|c| c.topic == topic).and_then(|c| c.schema_name.clone()).unwrap_or_default()
    };
    assert_eq!(schema_of(&world.keys.state()), "reach_msgs/msg/RobotState");
    assert_eq!(schema_of(&world.keys.command()), "reach_msgs/msg/RobotCommand");
    assert_eq!(schema_of(&world.keys.executor("tracking")), "reach_msgs/msg/TrackingSample");
    assert!(channels.iter().all(|c| c.schema_name.is_some()), "{channels:?}");
    // Every robot state of the 2 s run (lockstep, one per period) and its commands.
    let states = file.messages(&world.keys.state()).unwrap().len();
    let commands = file.messages(&world.keys.command()).unwrap().len();
    assert!(states >= 2000 && commands >= 2000, "{states} states, {commands} commands");
    assert_eq!(report.skipped, 0, "{report:?}");

    // The independent reader (Python `mcap` + `mcap-ros2-support`) decodes every message of every channel.
    let script = workspace_root().join("plant-sim/tests/python/check_mcap.py");
    let out =
        std::process::Command::new("python3").arg(script).arg(&path).output().expect(
            "python3 with mcap and mcap-ros2-support is required: pip install -r .ci/requirements.txt",
        );
    assert!(out.status.success(), "check_mcap.py: {}", String::from_utf8_lossy(&out.stderr));
    let seen: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for c in seen["channels"].as_array().unwrap() {
        let ours = channels.iter().find(|x| x.topic == c["topic"].as_str().unwrap()).unwrap();
        assert_eq!(c["decoded"].as_u64().unwrap() as usize, ours.messages, "{c}");
        assert!(c["schema_bytes"].as_u64().unwrap() > 0, "{c}");
    }
}

#[test]
fn a_recorder_that_reaches_no_deployment_fails_and_writes_nothing() {
    // Nobody listens on a released loopback port: what a recorder meets at a deployment with access control
    // when it has no credentials (every connection refused) as much as where none runs.
    let endpoint = protocol::session::LoopbackEndpoint::reserve().unwrap().to_string();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nothing.mcap");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_reach"))
        .args(["record", "--connect", &endpoint, "--duration", "30", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{stderr}");
    assert!(stderr.contains(&format!("nothing answered at {endpoint} within 5 s")), "{stderr}");
    assert!(stderr.contains("--zenoh-config <DATA_DIR>/access/observer.json5"), "{stderr}");
    assert!(!out.exists(), "an empty recording was written");
}
