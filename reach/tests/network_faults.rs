//! Stages on separate networks: the robot (plant-sim) in a network namespace of its own, the executor
//! and the database in a second one, and a zenoh router (`reach router`) in this process's namespace,
//! joined to each by a veth link; every process is real and talks over real TCP through the router.
//!
//! Faults on the links:
//! - **loss**: an nftables rule in each namespace drops a given share of the packets crossing its
//!   link, at random, each direction (`test_support::netns`): real packets lost in the kernel, which
//!   TCP retransmits;
//! - **delay**: a user-space delay line (`test_support::delay_line`) in front of the router holds every
//!   chunk of each connection for a fixed time before passing it on, both directions, order kept. It
//!   stands in for netem's fixed delay, which this machine's kernel lacks (`tc qdisc add dev lo root
//!   netem delay 1ms` → "Error: Specified qdisc kind is unknown.": CONFIG_NET_SCH_NETEM is off and
//!   there is no module); it is not netem: it delays the byte stream of a connection, not packets.
//!
//! What is checked:
//! - **lockstep is deterministic**: the same movement run on a fresh deployment without faults and on
//!   one with delay and loss on both links gives bit-identical samples (every f64 of every period);
//! - **real time holds the arm cleanly**: with loss on the robot's link and then a burst of 100 %
//!   loss, the robot's own watchdog holds the arm (damped, its setpoint the measured position, the
//!   position continuous, the velocity decaying), no process exits or panics, and the run ends aborted
//!   with the reason. The robot's states are recorded by `reach record` inside the robot's namespace,
//!   on its loopback, so every state is seen, also those the burst keeps from the router.
//!
//! Needs root, `ip` and `nft` (`.ci/run` installs nftables), and the stage binaries
//! (`cargo build --release --bins`). Without root it fails, naming what is missing.

use std::fs::File;
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use protocol::cli::{CommonArgs, ZenohMode};
use protocol::client::ExecutorClient;
use protocol::msg::executor::{Controller, RunOptions, RunOutcome, RunRequest, RunSamples};
use protocol::msg::robot::{HoldReason, ModeRequest, ModeStatus, RobotInfo, RobotMode, RobotState};
use protocol::msg::JobStatus;
use protocol::query::get_json;
use protocol::recording::McapFile;
use protocol::Keys;
use test_support::delay_line::DelayLine;
use test_support::netns::Netns;
use test_support::process::{binary, Process};

/// The router's port on each link's address (addresses this process alone has, so no clash).
const ROUTER_PORT: u16 = 7447;
/// Where the robot listens inside its namespace (the namespace's own loopback: only the recorder).
const ROBOT_LOCAL: &str = "tcp/127.0.0.1:7447";
/// A reach from and to (rad), as in the executor-lost test.
const FROM: [f64; 7] = [-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0];
const TO: [f64; 7] = [0.0, 0.6, 0.2, -1.1, 0.2, 0.8, 0.2];

/// The two namespaces.
struct Net {
    robot: Netns,
    control: Netns,
}

impl Net {
    fn new() -> Self {
        Self { robot: Netns::new("robot"), control: Netns::new("control") }
    }
}

/// The faults of one deployment.
#[derive(Clone, Copy, Default)]
struct Faults {
    /// Delay line in front of the router on both links, each direction.
    delay: Option<Duration>,
    /// Loss on the robot's link and on the control link [‰].
    robot_loss: u32,
    control_loss: u32,
}

/// One deployment on the namespaces: every process fresh, the data in a fresh directory.
struct Deployment {
    router: Process,
    plant: Process,
    recorder: Option<Process>,
    database: Process,
    executor: Process,
    session: protocol::zenoh::Session,
    keys: Keys,
    _lines: Vec<DelayLine>,
    data: tempfile::TempDir,
}

fn log_file(data: &Path, name: &str) -> File {
    File::create(data.join(format!("{name}.log"))).expect("a log file")
}

