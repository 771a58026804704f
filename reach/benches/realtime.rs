//! The real-time figure of docs/BENCHMARKS.md: a 60 s C_high run at 1 kHz between separate processes
//! (plant-sim `--clock realtime`, the executor, the database, on loopback; robot and executor under
//! SCHED_FIFO 50 and on zenoh's low-latency link, as `reach --realtime` runs them). The robot counts the
//! periods that did not get the command answering their state in time, and measures the command latency
//! (state k published → command k received).
//!
//! A run is read against the host's floor, measured before and after it: `host-floor` (the same schedule
//! answered by a bare loopback echo in a second process, no zenoh) and `host-floor --over
//! zenoh-low-latency` (the echo carried by zenoh). A host whose bare echo misses more than the target
//! cannot judge a loop against it: the host is then reported noisy, and the run's figure is not the
//! loop's.
//!
//! With `fri`, the robot is plant-sim as a KUKA controller behind `fri-bridge` (FRI 1.x over UDP, the
//! bridge on the control link): the bridge counts the periods and measures the latency on its side, and
//! the KRC the whole round trip (its packet out → the answer in), printed beside the direct figures', and
//! the bridge its own time per cycle (the KRC's packet in → state out plus the command in → its answer
//! out), against the target of at most 100 µs p99 added to the command path.
//!
//! With `observers=N`, the stages start with access control on (as `reach up --realtime` starts them) and
//! the run is made four times in turn, without observers and with N `reach record` processes attached at
//! the launcher with its `observer.json5` (every publication under `reach/**` into an MCAP file, as a
//! dashboard or a recording would): each run's stale periods beside the others', and how many of the
//! robot's states each observer received of those published while it listened (by their seq).
//!
//! `cargo build --release --bins && cargo bench -p reach --bench realtime [-- SECONDS] [fri] [observers=N]`

use std::path::Path;
use std::time::Duration;

use host_floor::FloorReport;
use protocol::client::ExecutorClient;
use protocol::msg::executor::{Controller, RunOptions};
use protocol::msg::robot::{schema, ModeRequest, ModeStatus, RobotState};
use protocol::msg::JobStatus;
use protocol::query::get_json;
use protocol::recording::McapFile;
use reach::experiment::run;
use reach::stages::{workspace_root, Launch};
use reach::world::{World, WorldOptions};
use test_support::process::Process;

/// The target: at most this fraction of the commands missed or late.
const TARGET: f64 = 0.001;
/// With `fri`: the most the bridge may add to the command path, p99 [µs].
const BRIDGE_TARGET_US: f64 = 100.0;
/// How long the floors are measured before (TCP, then zenoh) and after (TCP) the run [s].
const FLOOR_SECONDS: f64 = 20.0;
const ZENOH_FLOOR_SECONDS: f64 = 10.0;
const FLOOR_AFTER_SECONDS: f64 = 10.0;
/// The robot, the executor and the floor's two processes run under SCHED_FIFO at this priority.
const RT_PRIORITY: &str = "50";

