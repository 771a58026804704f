//! Kinesthetic teaching end to end, across separate processes: the plant (lockstep), the simulated human,
//! the teach recorder and the database. The recorder sets teach mode, the human guides the arm by torques
//! along the scripted movements of `scenarios/default.toml`, the recorder trims, checks, writes MCAP, fits
//! the DMP and stores the demonstration.

#[path = "teaching/mod.rs"]
mod common;

use std::process::Command;
use std::time::Duration;

use plant_sim::human::path::{evaluate, via_velocities};
use plant_sim::human::scenario::{Movement, Scenario};
use primitives::{Cmp, Dmp, Integrator};
use protocol::client::DbClient;
use protocol::msg::db::Provenance;
use protocol::msg::human::GuideReport;
use protocol::msg::robot::{ModeRequest, ModeStatus, RobotState};
use protocol::msg::teach::DemonstrationStats;
use protocol::query::get_json;
use protocol::recording::McapFile;
use protocol::zenoh::Session;
use protocol::Keys;

/// The DMP must reproduce the trimmed recording to this RMSE per joint [rad] (50 basis functions, ridge).
const DMP_RMSE_BOUND: f64 = 2e-3;
/// Beyond the via-point jitter, how far the arm may stray from the scripted path [rad]: the hand's
/// tracking error (a few mrad against friction and inertia at the default grip) plus tremor (< 1 mrad).
const TRACKING_ALLOWANCE: f64 = 0.015;

/// The scripted (nominal) path of `m`, sampled every ms: no jitter, no time warp.
fn scripted(m: &Movement) -> Vec<Vec<f64>> {
    let v = via_velocities(&m.points, &m.durations);
    let dof = m.dof();
    let n = (m.duration() / 1e-3).round() as usize;
    (0..=n)
        .map(|k| {
            let (mut q, mut qd) = (vec![0.0; dof], vec![0.0; dof]);
            evaluate(&m.points, &v, &m.durations, k as f64 * 1e-3, &mut q, &mut qd);
            q
        })
        .collect()
}

/// Largest over `samples` of the distance (max over joints) to the nearest point of `path`.
fn distance_to_path(samples: &[Vec<f64>], path: &[Vec<f64>]) -> f64 {
    let d = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    samples.iter().map(|s| path.iter().map(|p| d(s, p)).fold(f64::INFINITY, f64::min)).fold(0.0, f64::max)
}

