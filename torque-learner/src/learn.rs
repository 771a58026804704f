//! Torque learning (paper section II-B): for a CMP and a set of κ, have the executor run the kinematic
//! DMP with C_high at each κ, turn the run into the torque signal of eq. 13
//! ([`crate::feedforward_target`]), fit a torque DMP on the CMP's own phase and store the CMP with its fit
//! reports — in the database, through zenoh, like every other stage.

use std::time::Duration;

use database::store::NewCmp;
use database::DbClient;
use executor::api::{JobStatus, RunRequest};
use executor::controller::{Controller, Gains};
use executor::run::RunOptions;
use executor::ExecutorClient;
use primitives::{Cmp, DmpConfig, FitReport, InitialVelocity, Regression};
use protocol::query::QueryError;
use serde::{Deserialize, Serialize};

use crate::feedforward_target::{feedforward_target, Target};

/// What to learn.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnRequest {
    /// The CMP (a demonstration's, or a synthesized one) whose torques to learn.
    pub cmp: String,
    /// Time multipliers κ to learn (default 1, 2, 3 as in the paper).
    #[serde(default = "default_kappas")]
    pub kappas: Vec<f64>,
    #[serde(default)]
    pub target: Target,
    /// Options of the C_high runs (gains: the C_low the torques are for is `high / low_ratio`).
    #[serde(default)]
    pub options: RunOptions,
    /// Basis functions of each torque DMP (default: as many as the kinematic DMP).
    #[serde(default)]
    pub n_basis: Option<usize>,
}

pub fn default_kappas() -> Vec<f64> {
    vec![1.0, 2.0, 3.0]
}

/// What was learned at one κ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KappaReport {
    pub kappa: f64,
    /// The executor job and database run of the C_high execution.
    pub job: u64,
    pub run_id: Option<i64>,
    /// Σ of Table I's means of that C_high run [1e-5 rad²].
    pub high_sum_mean: f64,
    /// Samples the torque DMP was fitted on.
    pub samples: usize,
    /// Reproduction of the torque signal by the torque DMP [N·m].
    pub fit: FitReport,
}

/// The learner's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnReport {
    pub cmp: String,
    /// The CMP's revision in the database after storing.
    pub revision: i64,
    /// Every κ the CMP now has a torque DMP for.
    pub learned_kappas: Vec<f64>,
    pub target: Target,
    pub gains: Gains,
    pub kappas: Vec<KappaReport>,
}

#[derive(Debug, thiserror::Error)]
pub enum LearnError {
    #[error("bad request: {0}")]
    BadRequest(String),
    #[error("no CMP named {name:?} in the database (known: [{known}])")]
    UnknownCmp { name: String, known: String },
    #[error("{what} does not answer: {source}")]
    Unavailable { what: &'static str, source: QueryError },
    #[error("the C_high run of {cmp:?} at kappa = {kappa} did not complete: {reason}")]
    RunFailed { cmp: String, kappa: f64, reason: String },
    #[error("learning at kappa = {kappa}: {reason}")]
    Fit { kappa: f64, reason: String },
}

impl LearnError {
    /// The error-reply kind (`protocol::msg::ErrorReply`).
    pub fn kind(&self) -> &'static str {
        match self {
            LearnError::BadRequest(_) => "bad_request",
            LearnError::UnknownCmp { .. } => "unknown_id",
            LearnError::Unavailable { .. } => "unavailable",
            LearnError::RunFailed { .. } | LearnError::Fit { .. } => "failed",
        }
    }
}