fn host_floor(over: &str, seconds: f64) -> FloorReport {
    let out = std::process::Command::new(test_support::process::binary("host-floor"))
        .args(["--json", "--over", over, "--seconds", &seconds.to_string(), "--rt-priority", RT_PRIORITY])
        .output()
        .expect("run host-floor");
    assert!(out.status.success(), "host-floor: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("host-floor's JSON report")
}

async fn status(world: &World) -> ModeStatus {
    let req = ModeRequest::default();
    get_json(&world.session, &world.keys.mode(), Some((schema::MODE_REQUEST, &req)), Duration::from_secs(5))
        .await
        .expect("the robot's status")
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    // `cargo bench` passes `--bench`; a number is the run's length.
    let seconds: f64 = std::env::args().skip(1).find_map(|a| a.parse().ok()).unwrap_or(60.0);
    let fri = std::env::args().skip(1).any(|a| a == "fri");
    let observers: usize = std::env::args()
        .skip(1)
        .find_map(|a| a.strip_prefix("observers=").map(|n| n.parse().expect("observers=N: a count")))
        .unwrap_or(0);
    let floor = tokio::task::spawn_blocking(|| host_floor("tcp", FLOOR_SECONDS)).await.unwrap();
    println!("host floor (TCP echo): {floor}");
    let zenoh =
        tokio::task::spawn_blocking(|| host_floor("zenoh-low-latency", ZENOH_FLOOR_SECONDS)).await.unwrap();
    println!("zenoh floor (low-latency echo): {zenoh}");
    let data = std::env::temp_dir().join(format!("reach-realtime-{}", std::process::id()));
    let logs = data.join("logs");
    std::fs::create_dir_all(&logs).expect("the log directory");
    // A 200 ms watchdog (default 20 ms): one stall must show in the figures, not end the run.
    let watchdog = ["--watchdog-ms", "200"];
    let link = ["--rt-priority", RT_PRIORITY, "--low-latency-link"];
    let mut plant_args: Vec<String> =
        ["--clock", "realtime", "--rt-priority", RT_PRIORITY].map(String::from).to_vec();
    let fri_bridge = if fri {
        Some(watchdog.iter().chain(&link).map(|s| s.to_string()).collect())
    } else {
        plant_args.extend(watchdog.iter().chain(&link[2..]).map(|s| s.to_string()));
        None
    };
    let options = WorldOptions {
        data_dir: data.clone(),
        plant_args,
        fri_bridge,
        executor_args: link.map(String::from).to_vec(),
        launch: Launch {
            dir: workspace_root(),
            log: "warn,plant_sim=info".into(),
            log_dir: Some(logs.clone()),
            ..Launch::default()
        },
        secure: observers > 0,
        ..WorldOptions::default()
    };
    let mut world = World::start(&options).await.expect("the stages start");
    let (a, b) = ([-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0], [0.5, 0.9, 0.3, -0.8, 0.3, 0.9, 0.3]);
    test_support::fixtures::store_minimum_jerk(&world.session, &world.keys, "slow", &a, &b, seconds, 1200)
        .await;
    let exec = ExecutorClient::new(&world.session, &world.keys);
    if observers > 0 {
        observed(&world, &exec, observers).await;
        drop(world);
        let _ = std::fs::remove_dir_all(&data);
        let floor_after =
            tokio::task::spawn_blocking(|| host_floor("tcp", FLOOR_AFTER_SECONDS)).await.unwrap();
        println!("host floor after the runs: {floor_after}");
        return;
    }
    let before = status(&world).await;
    let job =
        run(&exec, "slow", 1.0, Controller::High, &RunOptions::default(), false).await.expect("the run");
    let after = status(&world).await;
    assert_eq!(job.status, JobStatus::Completed, "{job:?}");
    // Stopped as Ctrl-C stops it, the simulated KRC reports its round trips.
    world.plant.interrupt(Duration::from_secs(5));
    drop(world);
    let krc_round_trip = std::fs::read_to_string(logs.join("plant-sim.log"))
        .unwrap_or_default()
        .lines()
        .find(|l| l.contains("FRI round trip"))
        .map(|l| l[l.find("FRI round trip").unwrap_or(0)..].to_string());
    let _ = std::fs::remove_dir_all(&data);
    let floor_after = tokio::task::spawn_blocking(|| host_floor("tcp", FLOOR_AFTER_SECONDS)).await.unwrap();
    println!("host floor after the run: {floor_after}");

    let streamed = after.periods_streamed - before.periods_streamed;
    let stale = after.periods_stale - before.periods_stale;
    let (late, missed) =
        (after.commands_late - before.commands_late, after.commands_missed - before.commands_missed);
    let latency = after.command_latency.expect("command latency");
    let fraction = stale as f64 / streamed as f64;
    println!(
        "reach: {streamed} periods streamed, {stale} without their command in time ({:.3} %), {late} late, \
         {missed} missed; command latency p50 {} µs, p99 {} µs, max {} µs",
        100.0 * fraction,
        latency.p50_us,
        latency.p99_us,
        latency.max_us
    );
    if let Some(l) = &krc_round_trip {
        println!("the KRC's view: {l}");
    }
    if let Some(own) = &after.bridge_latency {
        println!(
            "the bridge's own time per cycle (packet in → state out, command in → packet out): p50 {} µs, \
             p99 {} µs, max {} µs over {} cycles; target p99 ≤ {} µs: {}",
            own.p50_us,
            own.p99_us,
            own.max_us,
            own.count,
            BRIDGE_TARGET_US,
            if own.p99_us <= BRIDGE_TARGET_US { "met" } else { "not met" }
        );
    }
    let quiet = floor.stale_fraction().max(floor_after.stale_fraction()) <= TARGET;
    println!(
        "target ≤ {} %: {} ({} host)",
        100.0 * TARGET,
        if fraction <= TARGET { "met" } else { "not met" },
        if quiet {
            "quiet"
        } else {
            "noisy: its bare echo misses more than the target, the figure is the host's"
        }
    );
    let name = if fri { "realtime_fri_60s_stale_percent" } else { "realtime_60s_stale_percent" };
    println!("test {name} ... bench: {:.0} ppm (+/- 0)", 1e6 * fraction);
}

/// The states of an observer's recording: how many, and the seq span they cover (first to last).
fn states_received(path: &Path, keys: &protocol::Keys) -> (usize, u64) {
    let file = McapFile::open(path).expect("the observer's recording");
    let states = file.cdr_messages::<RobotState>(&keys.state()).expect("the recorded states");
    let span = match (states.first(), states.last()) {
        (Some((_, a)), Some((_, b))) => b.seq - a.seq + 1,
        _ => 0,
    };
    (states.len(), span)
}

/// The run four times in turn, without and with `observers` observers attached at the launcher; prints
/// each run's stale periods and what each observer received.
async fn observed(world: &World, exec: &ExecutorClient, observers: usize) {
    let config = world.observer_config.as_ref().expect("access control is on: observer.json5");
    let config = config.to_str().expect("a UTF-8 path").to_string();
    let dir = world.data_dir.join("observers");
    std::fs::create_dir_all(&dir).expect("the observers' directory");
    let mut fractions = [Vec::new(), Vec::new()];
    for round in 0..4 {
        let with = round % 2 == 1;
        let mut recorders: Vec<(Process, std::path::PathBuf)> = Vec::new();
        if with {
            for i in 0..observers {
                let out = dir.join(format!("round{round}-{i}.mcap"));
                let args = ["record", "--zenoh-config", &config, "--out", out.to_str().expect("UTF-8")];
                // Its report (JSON on stdout) is not this bench's output; the file is read below.
                let p = Process::start_with("reach", &args, |c| {
                    c.stdout(std::process::Stdio::null());
                });
                recorders.push((p, out));
            }
            // Attached: each has received states (its file grows past the header).
            let deadline = std::time::Instant::now() + Duration::from_secs(20);
            while !recorders.iter().all(|(_, out)| std::fs::metadata(out).is_ok_and(|m| m.len() > 4096)) {
                assert!(std::time::Instant::now() < deadline, "the observers did not attach within 20 s");
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
        }
        let before = status(world).await;
        let job =
            run(exec, "slow", 1.0, Controller::High, &RunOptions::default(), false).await.expect("the run");
        let after = status(world).await;
        assert_eq!(job.status, JobStatus::Completed, "{job:?}");
        let streamed = after.periods_streamed - before.periods_streamed;
        let stale = after.periods_stale - before.periods_stale;
        let fraction = stale as f64 / streamed as f64;
        fractions[usize::from(with)].push(fraction);
        let mut received = Vec::new();
        for (mut p, out) in recorders {
            p.signal("INT");
            assert!(
                p.wait_exit(Duration::from_secs(30)).is_some_and(|s| s.success()),
                "reach record did not stop"
            );
            let (n, span) = states_received(&out, &world.keys);
            received.push(format!("{n} of {span}"));
        }
        println!(
            "run {}: {} observers: {streamed} periods streamed, {stale} without their command in time ({:.3} %){}",
            round + 1,
            if with { observers } else { 0 },
            100.0 * fraction,
            if with { format!("; states received by each observer: {}", received.join(", ")) } else { String::new() }
        );
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    println!(
        "stale periods: {:.3} % without observers, {:.3} % with {observers} (means of two runs each, in turn)",
        100.0 * mean(&fractions[0]),
        100.0 * mean(&fractions[1])
    );
    println!(
        "test realtime_unobserved_stale_percent ... bench: {:.0} ppm (+/- 0)",
        1e6 * mean(&fractions[0])
    );
    println!("test realtime_observed_stale_percent ... bench: {:.0} ppm (+/- 0)", 1e6 * mean(&fractions[1]));
}
