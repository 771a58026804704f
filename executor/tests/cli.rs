//! The `executor` binary's command line. Being an integration test, this also makes `cargo nextest run
//! --workspace` build the binary, which the system tests in `reach/tests` start as a separate process (a
//! package without integration tests has its binary built by no test command: a CI run once started a
//! stale executor that did not know a new flag).

use std::process::Command;

fn executor(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_executor")).args(args).output().unwrap()
}

#[test]
fn run_help_lists_the_flags_a_deployment_sets() {
    let out = executor(&["run", "--help"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in ["--data-dir", "--connect", "--live-rate", "--rt-priority", "--low-latency-link"] {
        assert!(help.contains(flag), "`executor run --help` does not mention {flag}:\n{help}");
    }
}

#[test]
fn a_real_time_priority_outside_1_to_99_is_refused_before_anything_starts() {
    for bad in ["0", "100", "fifo"] {
        let out = executor(&["run", "--rt-priority", bad]);
        assert!(!out.status.success(), "--rt-priority {bad} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--rt-priority"), "--rt-priority {bad}: {err}");
    }
}
