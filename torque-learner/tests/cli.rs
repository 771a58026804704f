//! The `torque-learner` binary's command line. Being an integration test, this also makes `cargo nextest
//! run --workspace` build the binary, which `reach` starts as a separate process (a package without
//! integration tests has its binary built by no test command).

use std::process::Command;

fn learner(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_torque-learner")).args(args).output().unwrap()
}

#[test]
fn learn_help_explains_the_kappas() {
    let out = learner(&["learn", "--help"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let help = String::from_utf8_lossy(&out.stdout);
    for flag in ["--cmp", "--kappa"] {
        assert!(help.contains(flag), "`torque-learner learn --help` does not mention {flag}:\n{help}");
    }
}

#[test]
fn learn_without_a_cmp_names_the_missing_flag() {
    let out = learner(&["learn"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--cmp"), "{err}");
}
