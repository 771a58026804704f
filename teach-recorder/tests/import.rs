//! `teach-recorder import` with good and broken CSV and MCAP files (dry runs: check, fit, write the MCAP,
//! no database). Storing an import is covered by plant-sim/tests/teach_end_to_end.rs.

use std::path::Path;
use std::process::{Command, Output};

use protocol::codec::CdrMessage;
use protocol::msg::robot::RobotState;
use protocol::msg::teach::DemonstrationStats;
use protocol::recording::{McapFile, McapWriter};
use teach_recorder::import::JointState;
use test_support::fixtures::min_jerk;

/// A 2-DoF minimum-jerk reach of 1.2 s with 0.3 s of rest on both sides, at `dt`.
fn movement(dt: f64) -> Vec<(f64, [f64; 2])> {
    let n = (1.8 / dt).round() as usize;
    (0..=n)
        .map(|k| {
            let t = k as f64 * dt;
            let s = ((t - 0.3) / 1.2).clamp(0.0, 1.0);
            let p = min_jerk(s);
            (t + 10.0, [0.2 + 0.6 * p, -0.4 * p])
        })
        .collect()
}

fn import(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_teach-recorder"))
        .arg("import")
        .args(args)
        .args(["--dry-run", "--data-dir"])
        .arg(dir)
        .env("RUST_LOG", "warn")
        .output()
        .expect("run teach-recorder import")
}

