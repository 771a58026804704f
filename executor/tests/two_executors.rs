//! Two executor processes on one robot (real plant-sim, database and executors, lockstep), as when a
//! second executor is started by mistake: both serve the same keys, so every run request reaches both
//! (zenoh delivers a query to every matching queryable; `ExecutorClient` reads the first reply). The robot's lease lets exactly one of them
//! command it: the other's job fails with the robot's `leased` refusal naming the winner, commands
//! nothing and stores nothing — also when it asks to teleport the arm to its start while the winner
//! moves: the winner's arm moves on without a jump.
//!
//! Needs the stage binaries (`cargo build --release --bins`).

use std::time::{Duration, Instant};

use protocol::client::DbClient;
use protocol::codec::{encode_json, json_encoding};
use protocol::msg::executor::{leaf, schema, Controller, RunJob, RunOutcome, RunRequest};
use protocol::msg::robot::{schema as robot_schema, ModeRequest, ModeStatus};
use protocol::msg::{ErrorReply, JobStatus};
use protocol::query::get_json;
use protocol::zenoh::query::ConsolidationMode;
use protocol::zenoh::Session;
use protocol::Keys;
use test_support::process::Process;

const FROM: [f64; 7] = [-0.5, 0.4, 0.0, -1.4, 0.0, 0.6, 0.0];
const TO: [f64; 7] = [0.0, 0.6, 0.2, -1.1, 0.2, 0.8, 0.2];

fn request() -> RunRequest {
    let mut req = RunRequest { cmp: "long".into(), controller: Controller::Low, ..RunRequest::default() };
    req.options.reset_to_start = true;
    req
}

/// Every executor's reply to one query (a body: a run request; none: a status or cancel selector).
async fn ask_all(
    session: &Session,
    selector: &str,
    body: Option<&RunRequest>,
) -> Vec<Result<RunJob, ErrorReply>> {
    // Every reply: zenoh's default consolidation keeps one sample per key, and both reply on the same key.
    let mut get =
        session.get(selector).consolidation(ConsolidationMode::None).timeout(Duration::from_secs(10));
    if let Some(req) = body {
        get = get.payload(encode_json(req)).encoding(json_encoding(schema::RUN_REQUEST));
    }
    let replies = get.await.unwrap();
    let mut all = Vec::new();
    while let Ok(reply) = replies.recv_async().await {
        all.push(match reply.result() {
            Ok(sample) => Ok(serde_json::from_slice(&sample.payload().to_bytes()).unwrap()),
            Err(e) => Err(serde_json::from_slice(&e.payload().to_bytes()).unwrap()),
        });
    }
    all
}