async fn teach(session: &Session, scenario: &Scenario, movement: &str) -> (GuideReport, DemonstrationStats) {
    let keys = Keys::default();
    let m = scenario.movement(movement).unwrap();
    let reset = ModeRequest::reset(&m.points[0]);
    let _: ModeStatus =
        get_json(session, &keys.mode(), Some(("reach/ModeRequest", &reset)), Duration::from_secs(5))
            .await
            .unwrap();
    let started: serde_json::Value = get_json(
        session,
        &keys.teach("start"),
        Some(("reach/TeachStart", &serde_json::json!({"name": movement}))),
        Duration::from_secs(20),
    )
    .await
    .unwrap();
    assert_eq!(started["recording"], format!("recordings/{movement}.mcap"));
    let scenario_file = common::default_scenario();
    let guide: GuideReport = get_json(
        session,
        &keys.human("guide"),
        Some(("reach/GuideRequest", &serde_json::json!({"scenario": scenario_file, "movement": movement}))),
        Duration::from_secs(120),
    )
    .await
    .unwrap();
    let stats: DemonstrationStats =
        get_json::<(), _>(session, &keys.teach("stop"), None, Duration::from_secs(60)).await.unwrap();
    (guide, stats)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_simulated_human_teaches_the_default_scenario() {
    let world = common::World::start().await;
    let scenario = Scenario::load(&common::default_scenario()).unwrap();
    let db = DbClient::new(&world.session, &Keys::default());
    let jitter = scenario.human.via_jitter;
    let bound = jitter + TRACKING_ALLOWANCE;

    for name in ["reach-a", "reach-b"] {
        let (guide, stats) = teach(&world.session, &scenario, name).await;
        let m = scenario.movement(name).unwrap();
        eprintln!(
            "{name}: guided {:.3} s (speed factor {:.3}), tracking max {:.4} rms {:.4} rad, max torque {:.1} N·m; \
             recorded {} → {} samples, {:.3} s, fit RMSE {:.2e} max {:.2e} rad, warnings {:?}",
            guide.duration,
            guide.speed_factor,
            guide.max_tracking_error,
            guide.rms_tracking_error,
            guide.max_torque,
            stats.raw_samples,
            stats.samples,
            stats.duration,
            stats.fit.worst_rmse,
            stats.fit.worst_max_error,
            stats.warnings
        );
        assert!(stats.stored);
        assert!(stats.warnings.is_empty(), "{:?}", stats.warnings);
        assert_eq!(stats.checks.lost_states, 0, "lockstep loses no state");
        // Trimming removed most of the rests (0.3 s before, 0.4 s after; the arm settles for a while after
        // the hand's path ends, which is kept) but kept the whole movement.
        let moved = guide.movement_duration;
        assert!(stats.duration > moved - 0.1, "{} s kept of a {moved} s movement", stats.duration);
        assert!(
            stats.duration < guide.duration - 0.3,
            "{} s kept of {} s guided",
            stats.duration,
            guide.duration
        );
        assert_eq!(stats.raw_samples as u64, guide.end_seq - guide.start_seq + 1);
        assert!(stats.fit.worst_rmse < DMP_RMSE_BOUND, "{:?}", stats.fit);

        // The stored demonstration and its demonstrated CMP.
        let rec = db.demonstration(name).await.unwrap();
        assert_eq!(rec.recording.as_deref(), Some(format!("recordings/{name}.mcap").as_str()));
        assert_eq!(rec.metadata["samples"], stats.samples);
        let dmp: Dmp = serde_json::from_value(rec.kinematic_dmp.clone()).unwrap();
        let cmp_rec = db.cmp(name).await.unwrap();
        assert_eq!(cmp_rec.provenance, Provenance::Demonstrated { demonstration: name.into() });
        assert!(cmp_rec.time_scales.is_empty());
        let cmp: Cmp = serde_json::from_value(cmp_rec.body).unwrap();
        assert_eq!(cmp.kinematic().duration(), dmp.duration());

        // The recording, read back; the kept samples follow the scripted path within the imprecision.
        let path = world.data_dir.path().join(rec.recording.unwrap());
        let file = McapFile::open(&path).unwrap();
        let states: Vec<RobotState> = file
            .cdr_messages::<RobotState>("reach/robot/lwr/state")
            .unwrap()
            .into_iter()
            .map(|(_, s)| s)
            .collect();
        assert_eq!(states.len(), stats.raw_samples);
        let kept: Vec<&RobotState> =
            states.iter().filter(|s| s.seq >= stats.start_seq && s.seq <= stats.end_seq).collect();
        assert_eq!(kept.len(), stats.samples);
        let q: Vec<Vec<f64>> = kept.iter().map(|s| s.q.clone()).collect();
        let deviation = distance_to_path(&q, &scripted(m));
        let goal = m.points.last().unwrap();
        let end_error = q.last().unwrap().iter().zip(goal).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        eprintln!("{name}: max distance to the scripted path {deviation:.4} rad, goal error {end_error:.4} rad (bound {bound})");
        assert!(deviation < bound, "{name}: {deviation} rad from the scripted path (bound {bound})");
        assert!(end_error < bound, "{name}: ends {end_error} rad from the goal (bound {bound})");

        // The DMP reproduces the recording (independently of the recorder's own report).
        let times: Vec<f64> = kept.iter().map(|s| s.time - kept[0].time).collect();
        let roll = dmp.rollout_at_times(1.0, &times, 1e-3, Integrator::default()).unwrap();
        let mut worst = 0.0_f64;
        for j in 0..dmp.dof() {
            let se: f64 =
                q.iter().enumerate().map(|(k, row)| (roll.positions[(k, j)] - row[j]).powi(2)).sum();
            worst = worst.max((se / times.len() as f64).sqrt());
        }
        eprintln!("{name}: DMP rollout RMSE {worst:.2e} rad");
        assert!(worst < DMP_RMSE_BOUND, "{name}: DMP rollout RMSE {worst}");

        // An independent reader (Python `mcap` + `mcap-ros2-support`) opens it; every channel has a schema.
        let script = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/python/check_mcap.py");
        let out = Command::new("python3").arg(script).arg(&path).output().expect(
            "python3 with mcap and mcap-ros2-support is required: pip install -r .ci/requirements.txt",
        );
        assert!(out.status.success(), "check_mcap.py: {}", String::from_utf8_lossy(&out.stderr));
        let seen: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let channels = seen["channels"].as_array().unwrap();
        assert_eq!(channels.len(), 2, "{seen}");
        for c in channels {
            assert!(c["schema_name"].is_string() && c["schema_bytes"].as_u64().unwrap() > 0, "{c}");
        }
        let state_ch = channels.iter().find(|c| c["topic"] == "reach/robot/lwr/state").unwrap();
        assert_eq!(state_ch["schema_name"], "reach_msgs/msg/RobotState");
        assert_eq!(state_ch["schema_encoding"], "ros2msg");
        assert_eq!(state_ch["decoded"], stats.raw_samples);
        assert_eq!(state_ch["first"]["seq"], states[0].seq);
        let meta = &seen["metadata"][0];
        assert_eq!(meta["name"], "demonstration");
        assert_eq!(meta["metadata"]["name"], name);
        assert_eq!(meta["metadata"]["status"], "accepted");
    }

    // A recording of the real robot, imported into the same database from CSV.
    let csv = world.data_dir.path().join("real.csv");
    let mut text = String::from("time,q1,q2,q3,q4,q5,q6,q7\n");
    let m = scenario.movement("reach-a").unwrap();
    for (k, q) in scripted(m).iter().enumerate().step_by(4) {
        let cells: Vec<String> = q.iter().map(|x| x.to_string()).collect();
        text.push_str(&format!("{},{}\n", k as f64 * 1e-3, cells.join(",")));
    }
    std::fs::write(&csv, text).unwrap();
    let out = Command::new(test_support::process::binary("teach-recorder"))
        .args(["import", "--csv"])
        .arg(&csv)
        .args(["--name", "imported-a", "--no-multicast-scouting", "--connect", &world.database.endpoint()])
        .arg("--data-dir")
        .arg(world.data_dir.path())
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(out.status.success(), "import: {}", String::from_utf8_lossy(&out.stderr));
    let stats: DemonstrationStats = serde_json::from_slice(&out.stdout).unwrap();
    assert!(stats.stored && stats.fit.worst_rmse < DMP_RMSE_BOUND, "{stats:?}");
    let rec = db.demonstration("imported-a").await.unwrap();
    assert_eq!(rec.metadata["source"]["kind"], "csv");
    assert!(world.data_dir.path().join("recordings/imported-a.mcap").exists());
}
