//! The `planner` binary's command line. Being an integration test, this also makes `cargo nextest run
//! --workspace` build the binary, which the system tests in `reach/tests` start as a separate process (a
//! package without integration tests has its binary built by no test command).

use std::process::Command;

fn planner(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_planner")).args(args).output().unwrap()
}

#[test]
fn run_help_explains_the_service() {
    let out = planner(&["run", "--help"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("--connect"), "{help}");
}

#[test]
fn an_unknown_flag_is_a_clear_error() {
    let out = planner(&["run", "--no-such-flag"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--no-such-flag"), "{err}");
}