/// The jobs numbered `job` of every executor that has one, once none of them is running.
async fn finished(session: &Session, keys: &Keys, job: u64) -> Vec<RunJob> {
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        let jobs: Vec<RunJob> = ask_all(session, &format!("{}?job={job}", keys.executor(leaf::STATUS)), None)
            .await
            .into_iter()
            .filter_map(Result::ok)
            .collect();
        if jobs.iter().all(|j| j.status != JobStatus::Running) {
            return jobs;
        }
        assert!(Instant::now() < deadline, "job {job} still running after 120 s: {jobs:?}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Of two executors' jobs, the one that ran (completed) and the one the robot refused (failed).
fn winner_and_loser(jobs: Vec<RunJob>) -> (RunJob, RunJob) {
    assert_eq!(jobs.len(), 2, "{jobs:?}");
    let (mut won, mut lost): (Vec<_>, Vec<_>) =
        jobs.into_iter().partition(|j| j.status == JobStatus::Completed);
    assert!(won.len() == 1 && lost.len() == 1, "not one completed and one failed: {won:?} {lost:?}");
    let (won, lost) = (won.remove(0), lost.remove(0));
    assert_eq!(won.outcome, Some(RunOutcome::Completed));
    refused_by_the_lease(&lost);
    (won, lost)
}

async fn mode_status(session: &Session, keys: &Keys) -> ModeStatus {
    let req = ModeRequest::default();
    get_json(session, &keys.mode(), Some((robot_schema::MODE_REQUEST, &req)), Duration::from_secs(5))
        .await
        .unwrap()
}

fn refused_by_the_lease(job: &RunJob) {
    assert_eq!(job.status, JobStatus::Failed, "{job:?}");
    assert_eq!(job.outcome, None, "the refused job ran: {job:?}");
    let error = job.error.as_deref().unwrap_or_default();
    assert!(
        error.contains("leased: ") && error.contains("refused: the robot is leased to `executor (zenoh "),
        "the job did not fail on the robot's lease: {error}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_second_executor_cannot_take_the_robot_from_a_running_one() {
    let data = tempfile::tempdir().unwrap();
    let dir = data.path().to_str().unwrap().to_string();
    let plant = Process::start_listening("plant-sim", &["run"], &[]);
    let database = Process::start_listening("database", &["run", "--data-dir", &dir], &[&plant.endpoint()]);
    let connect = [plant.endpoint(), database.endpoint()];
    let connect: Vec<&str> = connect.iter().map(String::as_str).collect();
    let second_dir = data.path().join("second");
    let executors = [
        Process::start_listening("executor", &["run", "--data-dir", &dir], &connect),
        Process::start_listening("executor", &["run", "--data-dir", second_dir.to_str().unwrap()], &connect),
    ];
    let mut endpoints = vec![plant.endpoint(), database.endpoint()];
    endpoints.extend(executors.iter().map(Process::endpoint));
    let session = test_support::session::connected_to(&endpoints).await;
    let keys = Keys::default();
    for who in ["plant-sim/**", "database/**", "executor/**"] {
        protocol::session::wait_alive(&session, &format!("reach/alive/{who}"), Duration::from_secs(60))
            .await
            .unwrap();
    }
    // Both executors answer (an unknown job, each its own error).
    let deadline = Instant::now() + Duration::from_secs(30);
    while ask_all(&session, &format!("{}?job=99", keys.executor(leaf::STATUS)), None).await.len() < 2 {
        assert!(Instant::now() < deadline, "the two executors do not both answer");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let before = mode_status(&session, &keys).await;
    // 8 s of movement: ~2 s of lockstep wall time, long enough to ask again while it moves.
    test_support::fixtures::store_minimum_jerk(&session, &keys, "long", &FROM, &TO, 8.0, 400).await;
    let run_key = keys.executor(leaf::RUN);

    // 1. Both take the request; one runs, the robot refuses the other.
    let started = ask_all(&session, &run_key, Some(&request())).await;
    assert_eq!(started.len(), 2, "{started:?}");
    assert!(started.iter().all(|r| r.as_ref().is_ok_and(|j| j.job == 1)), "{started:?}");
    let (first, _) = winner_and_loser(finished(&session, &keys, 1).await);

    // 2. Again, and while it moves a third request: the executor running says busy, the other asks the
    //    robot to teleport the arm (reset_to_start) and is refused.
    let started = ask_all(&session, &run_key, Some(&request())).await;
    assert!(started.iter().all(|r| r.as_ref().is_ok_and(|j| j.job == 2)), "{started:?}");
    let deadline = Instant::now() + Duration::from_secs(60);
    loop {
        let jobs = ask_all(&session, &format!("{}?job=2", keys.executor(leaf::STATUS)), None).await;
        if jobs.iter().flatten().any(|j| j.status == JobStatus::Running && j.progress > 0.5) {
            break;
        }
        assert!(
            jobs.iter().flatten().any(|j| j.status == JobStatus::Running),
            "both jobs ended before the third request: {jobs:?}"
        );
        assert!(Instant::now() < deadline, "the second run did not get going: {jobs:?}");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let third = ask_all(&session, &run_key, Some(&request())).await;
    assert_eq!(third.len(), 2, "{third:?}");
    assert!(third.iter().any(|r| r.as_ref().is_err_and(|e| e.kind == "busy")), "{third:?}");
    assert!(third.iter().any(|r| r.as_ref().is_ok_and(|j| j.job == 3)), "{third:?}");
    let refused = finished(&session, &keys, 3).await;
    assert_eq!(refused.len(), 1, "{refused:?}");
    refused_by_the_lease(&refused[0]);
    assert!(refused[0].error.as_deref().unwrap().contains("reset refused"), "{:?}", refused[0]);
    let (second, _) = winner_and_loser(finished(&session, &keys, 2).await);

    // The database holds the two runs that ran and nothing of the refused ones.
    let db = DbClient::new(&session, &keys);
    let runs = db.runs(Some("long")).await.unwrap();
    assert_eq!(runs.len(), 2, "{runs:?}");
    assert!(runs.iter().all(|r| r.outcome == RunOutcome::Completed), "{runs:?}");
    let mut samples = Vec::new();
    for job in [1, 2] {
        let selector = format!("{}?job={job};samples=true", keys.executor(leaf::STATUS));
        let ran = ask_all(&session, &selector, None).await.into_iter().flatten();
        let ran: Vec<RunJob> = ran.filter(|j| j.status == JobStatus::Completed).collect();
        assert_eq!(ran.len(), 1, "job {job}: {ran:?}");
        samples.push(ran[0].samples.clone().expect("the samples asked for"));
    }
    assert!(samples[0].len() > 7000, "{} rows", samples[0].len());
    assert_eq!(samples[0].len(), samples[1].len());
    // The arm moved continuously through both runs: a reset honoured mid-run would teleport it back to
    // the start (≥ 0.1 rad on some joint), where this movement moves a joint at most 0.12 mrad a period.
    let mut largest_step = 0.0f64;
    for s in &samples {
        for k in 1..s.len() {
            for j in 0..7 {
                largest_step = largest_step.max((s.q[k * 7 + j] - s.q[(k - 1) * 7 + j]).abs());
            }
        }
    }
    assert!(largest_step < 0.01, "the arm jumped {largest_step} rad in one period");
    // No command of the refused executor reached the robot (it is refused before it commands).
    let after = mode_status(&session, &keys).await;
    assert_eq!(after.commands_rejected, before.commands_rejected, "{after:?}");
    eprintln!(
        "two executors, three requests: two runs of {} rows (sum of means {:.1} and {:.1}; largest step of a \
         joint in a period {largest_step:.2e} rad); the other executor refused by the lease three times",
        samples[0].len(),
        first.tracking.as_ref().unwrap().sum_mean,
        second.tracking.as_ref().unwrap().sum_mean
    );
}