fn ok(out: &Output) -> DemonstrationStats {
    assert!(out.status.success(), "import failed: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn failure(out: &Output) -> String {
    assert!(!out.status.success(), "import should fail: {}", String::from_utf8_lossy(&out.stdout));
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn csv_imports_are_resampled_checked_and_fitted() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("good.csv");
    let mut text = String::from("time,q1,q2\n");
    for (t, q) in movement(0.004) {
        text.push_str(&format!("{t},{},{}\n", q[0], q[1]));
    }
    std::fs::write(&csv, text).unwrap();
    let stats = ok(&import(dir.path(), &["--csv", csv.to_str().unwrap(), "--name", "csv-good"]));
    assert_eq!(stats.raw_samples, 1801, "resampled to 1 ms");
    assert!((stats.duration - 1.2).abs() < 0.15, "{}", stats.duration);
    assert!(stats.fit.worst_rmse < 1e-3, "{:?}", stats.fit);
    assert!(!stats.stored);
    let f = McapFile::open(&dir.path().join("recordings/csv-good.mcap")).unwrap();
    assert_eq!(f.cdr_messages::<RobotState>("reach/robot/lwr/state").unwrap().len(), 1801);

    let cases: [(&str, &str); 4] = [
        ("time,q1\n0,0.1\n0.1,x\n", "column 2 is \"x\""),
        ("time,q1\n0,0.1\n0.1,0.2,0.3\n", "3 columns, expected 2"),
        ("time,q1\n0.2,0.1\n0.1,0.2\n", "times must increase strictly"),
        ("time,q1\n0,0.1\n0.5,0.1\n1.0,0.1\n", "no joint moved"),
    ];
    for (i, (text, expect)) in cases.iter().enumerate() {
        let f = dir.path().join(format!("bad-{i}.csv"));
        std::fs::write(&f, text).unwrap();
        let e = failure(&import(dir.path(), &["--csv", f.to_str().unwrap(), "--name", &format!("bad-{i}")]));
        assert!(e.contains(expect), "{text:?}: {e}");
    }
    let e = failure(&import(dir.path(), &["--csv", "/nonexistent.csv", "--name", "x"]));
    assert!(e.contains("cannot read /nonexistent.csv"), "{e}");
    let e = failure(&import(dir.path(), &["--csv", csv.to_str().unwrap(), "--name", "a/b"]));
    assert!(e.contains("not valid"), "{e}");
}

fn write_joint_states(path: &Path, topics: &[&str]) {
    write_joint_states_at(path, topics, 0.002);
}

/// [`movement`] at `dt` as JointState messages on each of `topics`.
fn write_joint_states_at(path: &Path, topics: &[&str], dt: f64) {
    let mut w = McapWriter::create(path).unwrap();
    let chans: Vec<_> = topics.iter().map(|t| w.add_cdr_channel::<JointState>(t).unwrap()).collect();
    for (t, q) in movement(dt) {
        let m = JointState {
            stamp_sec: t.floor() as i32,
            stamp_nanosec: ((t - t.floor()) * 1e9).round() as u32,
            frame_id: String::new(),
            name: vec!["a1".into(), "a2".into()],
            position: q.to_vec(),
            velocity: vec![],
            effort: vec![],
        };
        for c in &chans {
            w.write_cdr(*c, &m, (t * 1e9) as u64, (t * 1e9) as u64).unwrap();
        }
    }
    w.finish().unwrap();
}

#[test]
fn mcap_imports_read_joint_state_channels_and_refuse_broken_files() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("joints.mcap");
    write_joint_states(&good, &["/joint_states"]);
    let stats = ok(&import(dir.path(), &["--mcap", good.to_str().unwrap(), "--name", "mcap-good"]));
    assert_eq!(stats.raw_samples, 1801);
    assert!(stats.fit.worst_rmse < 1e-3, "{:?}", stats.fit);
    assert_eq!(
        serde_json::to_value(&stats.source).unwrap()["schema"],
        JointState::TYPE_NAME,
        "{:?}",
        stats.source
    );
    // A reach recording imports too (it is what the recorder writes).
    let again = dir.path().join("recordings/mcap-good.mcap");
    let stats = ok(&import(dir.path(), &["--mcap", again.to_str().unwrap(), "--name", "re-import"]));
    assert_eq!(stats.raw_samples, 1801);

    // Two joint channels: choose one.
    let two = dir.path().join("two.mcap");
    write_joint_states(&two, &["/left/joint_states", "/right/joint_states"]);
    let e = failure(&import(dir.path(), &["--mcap", two.to_str().unwrap(), "--name", "two"]));
    assert!(e.contains("several joint channels") && e.contains("--topic"), "{e}");
    ok(&import(
        dir.path(),
        &["--mcap", two.to_str().unwrap(), "--topic", "/right/joint_states", "--name", "two"],
    ));
    let e = failure(&import(dir.path(), &["--mcap", two.to_str().unwrap(), "--topic", "/x", "--name", "x"]));
    assert!(e.contains("no channel \"/x\""), "{e}");

    // Not MCAP; truncated; no joint channel; a payload that does not decode.
    let csv = dir.path().join("not.mcap");
    std::fs::write(&csv, "time,q1\n").unwrap();
    let e = failure(&import(dir.path(), &["--mcap", csv.to_str().unwrap(), "--name", "x"]));
    assert!(e.contains("MCAP magic"), "{e}");
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.path().join("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let e = failure(&import(dir.path(), &["--mcap", cut.to_str().unwrap(), "--name", "x"]));
    assert!(e.contains("not a readable MCAP file"), "{e}");
    let other = dir.path().join("other.mcap");
    let mut w = McapWriter::create(&other).unwrap();
    let c = w.add_json_channel("/log", "Log", &serde_json::json!({"type": "object"})).unwrap();
    w.write_json(c, &serde_json::json!({"msg": "hi"}), 0, 0).unwrap();
    w.finish().unwrap();
    let e = failure(&import(dir.path(), &["--mcap", other.to_str().unwrap(), "--name", "x"]));
    assert!(e.contains("no channel with a sensor_msgs/msg/JointState") && e.contains("/log (Log)"), "{e}");
    let garbage = dir.path().join("garbage.mcap");
    let mut w = McapWriter::create(&garbage).unwrap();
    let c = w.add_cdr_channel::<JointState>("/joint_states").unwrap();
    w.write_raw(c, &[0, 1, 0, 0, 9], 0, 0).unwrap();
    w.finish().unwrap();
    let e = failure(&import(dir.path(), &["--mcap", garbage.to_str().unwrap(), "--name", "x"]));
    assert!(e.contains("message 0") && e.contains("does not decode as sensor_msgs/msg/JointState"), "{e}");
}

/// Every single-byte corruption of a small recording is an error or a (possibly different) table, never
/// a panic: each byte flipped in turn, read in process.
#[test]
fn no_flipped_byte_of_an_mcap_panics_the_import() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("small.mcap");
    write_joint_states_at(&path, &["/joint_states"], 0.1);
    let good = std::fs::read(&path).unwrap();
    teach_recorder::import::read_mcap(&path, None).expect("the intact recording reads");
    let flipped = dir.path().join("flipped.mcap");
    let mut panics = Vec::new();
    for i in 0..good.len() {
        for mask in [0xFFu8, 0x80] {
            let mut bytes = good.clone();
            bytes[i] ^= mask;
            std::fs::write(&flipped, &bytes).unwrap();
            let read = std::panic::catch_unwind(|| teach_recorder::import::read_mcap(&flipped, None));
            if read.is_err() {
                panics.push((i, mask));
            }
        }
    }
    assert!(
        panics.is_empty(),
        "{} of {} flips panicked, e.g. {:?}",
        panics.len(),
        2 * good.len(),
        &panics[..panics.len().min(10)]
    );
}
