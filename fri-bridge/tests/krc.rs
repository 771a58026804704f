//! The bridge against the simulated KRC (`plant-sim run --fri`), both as processes, FRI over real UDP on
//! loopback and zenoh peers on loopback: the robot contract through the bridge (conformance, both clocks),
//! and the faults — foreign and malformed datagrams, the KRC going silent, either side restarting.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use protocol::client::RobotClient;
use protocol::conformance::{self, ConformanceOptions};
use protocol::msg::robot::{HoldReason, RobotCommand, RobotMode};
use protocol::Keys;
use test_support::process::Process;
use test_support::session::connected_to;

/// A free UDP port on loopback (taken and released: nothing else on the machine binds UDP ports here).
fn free_udp_port() -> u16 {
    UdpSocket::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

struct Rig {
    krc: Process,
    bridge: Process,
    port: u16,
    clock: &'static str,
    log: tempfile::TempDir,
}

/// In real time both sides run under SCHED_FIFO, as a lab runs them (`docs/real-robot.md`): a KRC whose
/// remote misses a fifth of its cycles stops FRI, and at normal priority the other processes of a 2-core
/// machine take that from it (measured: FRISTOP at 21 % unanswered mid-test).
const RT_PRIORITY: [&str; 2] = ["--rt-priority", "50"];

fn start_krc(port: u16, clock: &str, extra: &[&str]) -> Process {
    let remote = format!("127.0.0.1:{port}");
    let mut args = vec!["run", "--clock", clock, "--fri", &remote];
    if clock == "realtime" {
        args.extend(RT_PRIORITY);
    }
    args.extend(extra);
    Process::start_listening("plant-sim", &args, &[])
}

fn start_bridge(port: u16, clock: &str, connect: &str, log: &std::path::Path) -> Process {
    let listen = format!("127.0.0.1:{port}");
    let log = std::fs::File::create(log).unwrap();
    let endpoint = protocol::session::LoopbackEndpoint::reserve().unwrap();
    let mut args = vec![
        "run",
        "--clock",
        clock,
        "--fri-listen",
        &listen,
        "--listen",
        endpoint.as_str(),
        "--no-multicast-scouting",
        "--connect",
        connect,
    ];
    if clock == "realtime" {
        args.extend(RT_PRIORITY);
    }
    let mut p = Process::start_with("fri-bridge", &args, |c| {
        c.env("RUST_LOG", "fri_bridge=info,warn").stderr(log);
    });
    p.endpoint = Some(endpoint);
    p
}

impl Rig {
    fn start(clock: &'static str, krc_extra: &[&str]) -> Self {
        let port = free_udp_port();
        let krc = start_krc(port, clock, krc_extra);
        let log = tempfile::tempdir().unwrap();
        let bridge = start_bridge(port, clock, &krc.endpoint(), &log.path().join("bridge.log"));
        Self { krc, bridge, port, clock, log }
    }

    fn endpoints(&self) -> Vec<String> {
        vec![self.krc.endpoint(), self.bridge.endpoint()]
    }

    fn bridge_log(&self) -> String {
        std::fs::read_to_string(self.log.path().join("bridge.log")).unwrap_or_default()
    }
}

async fn conformance_of(rig: &Rig) -> conformance::ConformanceReport {
    let session = connected_to(&rig.endpoints()).await;
    let options = ConformanceOptions {
        start: Some(vec![0.0, 0.5, 0.0, -1.2, 0.0, 0.8, 0.0]),
        connect_timeout: Duration::from_secs(20),
    };
    let report = tokio::task::spawn_blocking(move || conformance::run(&session, &Keys::default(), &options))
        .await
        .unwrap()
        .expect("conformance runs");
    println!("{report}");
    report
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_bridge_to_a_lockstep_krc_passes_conformance() {
    let rig = Rig::start("lockstep", &[]);
    let report = conformance_of(&rig).await;
    assert!(report.passed(), "{report}\n{}", rig.bridge_log());
    assert!(report.simulated, "the simulated KRC marks itself, so reset and disturbance are checked");
    for name in ["reset", "disturbance", "torque_command", "bad_commands", "lease", "setpoint_limits"] {
        assert!(report.checks.iter().any(|c| c.name == name && c.passed), "{name}: {report}");
    }
}

/// A KRC that does not mark itself a simulator stands for a real arm: the bridge refuses reset (it cannot
/// teleport a real arm) as `unsupported`, offers no disturbance, and keeps the rest of the contract, its
/// guard included.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_bridge_to_a_real_krc_refuses_reset_and_keeps_the_rest_of_the_contract() {
    let rig = Rig::start("lockstep", &["--fri-as-real-krc"]);
    let report = conformance_of(&rig).await;
    assert!(report.passed(), "{report}\n{}", rig.bridge_log());
    assert!(!report.simulated, "{report}");
    let reset = report.checks.iter().find(|c| c.name == "reset").unwrap();
    assert!(reset.detail.contains("refused on a real robot"), "{}", reset.detail);
    assert!(report.checks.iter().all(|c| c.name != "disturbance"), "{report}");
    for name in ["lease", "setpoint_limits", "lease_watchdog"] {
        assert!(report.checks.iter().any(|c| c.name == name && c.passed), "{name}: {report}");
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_bridge_to_a_realtime_krc_passes_conformance_and_its_watchdog_holds() {
    let rig = Rig::start("realtime", &[]);
    let report = conformance_of(&rig).await;
    assert!(report.passed(), "{report}\n{}", rig.bridge_log());
    let wd = report.checks.iter().find(|c| c.name == "watchdog").unwrap();
    assert!(wd.detail.contains("damped hold"), "{}", wd.detail);
}

/// Drive the robot in impedance at its present configuration for `periods`, answering every state
/// (lockstep) or the newest (real time). Returns the last state's seq.
fn hold_in_impedance(client: &mut RobotClient, periods: usize, lockstep: bool) -> u64 {
    let q0 = client.fresh_state(Duration::from_secs(5)).unwrap().expect("a state").q.clone();
    let n = q0.len();
    let mut seq = client.state().seq;
    for _ in 0..periods {
        let cmd = RobotCommand::impedance(seq, &q0, &vec![1000.0; n], &vec![0.7; n], &vec![0.0; n]);
        client.send(&cmd).unwrap();
        let got = if lockstep {
            client.state_at_least(seq + 1, Duration::from_secs(5))
        } else {
            client.newest_state(Duration::from_secs(5))
        };
        got.unwrap().expect("the robot goes on");
        seq = client.state().seq;
    }
    seq
}

/// Datagrams from a second address, truncated, oversized, of the wrong id: counted and ignored while the
/// robot runs on, undisturbed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foreign_and_malformed_datagrams_are_counted_and_ignored() {
    let mut rig = Rig::start("lockstep", &[]);
    let session = connected_to(&rig.endpoints()).await;
    let keys = Keys::default();
    let port = rig.port;
    let (seq, drift) = tokio::task::spawn_blocking(move || {
        let mut client = RobotClient::connect(&session, &keys, Duration::from_secs(20)).unwrap();
        client.set_mode(RobotMode::Impedance).unwrap();
        let before = client.fresh_state(Duration::from_secs(5)).unwrap().unwrap().clone();
        let attacker = UdpSocket::bind("127.0.0.1:0").unwrap();
        let mut good = [0u8; fri::MSR_SIZE];
        let mut spoof = fri::MsrData::default();
        spoof.head.send_seq = before.seq as u16 + 100;
        spoof.data.msr_jnt_pos = [2.0; fri::DOF];
        let spoofed = spoof.encode(&mut good).to_vec();
        for bytes in [&spoofed[..], &spoofed[..100], &[spoofed.clone(), vec![0; 200]].concat(), b"nonsense"] {
            attacker.send_to(bytes, ("127.0.0.1", port)).unwrap();
        }
        let seq = hold_in_impedance(&mut client, 200, true);
        let after = client.state().clone();
        let drift = after.q.iter().zip(&before.q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        (seq - before.seq, drift)
    })
    .await
    .unwrap();
    assert!(seq >= 200, "the robot went on: {seq} states");
    assert!(drift < 1e-3, "a spoofed packet moved the reported arm by {drift} rad");
    rig.bridge.signal("TERM");
    rig.bridge.wait_exit(Duration::from_secs(5));
    let log = rig.bridge_log();
    assert!(log.contains(r#""foreign":4"#), "every datagram from the second address is foreign: {log}");
}

/// The KRC goes silent mid-run (real time): the bridge holds (reason `link`) and reports it; when the KRC
/// answers again the hold latches where the arm is, and no command of before is sent again.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_silent_krc_makes_the_bridge_hold_and_nothing_stale_is_replayed() {
    let rig = Rig::start("realtime", &[]);
    let session = connected_to(&rig.endpoints()).await;
    let keys = Keys::default();
    let mut client = tokio::task::spawn_blocking(move || {
        let mut client = RobotClient::connect(&session, &keys, Duration::from_secs(20)).unwrap();
        client.set_mode(RobotMode::Impedance).unwrap();
        hold_in_impedance(&mut client, 300, false);
        client
    })
    .await
    .unwrap();
    rig.krc.signal("STOP");
    tokio::time::sleep(Duration::from_millis(600)).await;
    let status = tokio::task::spawn_blocking({
        move || {
            let s = client.status().unwrap();
            (s, client)
        }
    })
    .await
    .unwrap();
    let (silent, c) = status;
    client = c;
    assert_eq!((silent.mode, silent.hold_reason), (RobotMode::Hold, HoldReason::Link), "{silent:?}");
    rig.krc.signal("CONT");
    let (state, status) = tokio::task::spawn_blocking(move || {
        let deadline = Instant::now() + Duration::from_secs(5);
        let mut s = client.fresh_state(Duration::from_secs(5)).unwrap().unwrap().clone();
        while s.seq <= silent.seq && Instant::now() < deadline {
            s = client.newest_state(Duration::from_secs(1)).unwrap().unwrap().clone();
        }
        std::thread::sleep(Duration::from_millis(300));
        let s = client.newest_state(Duration::from_secs(1)).unwrap().unwrap().clone();
        (s, client.status().unwrap())
    })
    .await
    .unwrap();
    assert!(state.seq > silent.seq, "states go on after the KRC is back");
    assert_eq!(status.mode, RobotMode::Hold, "the bridge commands nothing until a client asks");
    let offset = state.q_desired.iter().zip(&state.q).map(|(d, q)| (d - q).abs()).fold(0.0, f64::max);
    assert!(offset < 5e-3, "the hold latched where the arm is: setpoint {offset} rad from it");
}

/// Either side restarts: a new KRC process (its counter starts again) and the bridge goes on numbering
/// from where it was; a new bridge process performs the handshake again and serves the robot.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_restart_of_either_side_is_survived() {
    let mut rig = Rig::start("lockstep", &[]);
    let session = connected_to(&rig.endpoints()).await;
    let keys = Keys::default();
    let (client, seq_before) = tokio::task::spawn_blocking(move || {
        let mut client = RobotClient::connect(&session, &keys, Duration::from_secs(20)).unwrap();
        client.set_mode(RobotMode::Impedance).unwrap();
        let seq = hold_in_impedance(&mut client, 100, true);
        client.set_mode(RobotMode::Hold).unwrap();
        (client, seq)
    })
    .await
    .unwrap();
    drop(client);
    // The KRC restarts (same FRI port on the bridge's side, a new process and counter).
    rig.krc.kill();
    rig.krc = start_krc(rig.port, rig.clock, &[]);
    let session = connected_to(&rig.endpoints()).await;
    let keys = Keys::default();
    let seq_after = tokio::task::spawn_blocking(move || {
        let mut client = RobotClient::connect(&session, &keys, Duration::from_secs(20)).unwrap();
        let deadline = Instant::now() + Duration::from_secs(10);
        loop {
            if let Ok(s) = client.status() {
                if s.seq > seq_before && s.hold_reason == HoldReason::Link {
                    break;
                }
            }
            assert!(Instant::now() < deadline, "the bridge never took the restarted KRC");
            std::thread::sleep(Duration::from_millis(50));
        }
        client.set_mode(RobotMode::Impedance).unwrap();
        hold_in_impedance(&mut client, 50, true)
    })
    .await
    .unwrap();
    assert!(seq_after > seq_before, "numbering goes on: {seq_before} then {seq_after}");
    // The bridge restarts: a new process does the handshake again.
    rig.bridge.kill();
    let port = rig.port;
    rig.bridge = start_bridge(port, rig.clock, &rig.krc.endpoint(), &rig.log.path().join("bridge2.log"));
    let session = connected_to(&rig.endpoints()).await;
    let keys = Keys::default();
    tokio::task::spawn_blocking(move || {
        let mut client = RobotClient::connect(&session, &keys, Duration::from_secs(20)).unwrap();
        client.set_mode(RobotMode::Impedance).unwrap();
        hold_in_impedance(&mut client, 50, true);
    })
    .await
    .unwrap();
}
