//! `reach up` stops every stage it started on SIGTERM as on Ctrl-C (SIGTERM once left six orphans).

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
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

#[test]
fn sigterm_stops_reach_up_and_every_stage() {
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
