//! An executor SIGKILLed in the middle of a recorded run, with real plant-sim, database and executor
//! processes, in lockstep and on the wall clock: the robot ends in a damped hold (its watchdog), and the
//! database notices the executor's liveliness token go and stores the run as `aborted` with every sample
//! it had acknowledged — contiguous rows from the movement's start up to shortly before the kill.
//!
//! Needs the stage binaries (`cargo build --release --bins`).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use protocol::client::{DbClient, ExecutorClient};
use protocol::codec::decode_cdr;
use protocol::msg::executor::{leaf, Controller, RunOutcome, RunRequest, TrackingSample};
use protocol::msg::robot::{schema, ModeRequest, ModeStatus, RobotMode};
use protocol::msg::JobStatus;
use protocol::query::get_json;
use protocol::Keys;
use test_support::process::Process;

/// A reach long enough to be killed in the middle of, from and to (rad).
const FROM: [f64; 7] = [-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0];
const TO: [f64; 7] = [0.0, 0.6, 0.2, -1.1, 0.2, 0.8, 0.2];

struct Stages {
    _plant: Process,
    _database: Process,
    executor: Process,
    session: protocol::zenoh::Session,
    keys: Keys,
    _data: tempfile::TempDir,
}

async fn start(plant_args: &[&str], executor_args: &[&str]) -> Stages {
    let data = tempfile::tempdir().unwrap();
    let dir = data.path().to_str().unwrap().to_string();
    let mut args = vec!["run"];
    args.extend(plant_args);
    let plant = Process::start_listening("plant-sim", &args, &[]);
    let database = Process::start_listening("database", &["run", "--data-dir", &dir], &[&plant.endpoint()]);
    let mut args = vec!["run", "--data-dir", &dir];
    args.extend(executor_args);
    let executor = Process::start_listening("executor", &args, &[&plant.endpoint(), &database.endpoint()]);
    let session =
        test_support::session::connected_to(&[plant.endpoint(), database.endpoint(), executor.endpoint()])
            .await;
    let keys = Keys::default();
    for who in ["plant-sim/**", "database/**", "executor/**"] {
        protocol::session::wait_alive(&session, &format!("reach/alive/{who}"), Duration::from_secs(60))
            .await
            .unwrap();
    }
    Stages { _plant: plant, _database: database, executor, session, keys, _data: data }
}

async fn mode_status(s: &Stages) -> ModeStatus {
    let req = ModeRequest::default();
    get_json(&s.session, &s.keys.mode(), Some((schema::MODE_REQUEST, &req)), Duration::from_secs(5))
        .await
        .unwrap()
}

/// What one kill measured.
struct Killed {
    /// The newest movement time the executor's live stream showed before the kill [s].
    live_time: f64,
    rows: usize,
    stored_time: f64,
    to_aborted: Duration,
    to_hold: Duration,
}