/// Learn the torques of `req.cmp` at every κ of the request; `run_limit` bounds each run's wall time.
/// `progress` is told each κ as it finishes.
pub async fn learn(
    executor: &ExecutorClient,
    db: &DbClient,
    req: &LearnRequest,
    run_limit: Duration,
    mut progress: impl FnMut(&KappaReport),
) -> Result<LearnReport, LearnError> {
    if req.kappas.is_empty() {
        return Err(LearnError::BadRequest("no kappa to learn (give e.g. [1, 2, 3])".into()));
    }
    for (i, &k) in req.kappas.iter().enumerate() {
        if !(k.is_finite() && k > 0.0) {
            return Err(LearnError::BadRequest(format!("kappa = {k} must be a positive number")));
        }
        if req.kappas[..i].iter().any(|&o| (o - k).abs() <= primitives::KAPPA_TOLERANCE) {
            return Err(LearnError::BadRequest(format!("kappa = {k} is given twice")));
        }
    }
    req.options.gains.validate(1).or_else(|e| match e {
        executor::controller::GainsError::Length(..) => Ok(()), // checked against the robot by the executor
        e => Err(LearnError::BadRequest(e.to_string())),
    })?;
    let record = match db.cmp(&req.cmp).await {
        Ok(r) => r,
        Err(e) if e.remote().is_some_and(|r| r.kind == "unknown_id") => {
            let known =
                db.cmps(None).await.map(|l| l.into_iter().map(|c| c.name).collect::<Vec<_>>().join(", "));
            return Err(LearnError::UnknownCmp { name: req.cmp.clone(), known: known.unwrap_or_default() });
        }
        Err(source) => return Err(LearnError::Unavailable { what: "the database", source }),
    };
    let mut cmp = Cmp::from_json(&record.body.to_string())
        .map_err(|e| LearnError::BadRequest(format!("the stored CMP {:?} does not load: {e}", req.cmp)))?;
    let kin = cmp.kinematic();
    let config = DmpConfig {
        n_basis: req.n_basis.unwrap_or(kin.n_basis()),
        alpha_z: kin.alpha_z(),
        beta_z: kin.beta_z(),
        alpha_x: kin.phase_system().alpha_x,
        // Torques at the start of a run are those of a held arm: start the torque DMP at rest.
        initial_velocity: InitialVelocity::Zero,
        ..DmpConfig::default()
    };
    let mut reports = Vec::with_capacity(req.kappas.len());
    for &kappa in &req.kappas {
        let run = RunRequest {
            cmp: req.cmp.clone(),
            kappa,
            controller: Controller::High,
            options: req.options.clone(),
            record: true,
        };
        let job = executor.run(&run, true, run_limit).await.map_err(|source| match source.remote() {
            Some(r) if r.kind == "unavailable" => LearnError::Unavailable { what: "the robot", source },
            Some(r) => LearnError::RunFailed { cmp: req.cmp.clone(), kappa, reason: r.to_string() },
            None => LearnError::Unavailable { what: "the executor", source },
        })?;
        if job.status != JobStatus::Completed {
            let reason = match (&job.outcome, &job.error) {
                (_, Some(e)) => e.clone(),
                (Some(o), None) => format!("{o:?}"),
                (None, None) => format!("{:?}", job.status),
            };
            return Err(LearnError::RunFailed { cmp: req.cmp.clone(), kappa, reason });
        }
        let samples = job.samples.as_ref().ok_or_else(|| LearnError::RunFailed {
            cmp: req.cmp.clone(),
            kappa,
            reason: "the executor returned no samples".into(),
        })?;
        let signal = feedforward_target(samples, &req.options.gains, req.target)
            .map_err(|e| LearnError::Fit { kappa, reason: e.to_string() })?;
        let fit = cmp
            .fit_torque(kappa, &signal.times, &signal.torques, &config, Regression::default())
            .map_err(|e| LearnError::Fit { kappa, reason: e.to_string() })?;
        let report = KappaReport {
            kappa,
            job: job.job,
            run_id: job.run_id,
            high_sum_mean: job.tracking.as_ref().map_or(f64::NAN, |t| t.sum_mean),
            samples: signal.times.len(),
            fit,
        };
        progress(&report);
        reports.push(report);
    }
    // Keep the kinematic fit report; add the torque reports.
    let kinematic_report = record.fit_report.get("kinematic").cloned().unwrap_or(record.fit_report.clone());
    let mut torque_reports =
        record.fit_report.get("torque").and_then(|t| t.as_object().cloned()).unwrap_or_default();
    for r in &reports {
        torque_reports.insert(format!("{}", r.kappa), serde_json::to_value(r).expect("reports serialise"));
    }
    let fit_report = serde_json::json!({
        "kinematic": kinematic_report,
        "torque": torque_reports,
        "target": req.target,
        "gains": req.options.gains,
    });
    let stored = db
        .put_cmp(
            NewCmp {
                name: req.cmp.clone(),
                provenance: record.provenance.clone(),
                body: serde_json::to_value(&cmp).expect("CMPs serialise"),
                time_scales: cmp.kappas(),
                fit_report,
            },
            true,
        )
        .await
        .map_err(|source| LearnError::Unavailable { what: "the database", source })?;
    Ok(LearnReport {
        cmp: req.cmp.clone(),
        revision: stored.revision,
        learned_kappas: stored.time_scales,
        target: req.target,
        gains: req.options.gains.clone(),
        kappas: reports,
    })
}
