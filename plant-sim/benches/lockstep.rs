//! The pace of lockstep, which sets how fast every run of a library goes: ns per 1 ms control period
//! between a real `plant-sim run` process (lockstep, default flags, as `reach paper` starts it) and a real
//! `executor run` process running a C_high movement (a minimum-jerk reach stored as a CMP in a real
//! `database run` process), so that each period is the executor's control loop and the plant's
//! integration. Beside it, in the same run, the reference: a bare zenoh ping-pong between this process
//! and a `host-floor` echo process (peer mode, multicast scouting off, explicit `tcp/127.0.0.1` endpoints,
//! the robot's control publisher), one 8-byte round trip an iteration. And the loop observed: `reach
//! record` attached to every stage, subscribed to `reach/**` as `reach paper`'s traffic recorder is. (The
//! database stage is attached throughout; it subscribes to nothing.)
//!
//! The loop is timed from outside without subscribing to it: the robot's mode status (its `seq`, read by
//! the plant between two periods) at both ends of a window of at least [`MIN_WINDOW_PERIODS`] periods
//! inside the movement, the window's time scaled to the iterations criterion asks for.
//!
//! Criterion measures one figure after the other; the machine is shared and noisy, so the ratios come
//! from [`ROUNDS`] rounds that alternate ping-pong, loop and observed loop, printed after criterion's
//! lines: `lockstep/rate_over_ping_pong` (periods/s of the loop ÷ round trips/s of the ping-pong, per
//! mille, the median round) and `lockstep/observed_over_unobserved` (periods/s observed ÷ unobserved).
//! Each round also prints, from the kernel's accounting (Linux `schedstat`), the CPU time and the number
//! of times each process was scheduled per period: where the period goes.
//!
//! `cargo build --release --bins && cargo bench -p plant-sim --bench lockstep -- --output-format bencher`

use std::sync::mpsc::{self, Receiver};
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use protocol::client::{DbClient, ExecutorClient};
use protocol::msg::executor::{Controller, RunJob, RunOptions, RunRequest};
use protocol::msg::robot::{ModeStatus, RobotInfo};
use protocol::msg::JobStatus;
use protocol::query::get_json;
use protocol::session::{
    declare_control_publisher, loopback_config, wait_alive, ControlLinkArgs, LoopbackEndpoint,
};
use protocol::zenoh::bytes::Encoding;
use protocol::zenoh::pubsub::{Publisher, Subscriber};
use protocol::zenoh::{Session, Wait};
use protocol::Keys;
use test_support::process::Process;

/// The movement's length [s of robot time]: a few seconds of wall time, so that most windows fit in the
/// run under way and a new one (its CMP fetched, the arm reset and settled for 0.3 s) starts rarely.
const MOVEMENT_S: f64 = 30.0;
/// The fewest periods a window spans: two status queries (~0.3 ms each) bound its ends, so its time is
/// known to ~0.1 %.
const MIN_WINDOW_PERIODS: u64 = 2000;
/// Alternated rounds for the ratios, and the periods (round trips) each window of a round spans.
const ROUNDS: usize = 7;
const ROUND_PERIODS: u64 = 4000;
const NAME: &str = "lockstep-bench-reach";
const QUERY: Duration = Duration::from_secs(10);

/// CPU time [ns] and times scheduled of every thread of process `pid` so far (Linux: the kernel's
/// `schedstat`; zero elsewhere).
fn scheduled(pid: u32) -> (u64, u64) {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else { return (0, 0) };
    let mut sum = (0, 0);
    for task in tasks.flatten() {
        let Ok(s) = std::fs::read_to_string(task.path().join("schedstat")) else { continue };
        let v: Vec<u64> = s.split_whitespace().filter_map(|w| w.parse().ok()).collect();
        if let [cpu, _, slices] = v[..] {
            sum = (sum.0 + cpu, sum.1 + slices);
        }
    }
    sum
}

