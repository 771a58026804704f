//! Torque learning (paper section II-B): for a CMP and a set of κ, have the executor run the kinematic
//! DMP with C_high at each κ, turn the run into the torque signal of eq. 13
//! ([`crate::feedforward_target`]), fit a torque DMP on the CMP's own phase and store the CMP with its fit
//! reports — in the database, through zenoh, like every other stage.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use primitives::{Cmp, Dmp, DmpConfig, InitialVelocity};
use protocol::client::{DbClient, ExecutorClient};
use protocol::msg::db::NewCmp;
use protocol::msg::executor::{Controller, GainsError, RunRequest};
use protocol::msg::learner::{KappaReport, LearnReport, LearnRequest, KEPT_RUNS_BYTES};
use protocol::msg::{kind, JobStatus};
use protocol::query::QueryError;

use crate::feedforward_target::feedforward_target;
use crate::kept_runs::{KeptRun, KeptRuns};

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
    #[error("cancelled at kappa = {kappa} (the C_high run was cancelled at the executor)")]
    Cancelled { kappa: f64 },
}

impl LearnError {
    /// The error-reply kind (`protocol::msg::ErrorReply`).
    pub fn kind(&self) -> &'static str {
        match self {
            LearnError::BadRequest(_) => kind::BAD_REQUEST,
            LearnError::UnknownCmp { .. } => kind::UNKNOWN_ID,
            LearnError::Unavailable { .. } => kind::UNAVAILABLE,
            LearnError::RunFailed { .. } | LearnError::Fit { .. } | LearnError::Cancelled { .. } => {
                kind::FAILED
            }
        }
    }
}

/// Checks a request as far as it can be checked without the robot (κ, gains, the run limit).
pub fn check_request(req: &LearnRequest) -> Result<(), LearnError> {
    use protocol::msg::bounds;
    if req.kappas.is_empty() || req.kappas.len() > bounds::MAX_KAPPAS {
        return Err(LearnError::BadRequest(format!(
            "{} kappas given: learn 1 to {} per request (e.g. [1, 2, 3])",
            req.kappas.len(),
            bounds::MAX_KAPPAS
        )));
    }
    for (i, &k) in req.kappas.iter().enumerate() {
        bounds::check_kappa(k).map_err(|e| LearnError::BadRequest(e.to_string()))?;
        if req.kappas[..i].iter().any(|&o| (o - k).abs() <= primitives::KAPPA_TOLERANCE) {
            return Err(LearnError::BadRequest(format!("kappa = {k} is given twice")));
        }
    }
    req.options.gains.validate(1).or_else(|e| match e {
        GainsError::Length(..) => Ok(()), // checked against the robot by the executor
        e => Err(LearnError::BadRequest(e.to_string())),
    })?;
    if let Some(n) = req.n_basis {
        if !(1..=bounds::MAX_N_BASIS).contains(&n) {
            return Err(LearnError::BadRequest(format!(
                "n_basis = {n}: give 1 to {} basis functions per torque DMP (e.g. 50), or leave it out for \
                 the kinematic DMP's",
                bounds::MAX_N_BASIS
            )));
        }
    }
    bounds::check("run_limit_s", req.run_limit_s, &bounds::RUN_LIMIT, "s (e.g. 300)")
        .map_err(|e| LearnError::BadRequest(e.to_string()))?;
    // The joint count is the robot's, which the executor checks.
    req.options.check(None).map_err(|e| LearnError::BadRequest(e.to_string()))?;
    Ok(())
}

