//! Writes the seed inputs of protocol's fuzz targets into `fuzz/corpus/<target>/` (`fuzz/README.md`):
//! real messages encoded by this crate's own encoders, and small recordings by its own MCAP writer (lz4
//! chunks, as reach writes them) and by the mcap crate uncompressed (whose records the fuzzer can mutate).
//!
//! `cargo run --release -p protocol --example protocol_fuzz_seeds`

use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::PathBuf;

use protocol::codec::{encode_cdr, CdrMessage, CdrWriter};
use protocol::msg::executor::TrackingSample;
use protocol::msg::robot::{CommandKind, Disturbance, RobotCommand, RobotDynamics, RobotMode, RobotState};
use protocol::recording::McapWriter;

fn write(target: &str, name: &str, bytes: &[u8]) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fuzz/corpus").join(target);
    std::fs::create_dir_all(&dir).expect("create the corpus directory");
    std::fs::write(dir.join(format!("seed-{name}")), bytes).expect("write a seed");
}

fn cdr<M: CdrMessage>(m: &M) -> Vec<u8> {
    encode_cdr(m, &mut CdrWriter::new()).to_vec()
}

fn state(k: u64, dof: usize) -> RobotState {
    let mut s = RobotState::zeroed(dof);
    s.seq = k;
    s.time = k as f64 * 1e-3;
    s.mode = RobotMode::Teach;
    for j in 0..dof {
        s.q[j] = 0.1 * j as f64 + 1e-3 * k as f64;
        s.qd[j] = 1.0;
        s.tau_measured[j] = -3.5 * j as f64;
    }
    s.limit_flags[0] = 0b101;
    s
}

fn tracking(k: u64, dof: usize) -> TrackingSample {
    let mut t = TrackingSample::zeroed(dof);
    t.job = 3;
    t.seq = k;
    t.time = k as f64 * 1e-3;
    t.duration = 2.4;
    t.q = vec![0.2; dof];
    t.tracking_error = 1e-5;
    t
}

fn main() {
    write("cdr_robot_state", "lwr", &cdr(&state(216, 7)));
    write("cdr_robot_state", "one-joint", &cdr(&state(0, 1)));
    write("cdr_tracking_sample", "lwr", &cdr(&tracking(1200, 7)));
    // The commanding kinds as a lease holder sends them (a nonzero lease); the step as a lockstep client
    // without one sends it.
    let mut c = RobotCommand {
        seq: 42,
        lease: 0x5eed_0000_0000_0007,
        kind: CommandKind::Impedance,
        ..Default::default()
    };
    c.q_desired = vec![0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0];
    c.stiffness = vec![1000.0; 7];
    c.damping = vec![0.7; 7];
    c.tau_ff = vec![0.0, 1.5, 0.0, -2.0, 0.0, 0.1, 0.0];
    write("cdr_robot_command", "impedance", &cdr(&c));
    let torque = RobotCommand {
        seq: 43,
        lease: 3,
        kind: CommandKind::Torque,
        tau_ff: vec![2.0; 7],
        ..Default::default()
    };
    write("cdr_robot_command", "torque", &cdr(&torque));
    write(
        "cdr_robot_command",
        "step",
        &cdr(&RobotCommand { seq: 44, kind: CommandKind::Step, ..Default::default() }),
    );
    write(
        "cdr_disturbance",
        "push",
        &cdr(&Disturbance { tau: vec![0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0], duration: 0.2 }),
    );
    write("cdr_disturbance", "clear", &cdr(&Disturbance { tau: vec![0.0; 7], duration: 0.0 }));
    let mut dynamics =
        RobotDynamics { seq: 120, gravity: vec![0.0, -26.0, 0.5, 11.0, 0.1, 1.2, 0.0], ..Default::default() };
    dynamics.mass_matrix = (0..49).map(|i| if i % 8 == 0 { 1.5 } else { 0.01 * i as f64 }).collect();
    write("cdr_robot_dynamics", "lwr", &cdr(&dynamics));
    write(
        "cdr_robot_dynamics",
        "one-joint",
        &cdr(&RobotDynamics { seq: 1, gravity: vec![2.0], mass_matrix: vec![0.3] }),
    );

    // A teach recording as the recorder writes it: states, the demonstration message, a metadata record.
    let file = std::env::temp_dir().join(format!("reach-fuzz-seed-{}.mcap", std::process::id()));
    let mut w = McapWriter::create(&file).expect("writer");
    let states = w.add_cdr_channel::<RobotState>("reach/robot/lwr/state").expect("channel");
    let demo = w
        .add_json_channel(
            "teach/demonstration",
            "reach/DemonstrationStats",
            &serde_json::json!({"type": "object"}),
        )
        .expect("channel");
    for k in 0..4 {
        w.write_cdr(states, &state(k, 7), k * 1_000_000, k * 1_000_000).expect("write");
    }
    w.write_json(demo, &serde_json::json!({"name": "reach-a", "status": "accepted"}), 4_000_000, 4_000_000)
        .expect("write");
    w.write_metadata("demonstration", BTreeMap::from([("name".to_string(), "reach-a".to_string())]))
        .expect("metadata");
    let run = w.add_cdr_channel::<TrackingSample>("reach/executor/lwr/tracking").expect("channel");
    w.write_cdr(run, &tracking(1, 7), 5_000_000, 5_000_000).expect("write");
    w.finish().expect("finish");
    write("mcap_file", "teach-lz4", &std::fs::read(&file).expect("read the recording"));
    std::fs::remove_file(&file).expect("remove the temporary recording");

    // The same kind of file without compression or chunks' lz4, so that mutations reach the records.
    let mut out = Cursor::new(Vec::new());
    {
        let mut m =
            mcap::WriteOptions::new().compression(None).profile("ros2").create(&mut out).expect("mcap");
        let schema =
            m.add_schema(RobotState::TYPE_NAME, "ros2msg", RobotState::SCHEMA.as_bytes()).expect("schema");
        let channel =
            m.add_channel(schema, "reach/robot/lwr/state", "cdr", &BTreeMap::new()).expect("channel");
        for k in 0..3u64 {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: k as u32,
                log_time: k,
                publish_time: k,
            };
            m.write_to_known_channel(&header, &cdr(&state(k, 2))).expect("message");
        }
        m.finish().expect("finish");
    }
    write("mcap_file", "states-uncompressed", out.get_ref());
}
