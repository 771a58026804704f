//! The robot's guard on a `plant-sim run` process, from two clients on zenoh sessions of their own (as
//! two executors would be): one owner at a time, the limits its flags set, and lockstep's lease watchdog.

mod common;

use std::time::{Duration, Instant};

use common::plant;
use protocol::msg::kind::LEASED;
use protocol::msg::robot::{HoldReason, RobotCommand, RobotMode};
use test_support::session::{connected_to, robot as client};

const WAIT: Duration = Duration::from_secs(5);

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn one_owner_at_a_time_the_flags_limits_and_the_lockstep_lease_watchdog() {
    let plant = plant(&["--lease-watchdog-ms", "300", "--max-setpoint-jump", "0.05"]);
    let sa = connected_to(&[plant.endpoint()]).await;
    let sb = connected_to(&[plant.endpoint()]).await;
    tokio::task::spawn_blocking(move || {
        let (mut a, mut b) = (client(&sa), client(&sb));
        a.set_owner("executor-a");
        b.set_owner("executor-b");
        let n = a.dof();
        let taken = a.set_mode(RobotMode::Impedance).unwrap();
        let guard = taken.guard.clone().expect("the status reports the guard");
        assert_eq!((guard.max_setpoint_jump, guard.lease_watchdog_timeout), (0.05, 0.3));
        let id = a.lease().expect("a holds the lease");
        assert_eq!(taken.lease_owner.as_deref(), Some(a.owner()));

        // b can neither take the robot nor reset it; the refusal names a.
        let e = b.set_mode(RobotMode::Impedance).unwrap_err();
        let r = e.remote().expect("a refusal");
        assert!(r.kind == LEASED && r.error.contains("executor-a"), "{r:?}");
        assert!(b.reset(&vec![0.0; n]).unwrap_err().remote().is_some_and(|r| r.kind == LEASED));
        assert_eq!(b.lease(), None);

        // b's command answering the present state neither steps the clock nor moves the setpoint.
        let s = a.fresh_state(WAIT).unwrap().unwrap().clone();
        let mut q_b = s.q.clone();
        q_b[n - 1] += 1e-3;
        b.send(&RobotCommand::impedance(s.seq, &q_b, &vec![500.0; n], &vec![0.7; n], &vec![0.0; n])).unwrap();
        std::thread::sleep(Duration::from_millis(150));
        let still = a.fresh_state(WAIT).unwrap().unwrap().clone();
        assert_eq!(still.seq, s.seq, "b's command stepped the lockstep clock");
        assert_eq!(still.q_desired, s.q_desired);
        let status = a.status().unwrap();
        assert_eq!((status.commands_rejected_lease, status.commands_rejected), (1, 1), "{status:?}");

        // a's 0.06 rad jump is over the flag's bound (the default would pass it); its steady setpoint acts.
        let mut jump = s.q.clone();
        jump[0] += 0.06;
        let mut seq = s.seq;
        for k in 0..20 {
            let q_d = if k == 5 { &jump } else { &s.q };
            a.send(&RobotCommand::impedance(seq, q_d, &vec![500.0; n], &vec![0.7; n], &vec![0.0; n]))
                .unwrap();
            seq = a.state_at_least(seq + 1, WAIT).unwrap().expect("a steps the clock").seq;
            assert!((a.state().q_desired[0] - s.q[0]).abs() < 1e-9, "the jump took effect at {seq}");
        }
        assert_eq!(seq, s.seq + 20);
        let status = a.status().unwrap();
        assert_eq!((status.commands_rejected_motion, status.commands_rejected), (1, 2), "{status:?}");
        assert!(status.last_rejection.unwrap().contains("at most 0.05 rad"));

        // a goes silent: the arm holds after the lease watchdog's 300 ms of wall time, the lease is free.
        let silent = Instant::now();
        let held = loop {
            let s = a.next_state(WAIT).unwrap().expect("states keep coming");
            if s.mode == RobotMode::Hold {
                break silent.elapsed();
            }
            assert!(silent.elapsed() < Duration::from_secs(3), "no hold after {:?}", silent.elapsed());
        };
        assert_eq!(a.state().hold_reason, HoldReason::Watchdog);
        assert!(
            held >= Duration::from_millis(290) && held < Duration::from_millis(600),
            "held after {held:?}"
        );
        println!("lease watchdog 300 ms: held {:.0} ms after the last command", held.as_secs_f64() * 1e3);
        assert_eq!(a.status().unwrap().lease_owner, None);

        // a's lease is gone: its commands are refused; b takes the robot with a fresh lease.
        let seq = a.state().seq;
        a.send(&RobotCommand::step(seq)).unwrap();
        std::thread::sleep(Duration::from_millis(100));
        assert_eq!(a.fresh_state(WAIT).unwrap().unwrap().seq, seq, "a stale lease stepped the clock");
        assert_eq!(a.status().unwrap().commands_rejected_lease, 2);
        let next = b.set_mode(RobotMode::Impedance).unwrap();
        assert!(next.lease.is_some_and(|l| l != id));
        assert!(a.set_mode(RobotMode::Impedance).unwrap_err().remote().is_some_and(|r| r.kind == LEASED));
        b.set_mode(RobotMode::Hold).unwrap();
        assert_eq!(b.status().unwrap().lease_owner, None);
    })
    .await
    .unwrap();
}

#[test]
fn guard_flags_out_of_range_are_refused_at_start() {
    for (flag, value) in
        [("--lease-watchdog-ms", "0"), ("--max-setpoint-jump", "-1"), ("--setpoint-velocity-scale", "nan")]
    {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_plant-sim"))
            .args([
                "run",
                "--listen",
                "tcp/127.0.0.1:0",
                "--no-multicast-scouting",
                &format!("{flag}={value}"),
            ])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{flag} {value} started");
        assert!(stderr.contains(flag), "{flag} {value}: {stderr}");
    }
}