/// Learn the torques of `req.cmp` at every κ of the request, from C_high runs made now (kept in `kept`)
/// or, with `req.reuse_runs`, from those `kept` holds. `progress` is told each κ as it starts (`None`) and
/// as it finishes (`Some`); `cancelled` is polled while the C_high runs go on.
pub async fn learn(
    executor: &ExecutorClient,
    db: &DbClient,
    kept: &KeptRuns,
    req: &LearnRequest,
    cancelled: &AtomicBool,
    mut progress: impl FnMut(f64, Option<&KappaReport>),
) -> Result<LearnReport, LearnError> {
    check_request(req)?;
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
    let kinematic = cmp.kinematic().clone();
    for &kappa in &req.kappas {
        progress(kappa, None);
        let run = if req.reuse_runs {
            kept.find(&req.cmp, &kinematic, kappa, &req.options).ok_or_else(|| {
                LearnError::BadRequest(format!(
                    "no C_high run of {:?} at kappa = {kappa} with these options is kept to learn from again \
                     (kept kappas of it: {:?}; the learner keeps the newest runs within {} MiB while it runs); \
                     learn without reuse_runs to run it",
                    req.cmp,
                    kept.kappas_of(&req.cmp),
                    KEPT_RUNS_BYTES >> 20
                ))
            })?
        } else {
            let run = std::sync::Arc::new(high_gain_run(executor, req, &kinematic, kappa, cancelled).await?);
            kept.keep(run.clone());
            run
        };
        let signal = feedforward_target(&run.samples, &req.options.gains, req.target)
            .map_err(|e| LearnError::Fit { kappa, reason: e.to_string() })?;
        let fit = cmp
            .fit_torque(kappa, &signal.times, &signal.torques, &config, primitives::TORQUE_REGRESSION)
            .map_err(|e| LearnError::Fit { kappa, reason: e.to_string() })?;
        let report = KappaReport {
            kappa,
            job: run.job,
            run_id: run.run_id,
            reused: req.reuse_runs,
            high_sum_mean: run.high_sum_mean,
            samples: signal.times.len(),
            fit,
        };
        progress(kappa, Some(&report));
        reports.push(report);
    }
    // Keep the kinematic fit report; add the torque reports.
    let kinematic_report = record.fit_report.get("kinematic").cloned().unwrap_or(record.fit_report.clone());
    let mut torque_reports =
        record.fit_report.get("torque").and_then(|t| t.as_object().cloned()).unwrap_or_default();
    for r in &reports {
        // Each κ names its own target: a later job may relearn some κ with another.
        let mut entry = serde_json::to_value(r).expect("reports serialise");
        entry["target"] = serde_json::to_value(req.target).expect("targets serialise");
        torque_reports.insert(format!("{}", r.kappa), entry);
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

/// Runs `req.cmp` (whose kinematic DMP is `kinematic`) with C_high at κ through the executor and returns
/// the completed run with its samples.
async fn high_gain_run(
    executor: &ExecutorClient,
    req: &LearnRequest,
    kinematic: &Dmp,
    kappa: f64,
    cancelled: &AtomicBool,
) -> Result<KeptRun, LearnError> {
    let run = RunRequest {
        cmp: req.cmp.clone(),
        kappa,
        controller: Controller::High,
        options: req.options.clone(),
        record: true,
    };
    let limit = Duration::from_secs_f64(req.run_limit_s);
    let job = executor.run_cancellable(&run, true, limit, cancelled).await.map_err(|source| match source
        .remote()
    {
        Some(r) if r.kind == kind::UNAVAILABLE => LearnError::Unavailable { what: "the robot", source },
        Some(r) => LearnError::RunFailed { cmp: req.cmp.clone(), kappa, reason: r.to_string() },
        None => LearnError::Unavailable { what: "the executor", source },
    })?;
    if cancelled.load(Ordering::Relaxed) {
        return Err(LearnError::Cancelled { kappa });
    }
    if job.status != JobStatus::Completed {
        let reason = match (&job.outcome, &job.error) {
            (_, Some(e)) => e.clone(),
            (Some(o), None) => format!("{o:?}"),
            (None, None) => format!("{:?}", job.status),
        };
        return Err(LearnError::RunFailed { cmp: req.cmp.clone(), kappa, reason });
    }
    let samples = job.samples.ok_or_else(|| LearnError::RunFailed {
        cmp: req.cmp.clone(),
        kappa,
        reason: "the executor returned no samples".into(),
    })?;
    Ok(KeptRun {
        cmp: req.cmp.clone(),
        kinematic: kinematic.clone(),
        kappa,
        options: req.options.clone(),
        job: job.job,
        run_id: job.run_id,
        high_sum_mean: job.tracking.as_ref().map_or(f64::NAN, |t| t.sum_mean),
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The count sizes the torque fit's allocations, so it is refused at the edge: 10^12 would abort the
    /// learner in the fit's first allocation.
    #[test]
    fn n_basis_out_of_range_is_a_bad_request() {
        let mut req = LearnRequest::new("reach-a", vec![1.0]);
        for ok in [None, Some(1), Some(50), Some(protocol::msg::bounds::MAX_N_BASIS)] {
            req.n_basis = ok;
            check_request(&req).unwrap();
        }
        for bad in [0, protocol::msg::bounds::MAX_N_BASIS + 1, 1 << 40] {
            req.n_basis = Some(bad);
            let e = check_request(&req).unwrap_err();
            assert!(matches!(e, LearnError::BadRequest(_)) && e.to_string().contains("n_basis"), "{e}");
        }
    }
}
