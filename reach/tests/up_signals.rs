//! `reach up` stops every stage it started on SIGTERM as on Ctrl-C (SIGTERM once left six orphans), and
//! starts a stage that died again.

use std::io::{BufRead, BufReader, Lines};
use std::process::{Child, ChildStderr, Command, Stdio};
use std::time::{Duration, Instant};

/// Processes whose command line mentions `needle` (here: the test's own data directory).
fn processes_mentioning(needle: &str) -> Vec<u32> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else { continue };
        if let Ok(cmdline) = std::fs::read(entry.path().join("cmdline")) {
            if String::from_utf8_lossy(&cmdline).contains(needle) {
                found.push(pid);
            }
        }
    }
    found
}

/// `reach up` on a fresh data directory, once every stage is up: (the directory, its data directory's
/// path, the process, the rest of its stderr).
fn start_up() -> (tempfile::TempDir, String, Child, Lines<BufReader<ChildStderr>>) {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("data");
    let data = data.to_str().unwrap().to_string();
    let mut up = Command::new(env!("CARGO_BIN_EXE_reach"))
        .args(["up", "--listen", "tcp/127.0.0.1:0", "--data-dir", &data])
        .current_dir(reach::stages::workspace_root())
        .env("RUST_LOG", "warn")
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(up.stderr.take().unwrap()).lines();
    let ready = lines.by_ref().map_while(Result::ok).any(|l| l.contains("every stage is up"));
    assert!(ready, "reach up did not come up");
    (dir, data, up, lines)
}

#[test]
fn sigterm_stops_reach_up_and_every_stage() {
    let (_dir, data, mut up, lines) = start_up();
    // Keep draining its stderr, so that nothing it or a stage logs can block on a full pipe.
    std::thread::spawn(move || lines.for_each(drop));
    // The database is started with the data directory on its command line.
    assert!(!processes_mentioning(&data).is_empty(), "no stage mentions {data}");
    let status = Command::new("kill").args(["-TERM", &up.id().to_string()]).status().unwrap();
    assert!(status.success());
    let deadline = Instant::now() + Duration::from_secs(30);
    let exit = loop {
        if let Some(s) = up.try_wait().unwrap() {
            break s;
        }
        assert!(Instant::now() < deadline, "reach up ignored SIGTERM");
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(exit.success(), "reach up exited {exit:?} on SIGTERM");
    let deadline = Instant::now() + Duration::from_secs(10);
    while !processes_mentioning(&data).is_empty() {
        assert!(Instant::now() < deadline, "stages left running: {:?}", processes_mentioning(&data));
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The pid of the running process named `comm` whose command line mentions `needle`.
fn process_named(comm: &str, needle: &str) -> Option<u32> {
    processes_mentioning(needle)
        .into_iter()
        .find(|pid| std::fs::read_to_string(format!("/proc/{pid}/comm")).is_ok_and(|c| c.trim() == comm))
}

/// A stage that dies under `reach up` is logged and started again on its endpoint, where it rejoins the
/// mesh (its liveliness token is back, seen by an observer attached with `observer.json5`).
#[test]
fn a_stage_that_dies_is_started_again() {
    let (_dir, data, mut up, lines) = start_up();
    let (tx, rx) = std::sync::mpsc::channel::<String>();
    std::thread::spawn(move || {
        for l in lines.map_while(Result::ok) {
            let _ = tx.send(l);
        }
    });
    let first = process_named("planner", &data).expect("a planner process");
    assert!(Command::new("kill").args(["-KILL", &first.to_string()]).status().unwrap().success());

    let deadline = Instant::now() + Duration::from_secs(20);
    let logged = loop {
        match rx.recv_timeout(Duration::from_millis(100)) {
            Ok(l) if l.contains("planner exited") => break l,
            Ok(_) | Err(_) => assert!(Instant::now() < deadline, "no restart of the planner logged"),
        }
    };
    assert!(logged.contains("started again"), "{logged}");
    let second = process_named("planner", &data).expect("the planner was not started again");
    assert_ne!(first, second);

    // Back in the mesh: its token is seen through the launcher, where observers attach.
    let observer = std::path::Path::new(&data).join("access/observer.json5");
    let config = protocol::zenoh::Config::from_file(&observer).unwrap();
    let rt = tokio::runtime::Runtime::new().unwrap();
    rt.block_on(async {
        let session = protocol::zenoh::open(config).await.unwrap();
        let deadline = Instant::now() + Duration::from_secs(30);
        loop {
            let replies = session.liveliness().get("reach/alive/planner/**").await.unwrap();
            if replies.recv_async().await.is_ok_and(|r| r.result().is_ok()) {
                break;
            }
            assert!(Instant::now() < deadline, "the restarted planner's token never came back");
            tokio::time::sleep(Duration::from_millis(200)).await;
        }
        session.close().await.unwrap();
    });
    assert!(process_named("planner", &data) == Some(second), "the restarted planner died again");

    assert!(Command::new("kill").args(["-TERM", &up.id().to_string()]).status().unwrap().success());
    let deadline = Instant::now() + Duration::from_secs(30);
    while up.try_wait().unwrap().is_none() {
        assert!(Instant::now() < deadline, "reach up ignored SIGTERM");
        std::thread::sleep(Duration::from_millis(50));
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while !processes_mentioning(&data).is_empty() {
        assert!(Instant::now() < deadline, "stages left running: {:?}", processes_mentioning(&data));
        std::thread::sleep(Duration::from_millis(50));
    }
}