/// Run a `duration` s reach (`lockstep`: on a lockstep robot), SIGKILL the executor once its live stream shows `kill_at` s of movement, and
/// check what the database and the robot did.
async fn kill_mid_run(s: &mut Stages, lockstep: bool, duration: f64, kill_at: f64) -> Killed {
    test_support::fixtures::store_minimum_jerk(&s.session, &s.keys, "long", &FROM, &TO, duration, 400).await;
    let newest: Arc<Mutex<Option<TrackingSample>>> = Arc::default();
    let sink = newest.clone();
    let _tracking = s
        .session
        .declare_subscriber(s.keys.executor(leaf::TRACKING))
        .callback(move |sample| {
            if let Ok(t) = decode_cdr::<TrackingSample>(&sample.payload().to_bytes()) {
                *sink.lock().unwrap() = Some(t);
            }
        })
        .await
        .unwrap();
    let exec = ExecutorClient::new(&s.session, &s.keys);
    let db = DbClient::new(&s.session, &s.keys);
    let req = RunRequest { cmp: "long".into(), controller: Controller::High, ..RunRequest::default() };
    let job = exec.start(&req).await.unwrap();
    let deadline = Instant::now() + Duration::from_secs(120);
    let live_time = loop {
        let t = newest.lock().unwrap().as_ref().map_or(0.0, |t| t.time);
        if t >= kill_at {
            break t;
        }
        let status = exec.status(job.job, false).await.unwrap();
        assert!(matches!(status.status, JobStatus::Running), "the run ended before the kill: {status:?}");
        assert!(Instant::now() < deadline, "the movement did not reach {kill_at} s within 120 s");
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    s.executor.signal("KILL");
    let killed = Instant::now();
    let live_time = newest.lock().unwrap().as_ref().map_or(live_time, |t| t.time);
    assert!(s.executor.wait_exit(Duration::from_secs(5)).is_some(), "the executor did not die");

    let (run, to_aborted) = loop {
        let runs = db.runs(Some("long")).await.unwrap();
        if let Some(r) = runs.into_iter().next() {
            break (r, killed.elapsed());
        }
        assert!(killed.elapsed() < Duration::from_secs(30), "no run stored within 30 s of the kill");
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    let RunOutcome::Aborted(reason) = &run.outcome else { panic!("the lost run is not aborted: {run:?}") };
    assert!(reason.starts_with("executor lost: its liveliness token"), "{reason}");
    assert_eq!(run.tracking["job"], serde_json::json!(job.job), "{run:?}");
    assert_eq!(run.recording, None);

    let samples = db.run_samples(run.id).await.unwrap();
    let rows = samples.len();
    assert!(rows > 0, "the aborted run holds no sample");
    samples.check_shape(7).unwrap();
    assert_eq!(run.tracking["samples"], serde_json::json!(rows));
    for k in 1..rows {
        // Lockstep answers every state; on the wall clock a state the loop saw late has no row of its own.
        if lockstep {
            assert_eq!(samples.seq[k], samples.seq[k - 1] + 1, "row {k}: a gap in the stored samples");
        }
        assert!(samples.seq[k] > samples.seq[k - 1], "row {k}: seq does not increase");
        assert!(samples.time[k] > samples.time[k - 1], "row {k}: time does not increase");
    }
    assert!(
        samples.time[0] < 0.01,
        "the stored samples start at t = {} s, not the movement's start",
        samples.time[0]
    );
    let stored_time = samples.time[rows - 1];
    assert!(stored_time <= live_time + 0.5, "stored up to {stored_time} s, beyond what ran ({live_time} s)");

    let (to_hold, status) = loop {
        let status = mode_status(s).await;
        if status.mode == RobotMode::Hold {
            break (killed.elapsed(), status);
        }
        assert!(
            killed.elapsed() < Duration::from_secs(10),
            "the robot is still in {:?} 10 s after its executor died: {status:?}",
            status.mode
        );
        tokio::time::sleep(Duration::from_millis(5)).await;
    };
    eprintln!(
        "killed at t = {live_time:.3} s of the movement: stored as aborted run {} after {to_aborted:?} with \
         {rows} samples up to t = {stored_time:.3} s; robot in hold ({:?}) after {to_hold:?}",
        run.id, status.hold_reason
    );
    Killed { live_time, rows, stored_time, to_aborted, to_hold }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_executor_killed_mid_run_in_lockstep_leaves_the_run_aborted_with_its_samples() {
    let mut s = start(&[], &[]).await;
    let k = kill_mid_run(&mut s, true, 60.0, 3.0).await;
    // The loss is bounded in wall time (≤ 0.5 s of streaming), which lockstep turns into more movement
    // time; what arrived is a prefix of what ran.
    assert!(k.stored_time <= k.live_time + 0.5 && k.rows >= 1000, "{} rows up to {}", k.rows, k.stored_time);
    assert!(k.to_aborted < Duration::from_secs(5), "{:?}", k.to_aborted);
    assert!(k.to_hold < Duration::from_secs(5), "{:?}", k.to_hold);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_executor_killed_mid_run_in_real_time_leaves_the_run_aborted_with_its_samples() {
    let mut s = start(&["--clock", "realtime", "--low-latency-link"], &["--low-latency-link"]).await;
    let k = kill_mid_run(&mut s, false, 20.0, 2.0).await;
    // On the wall clock the writer keeps up: at most the chunk not handed over (0.1 s) and one in flight
    // are missing.
    assert!(k.stored_time >= k.live_time - 0.5, "stored up to {} s of {} s", k.stored_time, k.live_time);
    assert!(k.to_aborted < Duration::from_secs(5), "{:?}", k.to_aborted);
    assert!(k.to_hold < Duration::from_secs(1), "{:?}", k.to_hold);
}
