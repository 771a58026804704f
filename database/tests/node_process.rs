//! The database process over zenoh: put / get / list / delete, build jobs, motion-database queries,
//! automatic rebuilds, concurrent clients and clear errors — against the real binary and a real SQLite file.

use std::time::Duration;

use primitives::{Cmp, Dmp, DmpConfig, Regression};
use protocol::client::DbClient;
use protocol::msg::db::{
    BuildParameters, BuildRequest, BuildStatus, NearestRequest, NewCmp, NewDemonstration, Provenance,
};
use protocol::Keys;
use test_support::fixtures::min_jerk;
use test_support::process::Process;

fn start(dir: &std::path::Path) -> Process {
    let dir = dir.to_str().expect("a UTF-8 temporary directory");
    Process::start_listening("database", &["run", "--rebuild-debounce-ms", "100", "--data-dir", dir], &[])
}

/// A 2-DoF reach from `a` to `b` over 1 s with torques learned at κ = 1, 2, 3 (synthetic torques:
/// what a controller would need, here simply proportional to the acceleration plus an offset).
fn reach_cmp(a: [f64; 2], b: [f64; 2], via: f64) -> Cmp {
    let n = 201;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let q: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            let s = min_jerk(t);
            let bump = via * (std::f64::consts::PI * t).sin();
            vec![a[0] + (b[0] - a[0]) * s + bump, a[1] + (b[1] - a[1]) * s]
        })
        .collect();
    let config = DmpConfig::default();
    let (dmp, _) = Dmp::fit(&times, &q, &config, Regression::default()).unwrap();
    let mut cmp = Cmp::new(dmp);
    for kappa in [1.0, 2.0, 3.0] {
        let t: Vec<f64> = times.iter().map(|t| t * kappa).collect();
        let tau: Vec<Vec<f64>> = q.iter().map(|row| vec![5.0 + row[0] / kappa, -2.0 + row[1]]).collect();
        cmp.fit_torque(kappa, &t, &tau, &config, Regression::default()).unwrap();
    }
    cmp
}

fn new_cmp(name: &str, demo: &str, cmp: &Cmp) -> NewCmp {
    NewCmp {
        name: name.into(),
        provenance: Provenance::Demonstrated { demonstration: demo.into() },
        body: serde_json::to_value(cmp).unwrap(),
        time_scales: cmp.kappas(),
        fit_report: serde_json::json!({}),
    }
}

