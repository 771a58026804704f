//! The steps of the paper's experiment, each a conversation with the stages over zenoh through their
//! clients: teach a movement (simulated human + teach recorder), learn its torques (the torque learner's
//! service), run a CMP with a controller (executor).

use std::time::Duration;

use protocol::client::{ExecutorClient, HumanClient, LearnerClient, TeachClient};
use protocol::msg::executor::{Controller, RunJob, RunOptions, RunRequest};
use protocol::msg::human::GuideRequest;
use protocol::msg::learner::{LearnReport, LearnRequest};
use protocol::msg::robot::{schema, ModeRequest, ModeStatus};
use protocol::msg::teach::DemonstrationStats;
use protocol::msg::JobStatus;
use protocol::query::get_json;
use protocol::zenoh::Session;
use protocol::Keys;

use crate::error::{Error, Result};

/// Teach `movement` of the scenario file: put the arm at its start, record while the simulated human
/// guides it, stop (the recorder trims, fits and stores the demonstration). Returns the recorder's
/// statistics.
pub async fn teach(
    session: &Session,
    keys: &Keys,
    scenario: &str,
    movement: &str,
    start: &[f64],
) -> Result<DemonstrationStats> {
    let reset = ModeRequest::reset(start);
    let _: ModeStatus =
        get_json(session, &keys.mode(), Some((schema::MODE_REQUEST, &reset)), Duration::from_secs(10))
            .await
            .map_err(Error::query(format!("reset the arm to the start of {movement}")))?;
    let teach = TeachClient::new(session, keys);
    teach.start(movement, true).await.map_err(Error::query(format!("start recording {movement}")))?;
    let guide = GuideRequest {
        scenario: Some(scenario.into()),
        movement: Some(movement.into()),
        ..GuideRequest::default()
    };
    let guided = HumanClient::new(session, keys).guide(&guide).await;
    let stats = teach.stop().await.map_err(Error::query(format!("stop recording {movement}")))?;
    guided.map_err(Error::query(format!("the simulated human guiding {movement}")))?;
    Ok(stats)
}

/// Have the torque learner learn `cmp`'s torques at `kappas` (options as `req` gives them) and wait for it.
pub async fn learn(learner: &LearnerClient, req: &LearnRequest) -> Result<LearnReport> {
    let what = format!("learning the torques of {}", req.cmp);
    // Every κ is a C_high run of at most `run_limit_s` plus its approach and the fit.
    let limit = Duration::from_secs_f64(req.run_limit_s * (req.kappas.len() as f64 + 1.0));
    let job = learner.learn(req, limit, |_| {}).await.map_err(Error::query(what.clone()))?;
    match (job.status, job.report) {
        (JobStatus::Completed, Some(report)) => Ok(report),
        (status, _) => {
            Err(Error::failed(what, format!("the job ended {status:?}: {}", job.error.unwrap_or_default())))
        }
    }
}

/// Run `cmp` at κ with `controller` through the executor and wait for the end (completed, aborted or
/// failed: [`completed`] requires the first).
pub async fn run(
    executor: &ExecutorClient,
    cmp: &str,
    kappa: f64,
    controller: Controller,
    options: &RunOptions,
    samples: bool,
) -> Result<RunJob> {
    let what = format!("{cmp} with {} at kappa {kappa}", controller.as_str());
    let req = RunRequest { cmp: cmp.into(), kappa, controller, options: options.clone(), record: true };
    executor.run(&req, samples, Duration::from_secs(600)).await.map_err(Error::query(what))
}

/// The job if it ran to its end, else why not.
pub fn completed(job: RunJob) -> Result<RunJob> {
    match job.status {
        JobStatus::Completed => Ok(job),
        s => Err(Error::failed(
            format!("{} with {} at kappa {}", job.cmp, job.controller.as_str(), job.kappa),
            format!("the run ended {s:?}: {:?} {:?}", job.outcome, job.error),
        )),
    }
}