/// `binary args…` inside `ns`, its stderr into `<data>/<name>.log`.
fn start_in(ns: &Netns, data: &Path, name: &str, binary_name: &str, args: &[&str]) -> Process {
    let mut cmd = ns.command(&binary(binary_name), args);
    cmd.env("RUST_LOG", "warn").stdin(Stdio::null()).stdout(Stdio::null()).stderr(log_file(data, name));
    let child = cmd.spawn().unwrap_or_else(|e| panic!("start {binary_name} in {}: {e}", ns.name()));
    Process { name: name.into(), child, endpoint: None }
}

/// Wait until something accepts TCP connections at `addr`.
fn wait_listening(addr: SocketAddr) {
    let deadline = Instant::now() + Duration::from_secs(20);
    while TcpStream::connect_timeout(&addr, Duration::from_millis(200)).is_err() {
        assert!(Instant::now() < deadline, "nothing listens at {addr} after 20 s");
        std::thread::sleep(Duration::from_millis(20));
    }
}

impl Deployment {
    async fn start(net: &Net, faults: Faults, plant_args: &[&str], record_states: bool) -> Self {
        net.robot.set_loss_per_mille(faults.robot_loss);
        net.control.set_loss_per_mille(faults.control_loss);
        let data = tempfile::tempdir().unwrap();
        let dir = data.path().to_str().unwrap().to_string();
        let router_at = |ns: &Netns| SocketAddr::from((ns.host_addr(), ROUTER_PORT));
        let (robot_router, control_router) = (router_at(&net.robot), router_at(&net.control));
        let listen = [format!("tcp/{robot_router}"), format!("tcp/{control_router}")];
        let router = Process::start_with(
            "reach",
            &[
                "router",
                "--listen",
                &listen[0],
                "--listen",
                &listen[1],
                "--no-multicast-scouting",
                "--insecure",
            ],
            |cmd| {
                cmd.stderr(log_file(data.path(), "router"));
            },
        );
        wait_listening(robot_router);
        wait_listening(control_router);

        // Each namespace reaches the router straight, or through a delay line on its link's address.
        let mut lines = Vec::new();
        let mut entry = |router: SocketAddr| match faults.delay {
            None => format!("tcp/{router}"),
            Some(d) => {
                let line = DelayLine::start(SocketAddr::new(router.ip(), 0), router, d).unwrap();
                let endpoint = line.endpoint();
                lines.push(line);
                endpoint
            }
        };
        let (robot_entry, control_entry) = (entry(robot_router), entry(control_router));

        // The robot is a peer (a client cannot listen) so that the recorder beside it can attach on the
        // namespace's loopback; gossip off so that nobody learns that loopback address.
        let config = data.path().join("robot-side.json5");
        std::fs::write(
            &config,
            r#"{mode: "peer", listen: {endpoints: []},
                scouting: {multicast: {enabled: false}, gossip: {enabled: false}}}"#,
        )
        .unwrap();
        let config = config.to_str().unwrap();
        let mut args =
            vec!["run", "--zenoh-config", config, "--listen", ROBOT_LOCAL, "--connect", &robot_entry];
        args.extend(plant_args);
        let plant = start_in(&net.robot, data.path(), "plant-sim", "plant-sim", &args);
        let recorder = record_states.then(|| {
            let out = data.path().join("robot-side.mcap");
            let args = [
                "record",
                "--zenoh-config",
                config,
                "--connect",
                ROBOT_LOCAL,
                "--out",
                out.to_str().unwrap(),
            ];
            start_in(&net.robot, data.path(), "recorder", "reach", &args)
        });
        let client = ["--mode", "client", "--connect", &control_entry, "--no-multicast-scouting"];
        let mut args = vec!["run", "--data-dir", &dir];
        args.extend(client);
        let database = start_in(&net.control, data.path(), "database", "database", &args);
        let executor = start_in(&net.control, data.path(), "executor", "executor", &args);

