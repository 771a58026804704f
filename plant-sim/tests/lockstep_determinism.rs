//! Lockstep through zenoh between the plant binary and a client in another process (this test) gives
//! bit-identical state sequences on two runs.

mod common;

use std::time::Duration;

use common::plant;
use protocol::codec::{encode_cdr, CdrWriter};
use protocol::msg::robot::{Disturbance, RobotCommand, RobotMode};
use test_support::session::{connected_to, robot as client};

/// Run a scripted 1.5 s session (impedance moves, a push, torque mode, bad commands) and return every
/// state as its CDR bytes.
fn scripted_run(session: protocol::zenoh::Session) -> Vec<Vec<u8>> {
    let mut c = client(&session);
    let n = c.dof();
    // Start where the scripted setpoints start: the robot refuses a setpoint that jumps from the arm.
    let q_d0: Vec<f64> = (0..n).map(|j| 0.3 * (j as f64 * 0.4).sin()).collect();
    c.reset(&q_d0).unwrap();
    c.set_mode(RobotMode::Impedance).unwrap();
    let mut states = Vec::new();
    let mut w = CdrWriter::new();
    let mut s = c.fresh_state(Duration::from_secs(5)).unwrap().unwrap().clone();
    for k in 0..1500u64 {
        if k == 1000 {
            c.set_mode(RobotMode::Torque).unwrap();
            s = c.fresh_state(Duration::from_secs(5)).unwrap().unwrap().clone();
        }
        let t = k as f64 * 1e-3;
        let cmd = if k < 1000 {
            let q_d: Vec<f64> = (0..n).map(|j| 0.3 * (j as f64 * 0.4 + t * 3.0).sin()).collect();
            let stiffness = if k < 500 { 1000.0 } else { 50.0 };
            RobotCommand::impedance(s.seq, &q_d, &vec![stiffness; n], &vec![0.7; n], &vec![0.1; n])
        } else {
            RobotCommand::torque(s.seq, &vec![0.2 * (t * 10.0).cos(); n])
        };
        if k == 300 {
            c.disturb(&Disturbance { tau: vec![3.0; n], duration: 0.05 }).unwrap();
        }
        if k % 97 == 0 {
            // A rejected command answers the state too: the plant advances with the previous command.
            let mut bad = cmd.clone();
            bad.tau_ff[0] = f64::NAN;
            c.send(&bad).unwrap();
        } else {
            c.send(&cmd).unwrap();
        }
        s = c.state_at_least(s.seq + 1, Duration::from_secs(5)).unwrap().expect("next state").clone();
        states.push(encode_cdr(&s, &mut w).to_vec());
    }
    states
}

async fn run_once() -> Vec<Vec<u8>> {
    let plant = plant(&["--noise-q", "1e-5", "--seed", "7"]);
    let session = connected_to(&[plant.endpoint()]).await;
    tokio::task::spawn_blocking(move || scripted_run(session)).await.unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn two_lockstep_runs_give_bit_identical_states() {
    let a = run_once().await;
    let b = run_once().await;
    assert_eq!(a.len(), 1500);
    let first_diff = a.iter().zip(&b).position(|(x, y)| x != y);
    assert_eq!(first_diff, None, "state sequences differ from step {first_diff:?}");
    // And the run did something: the arm moved and rejections were counted.
    let last: protocol::msg::robot::RobotState = protocol::codec::decode_cdr(a.last().unwrap()).unwrap();
    assert!(last.commands_rejected >= 15, "{} rejections", last.commands_rejected);
    let first: protocol::msg::robot::RobotState = protocol::codec::decode_cdr(&a[0]).unwrap();
    let moved = first.q.iter().zip(&last.q).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(moved > 0.05, "the arm moved {moved} rad");
}
