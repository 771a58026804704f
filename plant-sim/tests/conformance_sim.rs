//! The simulated plant, as a separate process, passes the conformance check in both clocks.

mod common;

use common::{session_to, PlantProcess};
use plant_sim::conformance::{self, ConformanceOptions};
use protocol::Keys;

async fn conformance_with(extra: &[&str]) -> conformance::ConformanceReport {
    let plant = PlantProcess::start(extra);
    let session = session_to(&plant.endpoint).await;
    let options =
        ConformanceOptions { start: Some(vec![0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]), ..Default::default() };
    let report = tokio::task::spawn_blocking(move || conformance::run(&session, &Keys::default(), &options))
        .await
        .unwrap()
        .expect("conformance runs");
    println!("{report}");
    report
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_plant_passes_conformance() {
    let report = conformance_with(&[]).await;
    assert!(report.passed(), "{report}");
    assert!(report.checks.iter().any(|c| c.name == "bad_commands"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn realtime_plant_passes_conformance_and_its_watchdog_engages() {
    let report = conformance_with(&["--clock", "realtime"]).await;
    assert!(report.passed(), "{report}");
    let wd = report.checks.iter().find(|c| c.name == "watchdog").unwrap();
    assert!(wd.detail.contains("damped hold"), "{}", wd.detail);
}