        // This test is a client of the router too, on the control link's address (this namespace's own:
        // no fault on the way).
        let session = protocol::session::open(&CommonArgs {
            mode: ZenohMode::Client,
            connect: vec![format!("tcp/{control_router}")],
            ..CommonArgs::loopback(&[], &[])
        })
        .await
        .unwrap();
        for who in ["plant-sim/**", "database/**", "executor/**"] {
            protocol::session::wait_alive(&session, &format!("reach/alive/{who}"), Duration::from_secs(60))
                .await
                .unwrap_or_else(|e| panic!("{who} is not alive through the router: {e}"));
        }
        Self {
            router,
            plant,
            recorder,
            database,
            executor,
            session,
            keys: Keys::default(),
            _lines: lines,
            data,
        }
    }

    fn processes(&mut self) -> Vec<&mut Process> {
        let mut all = vec![&mut self.router, &mut self.plant, &mut self.database, &mut self.executor];
        all.extend(self.recorder.as_mut());
        all
    }

    /// Every process still runs and none logged a panic.
    fn assert_all_running(&mut self) {
        let dir = self.data.path().to_path_buf();
        for p in self.processes() {
            let exited = p.child.try_wait().unwrap();
            let log = std::fs::read_to_string(dir.join(format!("{}.log", p.name))).unwrap_or_default();
            assert!(exited.is_none(), "{} exited ({exited:?}): {log}", p.name);
            assert!(!log.contains("panicked"), "{} panicked: {log}", p.name);
        }
    }

    async fn mode_status(&self) -> ModeStatus {
        let req = ModeRequest::default();
        get_json(
            &self.session,
            &self.keys.mode(),
            Some((protocol::msg::robot::schema::MODE_REQUEST, &req)),
            Duration::from_secs(5),
        )
        .await
        .unwrap()
    }

    async fn info(&self) -> RobotInfo {
        get_json::<(), _>(&self.session, &self.keys.info(), None, Duration::from_secs(5)).await.unwrap()
    }
}

/// Store the reach as CMP `name` and run it with C_high from its start (teleported there); the samples
/// and the wall time the run took.
async fn lockstep_run(d: &Deployment, duration: f64) -> (RunSamples, Duration) {
    test_support::fixtures::store_minimum_jerk(&d.session, &d.keys, "reach", &FROM, &TO, duration, 200).await;
    let exec = ExecutorClient::new(&d.session, &d.keys);
    let req = RunRequest {
        cmp: "reach".into(),
        controller: Controller::High,
        options: RunOptions { reset_to_start: true, ..RunOptions::default() },
        ..RunRequest::default()
    };
    let t = Instant::now();
    let job = exec.run(&req, true, Duration::from_secs(120)).await.unwrap();
    let took = t.elapsed();
    assert!(
        matches!(job.status, JobStatus::Completed),
        "{:?}: {:?} {:?}",
        job.status,
        job.outcome,
        job.error
    );
    (job.samples.expect("the samples were asked for"), took)
}