/// What processes did over a window: per period (round trip), µs of CPU and times scheduled.
struct Load(Vec<(&'static str, f64, f64)>);

impl Load {
    fn measure<T>(pids: &[(&'static str, u32)], per: impl FnOnce() -> (T, u64)) -> (T, Load) {
        let before: Vec<_> = pids.iter().map(|&(_, pid)| scheduled(pid)).collect();
        let (value, n) = per();
        let n = n.max(1) as f64;
        let load = pids
            .iter()
            .zip(before)
            .map(|(&(name, pid), (cpu, slices))| {
                let (cpu1, slices1) = scheduled(pid);
                (name, cpu1.saturating_sub(cpu) as f64 / n / 1e3, slices1.saturating_sub(slices) as f64 / n)
            })
            .collect();
        (value, Load(load))
    }
}

impl std::fmt::Display for Load {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        for (i, (name, cpu, slices)) in self.0.iter().enumerate() {
            write!(f, "{}{name} {cpu:.0} µs CPU, scheduled {slices:.1}x", if i == 0 { "" } else { "; " })?;
        }
        Ok(())
    }
}

/// The plant, the database and the executor as the product runs them, and a session of this process that
/// asks them what they do (it subscribes to nothing, so it adds no traffic to the loop).
struct Loop {
    rt: tokio::runtime::Runtime,
    session: Session,
    keys: Keys,
    exec: ExecutorClient,
    period: f64,
    job: Option<u64>,
    /// ns per period of the last window: how long to wait for the next one.
    estimate_ns: f64,
    /// The endpoint this process listens on (an observer connects to it too, so that this process sees its
    /// subscription).
    held: LoopbackEndpoint,
    endpoints: Vec<String>,
    data: tempfile::TempDir,
    recordings: u32,
    plant: Process,
    executor: Process,
    _database: Process,
}

impl Loop {
    fn start() -> Self {
        let rt = tokio::runtime::Builder::new_multi_thread().worker_threads(1).enable_all().build().unwrap();
        let data = tempfile::tempdir().unwrap();
        let dir = data.path().to_str().unwrap().to_string();
        let plant = Process::start_listening("plant-sim", &["run"], &[]);
        let database =
            Process::start_listening("database", &["run", "--data-dir", &dir], &[&plant.endpoint()]);
        let executor = Process::start_listening(
            "executor",
            &["run", "--data-dir", &dir],
            &[&plant.endpoint(), &database.endpoint()],
        );
        let endpoints = vec![plant.endpoint(), database.endpoint(), executor.endpoint()];
        let held = LoopbackEndpoint::reserve().unwrap();
        let keys = Keys::default();
        let (session, period) = rt.block_on(async {
            let session =
                protocol::zenoh::open(loopback_config(Some(held.as_str()), &endpoints)).await.unwrap();
            for (c, i) in [("plant-sim", "lwr"), ("database", "main"), ("executor", "lwr")] {
                wait_alive(&session, &keys.alive(c, i), Duration::from_secs(60)).await.unwrap();
            }
            let db = DbClient::new(&session, &keys);
            while db.demonstrations().await.is_err() {
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            let (a, b) = ([-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0], [0.5, 0.9, 0.3, -0.8, 0.3, 0.9, 0.3]);
            test_support::fixtures::store_minimum_jerk(&session, &keys, NAME, &a, &b, MOVEMENT_S, 1200).await;
            let info: RobotInfo = get_json::<(), _>(&session, &keys.info(), None, QUERY).await.unwrap();
            (session, info.period)
        });
        let exec = ExecutorClient::new(&session, &keys);
        Self {
            rt,
            session,
            keys,
            exec,
            period,
            job: None,
            estimate_ns: 200_000.0,
            held,
            endpoints,
            data,
            recordings: 0,
            plant,
            executor,
            _database: database,
        }
    }

    fn status(&self, job: u64) -> RunJob {
        self.rt.block_on(self.exec.status(job, false)).unwrap()
    }

    /// The robot's seq now and when the answer came.
    fn robot_seq(&self) -> (Instant, u64) {
        let s: ModeStatus =
            self.rt.block_on(get_json::<(), _>(&self.session, &self.keys.mode(), None, QUERY)).unwrap();
        (Instant::now(), s.seq)
    }

    /// Stop the run under way: a run left going would share the two cores with whatever is measured next.
    fn finish_job(&mut self) {
        if let Some(id) = self.job.take() {
            let _ = self.rt.block_on(self.exec.cancel(id));
            while !self.status(id).status.is_done() {
                std::thread::sleep(Duration::from_millis(10));
            }
        }
    }

    /// A run in its movement with at least `periods` (and a margin) left before its end.
    fn ensure_moving(&mut self, periods: u64) {
        let room = 1.5 * periods as f64 * self.period + 0.5;
        assert!(room < MOVEMENT_S, "a window of {periods} periods does not fit in one movement");
        loop {
            if let Some(id) = self.job {
                let s = self.status(id);
                match s.status {
                    JobStatus::Running if s.progress <= 0.0 => {
                        std::thread::sleep(Duration::from_millis(5));
                        continue;
                    }
                    JobStatus::Running if s.duration - s.progress >= room => return,
                    JobStatus::Running | JobStatus::Completed => self.finish_job(),
                    other => panic!("job {id} ended {other:?}: {:?} {:?}", s.outcome, s.error),
                }
            }
            let req = RunRequest {
                cmp: NAME.into(),
                kappa: 1.0,
                controller: Controller::High,
                options: RunOptions { reset_to_start: true, ..RunOptions::default() },
                // The recording and the database's record are written after the loop, outside any window.
                record: false,
            };
            self.job = Some(self.rt.block_on(self.exec.start(&req)).unwrap().job);
        }
    }

    /// A window of at least `periods` periods inside the movement: its time and its periods.
    fn window(&mut self, periods: u64) -> (Duration, u64) {
        let periods = periods.max(MIN_WINDOW_PERIODS);
        loop {
            self.ensure_moving(periods);
            let (t0, s0) = self.robot_seq();
            std::thread::sleep(Duration::from_nanos((periods as f64 * self.estimate_ns) as u64));
            let (t1, s1) = self.robot_seq();
            let s = self.status(self.job.unwrap());
            // Still in the movement at the window's end: the loop ran throughout.
            if s.status == JobStatus::Running && s.progress < s.duration && s1 > s0 {
                let elapsed = t1.duration_since(t0);
                self.estimate_ns = elapsed.as_nanos() as f64 / (s1 - s0) as f64;
                return (elapsed, s1 - s0);
            }
        }
    }

    /// The time of `iters` periods, from a window of at least as many.
    fn periods(&mut self, iters: u64) -> Duration {
        let (elapsed, n) = self.window(iters);
        elapsed.mul_f64(iters as f64 / n as f64)
    }

    /// ns per period of one window of `periods`, and what the processes (and `observer`) did.
    fn round(&mut self, periods: u64, observer: Option<&Process>) -> (f64, Load) {
        let mut pids = vec![("plant", self.plant.child.id()), ("executor", self.executor.child.id())];
        pids.extend(observer.map(|o| ("reach record", o.child.id())));
        let ((elapsed, n), load) = Load::measure(&pids, || {
            let (elapsed, n) = self.window(periods);
            ((elapsed, n), n)
        });
        self.finish_job();
        (elapsed.as_nanos() as f64 / n as f64, load)
    }

    /// `reach record` attached to every stage and to this process, once its subscription to `reach/**`
    /// has reached this process (declared to every peer at once, it has then reached the stages).
    fn attach_recorder(&mut self) -> Process {
        self.recordings += 1;
        let out = self.data.path().join(format!("traffic-{}.mcap", self.recordings));
        let mut args = vec!["record", "--out", out.to_str().unwrap(), "--no-multicast-scouting"];
        for e in self.endpoints.iter().map(String::as_str).chain([self.held.as_str()]) {
            args.extend(["--connect", e]);
        }
        let recorder = Process::start("reach", &args);
        let probe =
            self.session.declare_publisher(format!("{}/bench/probe", self.keys.prefix())).wait().unwrap();
        let deadline = Instant::now() + Duration::from_secs(30);
        while !probe.matching_status().wait().unwrap().matching() {
            assert!(Instant::now() < deadline, "reach record did not subscribe within 30 s");
            std::thread::sleep(Duration::from_millis(20));
        }
        std::thread::sleep(Duration::from_millis(300));
        recorder
    }
}

impl Drop for Loop {
    fn drop(&mut self) {
        self.finish_job();
    }
}

/// This process's end of a bare zenoh ping-pong: the robot's lockstep control publisher and its hand-off
/// (subscriber callback → channel → this thread), against an echo process that answers from its
/// subscriber callback (`host-floor`'s, the least a zenoh client can do).
struct PingPong {
    ping: Publisher<'static>,
    pong: Receiver<u64>,
    k: u64,
    echo: Process,
    _subscriber: Subscriber<()>,
    _session: Session,
    _held: LoopbackEndpoint,
}

impl PingPong {
    fn start() -> Self {
        let held = LoopbackEndpoint::reserve().unwrap();
        let session = protocol::zenoh::open(loopback_config(Some(held.as_str()), &[])).wait().unwrap();
        let keys = Keys::default();
        let ping = declare_control_publisher(
            &session,
            keys.floor("ping"),
            Encoding::APPLICATION_OCTET_STREAM,
            true,
            ControlLinkArgs::default(),
        )
        .unwrap();
        let (tx, pong) = mpsc::channel();
        let subscriber = session
            .declare_subscriber(keys.floor("pong"))
            .callback(move |s| {
                if let Ok(k) = <[u8; 8]>::try_from(s.payload().to_bytes().as_ref()) {
                    let _ = tx.send(u64::from_le_bytes(k));
                }
            })
            .wait()
            .unwrap();
        let echo = Process::start("host-floor", &["--echo-zenoh", held.as_str(), "--over", "zenoh"]);
        let mut p = Self { ping, pong, k: 0, echo, _subscriber: subscriber, _session: session, _held: held };
        let deadline = Instant::now() + Duration::from_secs(30);
        while !p.round_trip(Duration::from_millis(50)) {
            assert!(Instant::now() < deadline, "the echo process did not answer within 30 s");
        }
        p
    }

    /// One round trip; false if the echo did not come within `timeout`.
    fn round_trip(&mut self, timeout: Duration) -> bool {
        self.k += 1;
        self.ping.put(self.k.to_le_bytes().to_vec()).wait().unwrap();
        let deadline = Instant::now() + timeout;
        loop {
            match self.pong.recv_timeout(deadline.saturating_duration_since(Instant::now())) {
                Ok(k) if k == self.k => return true,
                Ok(_) => continue,
                Err(_) => return false,
            }
        }
    }

    fn round_trips(&mut self, n: u64) -> Duration {
        let start = Instant::now();
        for _ in 0..n {
            assert!(self.round_trip(Duration::from_secs(5)), "the echo stopped answering");
        }
        start.elapsed()
    }

    /// ns per round trip of `n`, and what the two ends did.
    fn round(&mut self, n: u64) -> (f64, Load) {
        let pids = [("this process", std::process::id()), ("echo", self.echo.child.id())];
        let (elapsed, load) = Load::measure(&pids, || (self.round_trips(n), n));
        (elapsed.as_nanos() as f64 / n as f64, load)
    }
}

/// The median and half the range.
fn summary(mut v: Vec<f64>) -> (f64, f64) {
    v.sort_by(f64::total_cmp);
    (v[v.len() / 2], (v[v.len() - 1] - v[0]) / 2.0)
}

fn lockstep(c: &mut Criterion) {
    let mut ping_pong = PingPong::start();
    let mut lockstep = Loop::start();
    let mut group = c.benchmark_group("lockstep");
    group.sample_size(10).warm_up_time(Duration::from_secs(2)).measurement_time(Duration::from_secs(8));
    group.bench_function("zenoh_ping_pong_reference", |b| b.iter_custom(|n| ping_pong.round_trips(n)));
    group.bench_function("period_c_high", |b| b.iter_custom(|n| lockstep.periods(n)));
    lockstep.finish_job();
    let recorder = lockstep.attach_recorder();
    group.bench_function("period_c_high_recorded", |b| b.iter_custom(|n| lockstep.periods(n)));
    lockstep.finish_job();
    drop(recorder);
    group.finish();

    let (mut rate, mut observed) = (Vec::new(), Vec::new());
    for round in 0..ROUNDS {
        let (pp, pp_load) = ping_pong.round(ROUND_PERIODS);
        let (bare, bare_load) = lockstep.round(ROUND_PERIODS, None);
        let recorder = lockstep.attach_recorder();
        let (seen, seen_load) = lockstep.round(ROUND_PERIODS, Some(&recorder));
        drop(recorder);
        eprintln!(
            "round {round}: ping-pong {pp:.0} ns/round trip ({pp_load}); lockstep {bare:.0} ns/period, {:.2}x \
             the ping-pong's rate ({bare_load}); recorded {seen:.0} ns/period, {:.2}x unrecorded ({seen_load})",
            pp / bare,
            bare / seen
        );
        rate.push(pp / bare);
        observed.push(bare / seen);
    }
    for (name, v) in [("rate_over_ping_pong", rate), ("observed_over_unobserved", observed)] {
        let (median, spread) = summary(v);
        println!("test lockstep/{name} ... bench: {:.0} permille (+/- {:.0})", 1e3 * median, 1e3 * spread);
    }
}

criterion_group!(benches, lockstep);
criterion_main!(benches);