fn new_demo(name: &str, cmp: &Cmp) -> NewDemonstration {
    NewDemonstration {
        name: name.into(),
        metadata: serde_json::json!({"samples": 201}),
        recording: None,
        kinematic_dmp: serde_json::to_value(cmp.kinematic()).unwrap(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn database_process_serves_records_builds_and_queries() {
    let dir = tempfile::tempdir().unwrap();
    let db = start(dir.path());
    let session = test_support::session::connected_to(&[db.endpoint()]).await;
    let client = DbClient::new(&session, &Keys::default());
    protocol::session::wait_alive(&session, "reach/alive/database/**", Duration::from_secs(20))
        .await
        .unwrap();

    // Two reaches that share their middle (both pass near (0.5, 0.5)), like the paper's Fig. 4.
    let c1 = reach_cmp([0.0, 0.0], [1.0, 1.0], 0.0);
    let c2 = reach_cmp([0.0, 1.0], [1.0, 0.0], 0.0);
    for (name, c) in [("demo1", &c1), ("demo2", &c2)] {
        client.put_demonstration(new_demo(name, c), false).await.unwrap();
        client.put_cmp(new_cmp(&format!("{name}-cmp"), name, c), false).await.unwrap();
    }
    // Reading back gives the CMP exactly.
    let back: Cmp = serde_json::from_value(client.cmp("demo1-cmp").await.unwrap().body).unwrap();
    assert_eq!(back, c1);
    assert_eq!(client.demonstrations().await.unwrap().len(), 2);

    // Errors are clear: unknown names, duplicates, bodies that are not CMPs, wrong κ lists.
    let e = client.cmp("nope").await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unknown_id", "{e}");
    assert!(e.to_string().contains("nope"), "{e}");
    let e = client.put_cmp(new_cmp("demo1-cmp", "demo1", &c1), false).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "conflict", "{e}");
    let mut bad = new_cmp("bad", "demo1", &c1);
    bad.body = serde_json::json!({"weights": "no"});
    let e = client.put_cmp(bad, false).await.unwrap_err();
    assert!(e.to_string().contains("not a CMP"), "{e}");
    let mut bad = new_cmp("bad2", "demo1", &c1);
    bad.time_scales = vec![1.0];
    let e = client.put_cmp(bad, false).await.unwrap_err();
    assert!(e.to_string().contains("time_scales"), "{e}");
    let e = client.motion_info().await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unavailable", "{e}");

    // A build job: start returns at once, status reports it done.
    let req = BuildRequest::default();
    let job = client.build_and_wait(&req, Duration::from_secs(60)).await.unwrap();
    assert_eq!(job.status, BuildStatus::Ready, "{:?}", job.error);
    assert_eq!(job.time_scales, vec![1.0, 2.0, 3.0]);
    let info = client.motion_info().await.unwrap();
    assert_eq!(info.id, job.job);
    assert_eq!(info.dof, 2);
    assert_eq!(info.demonstrations, vec!["demo1-cmp", "demo2-cmp"]);
    assert!(info.staleness.added.is_empty());

    // Queries the planner needs.
    let deepest = info.levels;
    let level = client.level(None).await.unwrap();
    assert_eq!(level.level, deepest);
    for node in 0..level.nodes.len() {
        let out: f64 = level.edges.iter().filter(|e| e.from == node).map(|e| e.probability).sum();
        assert!(out == 0.0 || (out - 1.0).abs() < 1e-12, "node {node}: probabilities sum to {out}");
    }
    let start = client.endpoint("demo1-cmp", "start", deepest).await.unwrap();
    assert_eq!(start.node.representative, "start");
    // The node stores the exact start configuration (eq. 16 layout: q1, qd1, q2, qd2).
    assert!(start.node.state[0].abs() < 1e-3 && start.node.state[2].abs() < 1e-3, "{:?}", start.node.state);
    let near =
        client.nearest(deepest, &NearestRequest { state: None, q: Some(vec![1.0, 0.0]) }).await.unwrap();
    assert!(near.node.demonstrations.contains(&"demo2-cmp".to_string()), "{:?}", near.node);
    let e = client.endpoint("ghost", "start", deepest).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unknown_id");
    let e =
        client.nearest(deepest, &NearestRequest { state: Some(vec![0.0; 3]), q: None }).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "bad_request", "{e}");
    // Finite but absurd: refused, where the search once panicked and left the client an empty reply.
    let e =
        client.nearest(deepest, &NearestRequest { state: None, q: Some(vec![1e308; 2]) }).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "bad_request", "{e}");
    for bad in [
        BuildRequest {
            parameters: BuildParameters { sampling_interval_s: 1e-300, ..Default::default() },
            ..req.clone()
        },
        BuildRequest {
            parameters: BuildParameters { sampling_interval_s: 1e308, ..Default::default() },
            ..req.clone()
        },
    ] {
        let e = client.start_build(&bad).await.unwrap_err();
        let r = e.remote().unwrap();
        assert!(r.kind == "bad_request" && r.error.contains("sampling_interval_s"), "{e}");
    }
    let whole =
        motion_db::MotionDatabase::from_bytes(&client.motion_database_bytes().await.unwrap()).unwrap();
    assert_eq!(whole.level_count(), deepest);

    // Adding a CMP makes the database stale and triggers a rebuild.
    let c3 = reach_cmp([1.0, 1.0], [0.0, 0.5], 0.2);
    client.put_demonstration(new_demo("demo3", &c3), false).await.unwrap();
    client.put_cmp(new_cmp("demo3-cmp", "demo3", &c3), false).await.unwrap();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    loop {
        let i = client.motion_info().await.unwrap();
        if i.id != info.id {
            assert_eq!(i.demonstrations.len(), 3);
            break;
        }
        assert!(tokio::time::Instant::now() < deadline, "no rebuild after adding a CMP");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // A movement taught but not learned yet does not poison the library: the rebuild leaves it out, says
    // so, and keeps every κ of the learned ones.
    let before = client.motion_info().await.unwrap().id;
    let c4 = Cmp::new(reach_cmp([0.5, 0.0], [0.5, 1.0], 0.0).kinematic().clone());
    client.put_demonstration(new_demo("demo4", &c4), false).await.unwrap();
    client.put_cmp(new_cmp("demo4-cmp", "demo4", &c4), false).await.unwrap();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    let rebuilt = loop {
        let i = client.motion_info().await.unwrap();
        if i.id != before {
            break i;
        }
        assert!(tokio::time::Instant::now() < deadline, "no rebuild after adding an unlearned CMP");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(rebuilt.time_scales, vec![1.0, 2.0, 3.0]);
    assert_eq!(rebuilt.demonstrations.len(), 3, "{:?}", rebuilt.demonstrations);
    let job = client.build_status(rebuilt.id).await.unwrap();
    assert_eq!(job.left_out.len(), 1, "{job:?}");
    assert_eq!(job.left_out[0].name, "demo4-cmp");
    assert!(job.left_out[0].reason.contains("no torques"), "{job:?}");
    assert!(!job.cmps.contains(&"demo4-cmp".to_string()), "{job:?}");

    // Several concurrent clients: distinct names all land; the same name lands exactly once.
    let mut tasks = Vec::new();
    for i in 0..8 {
        let client = client.clone();
        let c = c1.clone();
        tasks.push(tokio::spawn(async move {
            let a = client.put_cmp(new_cmp(&format!("copy-{i}"), "demo1", &c), false).await.is_ok();
            let b = client.put_cmp(new_cmp("contested", "demo1", &c), false).await.is_ok();
            (a, b)
        }));
    }
    let mut distinct = 0;
    let mut contested = 0;
    for t in tasks {
        let (a, b) = t.await.unwrap();
        distinct += a as u32;
        contested += b as u32;
    }
    assert_eq!((distinct, contested), (8, 1));

    // Delete.
    client.delete_cmp("contested").await.unwrap();
    assert_eq!(client.cmp("contested").await.unwrap_err().remote().unwrap().kind, "unknown_id");
}

#[test]
fn corrupt_or_newer_store_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("reach.sqlite3");
    std::fs::write(&file, b"this is not a database, and it must survive").unwrap();
    let before = std::fs::read(&file).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_database"))
        .args(["run", "--listen", "tcp/127.0.0.1:0", "--no-multicast-scouting", "--data-dir"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("reach.sqlite3") && stderr.contains("untouched"), "{stderr}");
    assert_eq!(std::fs::read(&file).unwrap(), before);
}