/// The first row and field where two runs' samples differ, if any (f64 compared bit for bit).
fn first_difference(a: &RunSamples, b: &RunSamples) -> Option<String> {
    if a.seq != b.seq {
        let k = a.seq.iter().zip(&b.seq).position(|(x, y)| x != y).unwrap_or(a.seq.len().min(b.seq.len()));
        return Some(format!("seq at row {k} ({} and {} rows)", a.seq.len(), b.seq.len()));
    }
    let fields: [(&str, &Vec<f64>, &Vec<f64>, usize); 6] = [
        ("time", &a.time, &b.time, 1),
        ("q_desired", &a.q_desired, &b.q_desired, a.dof),
        ("q", &a.q, &b.q, a.dof),
        ("tau_commanded", &a.tau_commanded, &b.tau_commanded, a.dof),
        ("tau_ff", &a.tau_ff, &b.tau_ff, a.dof),
        ("tracking_error", &a.tracking_error, &b.tracking_error, 1),
    ];
    for (name, x, y, width) in fields {
        if x.len() != y.len() {
            return Some(format!("{name}: {} and {} values", x.len(), y.len()));
        }
        if let Some(i) = x.iter().zip(y).position(|(u, v)| u.to_bits() != v.to_bits()) {
            return Some(format!("{name} at row {} ({} vs {})", i / width, x[i], y[i]));
        }
    }
    None
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn lockstep_across_a_router_with_delay_and_loss_gives_the_same_samples() {
    let net = Net::new();
    let duration = 1.0;
    let clean = Deployment::start(&net, Faults::default(), &[], false).await;
    let (a, clean_took) = lockstep_run(&clean, duration).await;
    drop(clean);

    let delay = Duration::from_millis(1);
    let faults = Faults { delay: Some(delay), robot_loss: 10, control_loss: 10 };
    let mut impaired = Deployment::start(&net, faults, &[], false).await;
    let (b, impaired_took) = lockstep_run(&impaired, duration).await;
    let dropped = (net.robot.dropped(), net.control.dropped());
    impaired.assert_all_running();
    eprintln!(
        "lockstep, {} periods: without faults {clean_took:?}; with {delay:?} each way on both links and \
         1 % loss on both: {impaired_took:?}, packets dropped {} on the robot's link and {} on the \
         control link",
        a.seq.len(),
        dropped.0,
        dropped.1
    );
    assert!(a.seq.len() as f64 >= duration / 1e-3, "{} rows", a.seq.len());
    // The faults were on the path: packets were dropped on both links, and every period's round trip
    // (state out, command back) crossed the delay line of each link twice.
    assert!(dropped.0 > 0 && dropped.1 > 0, "no packet dropped: {dropped:?}");
    assert!(impaired_took >= a.seq.len() as u32 * 4 * delay, "the impaired run took {impaired_took:?}");
    assert_eq!(first_difference(&a, &b), None, "the two runs differ");
}

fn unix_ns(t: SystemTime) -> u64 {
    t.duration_since(UNIX_EPOCH).expect("after 1970").as_nanos() as u64
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// A hold as the robot's own record shows it.
struct Hold {
    /// When the recorder beside the robot received the first state in hold [ns since 1970].
    at_ns: u64,
    /// Periods from the last state whose setpoint a command changed to the hold.
    silent_periods: u64,
    /// The largest joint speed in the hold's first state, in the hold, and from 1 s into it on [rad/s].
    at_hold: f64,
    peak: f64,
    after_1s: f64,
    /// States the recorder beside the robot did not receive, from the stretch before the hold on.
    missed: u64,
}

/// The first hold from impedance in `states` (reception time, state) received at or after `from_ns`,
/// checked clean: the watchdog's, after at least 100 periods of impedance;
/// from then to the end every state there, no joint faster than its velocity limit between two states,
/// no limit hit; the hold's setpoint the measured position of the state before, kept; the joint speeds
/// decaying, never above where the hold caught them, and below 5 % of that 1 s into the hold.
fn check_hold(states: &[(u64, RobotState)], from_ns: u64, info: &RobotInfo) -> Hold {
    let after = states.iter().position(|(t, _)| *t >= from_ns).expect("states after the start");
    // The first hold the arm entered from impedance (before the run it is in a requested hold).
    let hold = (after.max(1)..states.len())
        .find(|&k| states[k].1.mode == RobotMode::Hold && states[k - 1].1.mode == RobotMode::Impedance)
        .expect("a hold from impedance in the record");
    let (at_ns, held) = (states[hold].0, &states[hold].1);
    assert_eq!(held.hold_reason, HoldReason::Watchdog, "{held:?}");
    // The commanded stretch before it, up to a second.
    let mut start = hold;
    while start > 0
        && states[start - 1].1.mode == RobotMode::Impedance
        && states[start - 1].0 + 1_000_000_000 >= at_ns
    {
        start -= 1;
    }
    assert!(start < hold, "no state in impedance before the hold");
    let mut missed = 0;
    for k in start + 1..states.len() {
        let (a, b) = (&states[k - 1].1, &states[k].1);
        // The recorder may miss a state on a loaded machine: the bound is per period between the two.
        assert!(b.seq > a.seq, "states out of order: {} then {}", a.seq, b.seq);
        missed += b.seq - a.seq - 1;
        for (j, l) in info.limits.iter().enumerate() {
            let step = (b.q[j] - a.q[j]).abs();
            assert!(
                step <= l.velocity * info.period * (b.seq - a.seq) as f64,
                "joint {j} moved {step} rad from state {} to {}",
                a.seq,
                b.seq
            );
        }
        assert!(b.limit_flags.iter().all(|&f| f == 0), "a limit at state {}: {:?}", b.seq, b.limit_flags);
    }
    let last_command = (start + 1..hold)
        .rev()
        .find(|&k| states[k].1.q_desired != states[k - 1].1.q_desired)
        .expect("commands changed the setpoint before the hold");
    let before = &states[hold - 1].1;
    let latch = held.q_desired.iter().zip(&before.q).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(latch <= 1e-12, "the hold's setpoint is {latch} rad from the measured position");
    for (_, s) in &states[hold..] {
        assert_eq!(s.mode, RobotMode::Hold, "state {} after the hold", s.seq);
        assert_eq!(s.q_desired, held.q_desired, "the setpoint moved in the hold at state {}", s.seq);
    }
    let speed: Vec<f64> = states[hold..].iter().map(|(_, s)| max_abs(&s.qd)).collect();
    let rested =
        states[hold..].iter().position(|(t, _)| *t >= at_ns + 1_000_000_000).expect("1 s of hold recorded");
    let h = Hold {
        at_ns,
        silent_periods: held.seq - states[last_command].1.seq,
        at_hold: speed[0],
        peak: speed.iter().copied().fold(0.0, f64::max),
        after_1s: speed[rested..].iter().copied().fold(0.0, f64::max),
        missed,
    };
    // 1 mrad/s: at rest, whatever speed the hold caught the arm at.
    assert!(
        h.peak <= h.at_hold * 1.05 + 1e-3,
        "the hold sped the arm up: {} rad/s from {}",
        h.peak,
        h.at_hold
    );
    assert!(
        h.after_1s < 0.05 * h.at_hold + 1e-3,
        "still {} rad/s 1 s into the hold (from {})",
        h.after_1s,
        h.at_hold
    );
    h
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn real_time_holds_the_arm_cleanly_when_the_robots_link_loses_packets() {
    let net = Net::new();
    // 1 % loss on the robot's link all along; the burst below drops everything.
    let base_loss = 10;
    let faults = Faults { robot_loss: base_loss, ..Faults::default() };
    let mut d = Deployment::start(&net, faults, &["--clock", "realtime"], true).await;
    let info = d.info().await;
    let watchdog = Duration::from_secs_f64(info.watchdog_timeout);
    let duration = 4.0;
    test_support::fixtures::store_minimum_jerk(&d.session, &d.keys, "long", &FROM, &TO, duration, 400).await;
    let exec = ExecutorClient::new(&d.session, &d.keys);
    let req = RunRequest {
        cmp: "long".into(),
        controller: Controller::High,
        options: RunOptions { reset_to_start: true, ..RunOptions::default() },
        ..RunRequest::default()
    };
    let run_start = SystemTime::now();
    let job = exec.start(&req).await.unwrap();

    // Into the movement, where the arm moves fast (the minimum-jerk peak is at half of it). A stall of
    // the lossy link longer than the watchdog may hold the arm before: then that is the hold checked.
    let burst_at = 0.4 * duration;
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut moving_since = None;
    let reached = loop {
        let status = exec.status(job.job, false).await.unwrap();
        if !matches!(status.status, JobStatus::Running) {
            break false;
        }
        if status.progress > 0.0 && moving_since.is_none() {
            moving_since = Some(SystemTime::now());
        }
        if status.progress >= burst_at {
            break true;
        }
        assert!(Instant::now() < deadline, "the movement did not reach {burst_at} s within 30 s");
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    if moving_since.is_none() {
        eprintln!("the run ended before its movement started");
    }
    let dropped_before = net.robot.dropped();
    let burst = Duration::from_millis(300);
    let burst_start = SystemTime::now();
    let mut burst_report = None;
    if reached {
        net.robot.set_loss_per_mille(1000);
        let set = burst_start.elapsed().unwrap();
        tokio::time::sleep(burst).await;
        let dropped = net.robot.dropped();
        net.robot.set_loss_per_mille(base_loss);
        burst_report = Some((set, dropped));
    }
    let burst_end = SystemTime::now();

    // The run ends aborted once the executor hears of the hold (or of the silence).
    let deadline = Instant::now() + Duration::from_secs(10);
    let done = loop {
        let status = exec.status(job.job, false).await.unwrap();
        if !matches!(status.status, JobStatus::Running) {
            break status;
        }
        assert!(Instant::now() < deadline, "the run still runs 10 s after the burst: {status:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let ended = burst_end.elapsed().unwrap();
    let Some(RunOutcome::Aborted(reason)) = &done.outcome else {
        panic!("the run is not aborted: {:?} {:?} {:?}", done.status, done.outcome, done.error)
    };
    assert!(
        reason.starts_with("the robot left impedance mode (hold, hold reason Watchdog)")
            || reason.starts_with("the robot sent no state for"),
        "{reason}"
    );
    // Let the arm come to rest in the record, then stop the recorder.
    tokio::time::sleep(Duration::from_millis(1500)).await;
    d.assert_all_running();
    let status = d.mode_status().await;
    assert_eq!(status.mode, RobotMode::Hold, "{status:?}");
    assert_eq!(status.lease_owner, None, "{status:?}");
    let recorder = d.recorder.as_mut().unwrap();
    recorder.signal("INT");
    let exit = recorder.wait_exit(Duration::from_secs(10));
    assert!(matches!(exit, Some(s) if s.success()), "the recorder: {exit:?}");

    // Every state the robot published, as received beside it.
    let file = McapFile::open(&d.data.path().join("robot-side.mcap")).unwrap();
    let states: Vec<(u64, RobotState)> = file.cdr_messages::<RobotState>(&d.keys.state()).unwrap();
    let from = if reached { burst_start } else { run_start };
    let after = states.iter().position(|(t, _)| *t >= unix_ns(from)).expect("states after the start");
    if !reached && states[after..].iter().all(|(_, s)| s.mode != RobotMode::Impedance) {
        // A stall of the lossy link before the executor's first command reached the robot: the arm never
        // left the hold it was put in (the run aborts on its state timeout). Clean too: held still.
        let fastest = states[after..].iter().map(|(_, s)| max_abs(&s.qd)).fold(0.0, f64::max);
        eprintln!(
            "real time, {base_loss} ‰ loss on the robot's link: a stall before the first command kept the \
             arm in its hold ({} states after the run's start, |qd| ≤ {fastest:.2e} rad/s); run aborted: {reason}",
            states.len() - after
        );
        assert!(fastest < 1e-3, "the arm moved in its hold: {fastest} rad/s");
        return;
    }
    let hold = check_hold(&states, unix_ns(from), &info);
    let arm = format!(
        "{} periods after the last command's setpoint (watchdog {watchdog:?}); |qd| max {:.3} rad/s at \
         the hold, peak {:.3}, ≤ {:.4} from 1 s on ({} states not recorded); run aborted {:.0} ms after the burst ended: {reason}",
        hold.silent_periods,
        hold.at_hold,
        hold.peak,
        hold.after_1s,
        hold.missed,
        ended.as_secs_f64() * 1e3
    );
    assert!(dropped_before > 0, "no packet dropped before the burst");
    match burst_report {
        Some((set, dropped)) => {
            let to_hold = Duration::from_nanos(hold.at_ns - unix_ns(burst_start));
            eprintln!(
                "real time, {base_loss} ‰ loss on the robot's link ({dropped_before} packets dropped), then \
                 100 % for {burst:?} (rule in place {set:?} after the burst's start; {dropped} packets \
                 dropped in it): held {:.1} ms after the burst began, {arm}",
                to_hold.as_secs_f64() * 1e3
            );
            assert!(dropped > 0, "the burst dropped nothing");
            // The arm held while the burst lasted.
            assert!(to_hold < burst, "held {to_hold:?} after the burst began");
        }
        None => eprintln!(
            "real time, {base_loss} ‰ loss on the robot's link ({dropped_before} packets dropped): a stall \
             of the link held the arm {:.0} ms after the run started, before the burst, {arm}",
            (hold.at_ns.saturating_sub(unix_ns(run_start))) as f64 / 1e6
        ),
    }
}
