//! `reach paper` as a user runs it: the binary starts every stage, runs the experiment and writes the
//! report; Table I's CSV has the paper's columns and labels, and the upper half meets the ratios.

use std::process::Command;

use protocol::session::free_loopback_endpoint;

#[test]
fn reach_paper_writes_table_one_beside_the_papers() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let root = reach::stages::workspace_root();
    let run = Command::new(env!("CARGO_BIN_EXE_reach"))
        .args([
            "paper",
            "--out",
            out.to_str().unwrap(),
            "--data-dir",
            dir.path().join("data").to_str().unwrap(),
        ])
        .args(["--listen", &free_loopback_endpoint()])
        .current_dir(&root)
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "reach paper failed: {}\n{stdout}", String::from_utf8_lossy(&run.stderr));
    eprintln!("{stdout}");
    let csv = std::fs::read_to_string(out.join("table1.csv")).unwrap();
    let paper = reach::report::PAPER_TABLE1;
    let header = |t: &str| t.lines().find(|l| l.starts_with("task,")).unwrap().to_string();
    assert_eq!(header(&csv), header(paper));
    // Task1/Task2: C_high, C_low at κ 1 and C_low + τ_ff at κ 1-3; Task12/Task21 at κ 1-3; mean and std each.
    assert_eq!(csv.lines().count(), 1 + 2 * (2 * 5 + 2 * 3));
    for label in [
        "Task1,C_high,1,mean",
        "Task2,C_low,1,std",
        "Task12,C_low+tau_ff,3,mean",
        "Task21,C_low+tau_ff,2,std",
    ] {
        assert!(csv.contains(label), "{label} missing");
    }
    for check in ["Task1: Σ C_low / Σ C_high", "Task2: Σ C_low / Σ (C_low + τ_ff) at κ = 1"] {
        let line = stdout.lines().find(|l| l.contains(check)).unwrap();
        assert!(line.ends_with("| ok |"), "{line}");
    }
    assert!(std::fs::read_to_string(out.join("table1.md")).unwrap().contains("(0.306)"));
}
