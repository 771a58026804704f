//! Learning a DMP from a sampled trajectory (eq. 8; eq. 13 for torques), and the report of how well the
//! learned DMP reproduces its data.
//!
//! From eqs. 3-4 (see [`crate::dmp`]), the target for sample `k` is
//! `f_target = T² ÿ + α_z T ẏ − α_z β_z (g − y)`. The printed eq. 8 (and eq. 13) carries one factor `τ`
//! fewer on `ÿ` and `ẏ` and writes `α_y, β_y` for `α_z, β_z`; the form used here is the one consistent with
//! eqs. 3-4 (and eqs. 10-11), which a rollout then reproduces. Torque trajectories (eq. 13) are learned in
//! exactly the same way, with wall-clock time divided by κ ([`crate::Cmp::fit_torque`]).
//!
//! Times are taken relative to the first sample; `τ_dmp` is the demonstrated duration (last − first time
//! stamp), `y0` the first sample, `g` the last one, and the start velocity the differentiated one at `t = 0`
//! (or zero, see [`InitialVelocity`]).
//!
//! The report ([`FitReport`]) is the one rollout of [`crate::rollout`] at the data's time stamps against
//! the data.

use serde::{Deserialize, Serialize};

use crate::basis::Basis;
use crate::derivative::Stencils;
use crate::dmp::{Dmp, DmpConfig, InitialVelocity};
use crate::error::{positive, Result};
use crate::integrate::Integrator;
use crate::phase::Phase;
use crate::regression::output_error::{self, Unweighted};
use crate::regression::{fit_weights, Design, Regression};
use crate::samples::{to_columns, validate_times, Samples};

/// Fewest samples a fit accepts (three-point derivatives need three).
pub const MIN_SAMPLES: usize = 3;

/// Largest RK4 step of the fit report's rollout, as `ω h` with `ω = √(α_z β_z) / τ_dmp` the natural
/// frequency of the transformation system (h = 4.2 ms for a 2 s movement with the defaults). At
/// `ω h = 0.05` RK4's global error is ~1e−9 of the amplitude, far below any fit error; data sampled more
/// densely than that is integrated in one step per sample.
pub const RK4_OMEGA_STEP: f64 = 0.05;

/// How well a fitted DMP reproduces its data: an RK4 rollout at the data's time stamps vs the samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The estimator used.
    pub method: Regression,
    /// Number of samples fitted.
    pub n_samples: usize,
    /// Number of basis functions.
    pub n_basis: usize,
    /// Root-mean-square reproduction error per DoF (units of the data).
    pub rmse: Vec<f64>,
    /// Largest absolute reproduction error per DoF.
    pub max_error: Vec<f64>,
}

impl FitReport {
    /// Worst RMSE over all DoF.
    pub fn worst_rmse(&self) -> f64 {
        self.rmse.iter().copied().fold(0.0, f64::max)
    }

    /// Worst absolute error over all DoF and samples.
    pub fn worst_max_error(&self) -> f64 {
        self.max_error.iter().copied().fold(0.0, f64::max)
    }
}

impl Dmp {
    /// Learns a DMP from positions sampled at `times` (strictly increasing, uniform or not).
    ///
    /// Velocities and accelerations come from three-point finite differences ([`crate::derivative`]);
    /// targets follow eq. 8 (see the module doc); weights are learned by `method`. Returns the DMP and a
    /// [`FitReport`] of its reproduction error.
    pub fn fit<S: Samples + ?Sized>(
        times: &[f64],
        samples: &S,
        config: &DmpConfig,
        method: Regression,
    ) -> Result<(Dmp, FitReport)> {
        Self::fit_scaled(times, samples, config, method, 1.0, None, "position")
    }

    /// Like [`Dmp::fit`] with known velocities and accelerations (no finite differences).
    pub fn fit_with_derivatives<S: Samples + ?Sized>(
        times: &[f64],
        positions: &S,
        velocities: &S,
        accelerations: &S,
        config: &DmpConfig,
        method: Regression,
    ) -> Result<(Dmp, FitReport)> {
        config.validate()?;
        validate_times(times, MIN_SAMPLES)?;
        let (dof, y) = to_columns(times, positions, "position", None)?;
        let (_, yd) = to_columns(times, velocities, "velocity", Some(dof))?;
        let (_, ydd) = to_columns(times, accelerations, "acceleration", Some(dof))?;
        let t0 = times[0];
        let rel: Vec<f64> = times.iter().map(|t| t - t0).collect();
        let duration = rel[rel.len() - 1];
        fit_columns(&rel, duration, dof, &y, &yd, &ydd, config, method)
    }

    /// Fit on time stamps divided by `time_divisor` (κ for torque data recorded at κ), optionally with a
    /// prescribed `τ_dmp` (so that a torque DMP shares the kinematic phase exactly).
    pub(crate) fn fit_scaled<S: Samples + ?Sized>(
        times: &[f64],
        samples: &S,
        config: &DmpConfig,
        method: Regression,
        time_divisor: f64,
        duration: Option<f64>,
        what: &'static str,
    ) -> Result<(Dmp, FitReport)> {
        config.validate()?;
        validate_times(times, MIN_SAMPLES)?;
        let (dof, y) = to_columns(times, samples, what, None)?;
        let n = times.len();
        let t0 = times[0];
        let rel: Vec<f64> = times.iter().map(|t| (t - t0) / time_divisor).collect();
        // Scaling may merge stamps that were distinct only in the last bits.
        validate_times(&rel, MIN_SAMPLES)?;
        let duration = duration.unwrap_or(rel[n - 1]);
        let (mut yd, mut ydd) = (Vec::with_capacity(dof * n), Vec::with_capacity(dof * n));
        let stencils = Stencils::new(&rel);
        for y in y.chunks_exact(n) {
            stencils.append(y, &mut yd, &mut ydd);
        }
        fit_columns(&rel, duration, dof, &y, &yd, &ydd, config, method)
    }
}

/// The fit proper, on validated columns (`y[j * n + k]`) and relative times.
#[allow(clippy::too_many_arguments)]
fn fit_columns(
    times: &[f64],
    duration: f64,
    dof: usize,
    y: &[f64],
    yd: &[f64],
    ydd: &[f64],
    config: &DmpConfig,
    method: Regression,
) -> Result<(Dmp, FitReport)> {
    let n = times.len();
    positive("duration", duration)?;
    let phase = Phase::new(config.alpha_x)?;
    let basis = Basis::new(config.n_basis, config.alpha_x, config.basis_overlap)?;
    let (az, bz, tau) = (config.alpha_z, config.beta_z, duration);

    let start: Vec<f64> = (0..dof).map(|j| y[j * n]).collect();
    let goal: Vec<f64> = (0..dof).map(|j| y[j * n + n - 1]).collect();
    let start_velocity: Vec<f64> = match config.initial_velocity {
        InitialVelocity::FromData => (0..dof).map(|j| yd[j * n]).collect(),
        InitialVelocity::Zero => vec![0.0; dof],
    };

    let weights = match method {
        Regression::OutputError { lambda } => {
            let unweighted = Unweighted {
                alpha_z: az,
                beta_z: bz,
                phase,
                basis: &basis,
                duration,
                start: &start,
                start_velocity: &start_velocity,
                goal: &goal,
            };
            output_error::fit(&unweighted, times, y, report_step(az, bz, duration), lambda)?
        }
        _ => {
            // Targets of eq. 8 in the form consistent with eqs. 3-4: f = τ² ÿ + α_z τ ẏ − α_z β_z (g − y).
            // (Collected column by column into uninitialised capacity: no zeroing pass over the 7 × 1000
            // entries.)
            let mut targets = Vec::with_capacity(dof * n);
            for (j, &g) in goal.iter().enumerate() {
                let r = j * n..(j + 1) * n;
                let (y, yd, ydd) = (&y[r.clone()], &yd[r.clone()], &ydd[r]);
                targets.extend(
                    y.iter()
                        .zip(yd)
                        .zip(ydd)
                        .map(|((y, yd), ydd)| tau * tau * ydd + az * tau * yd - az * bz * (g - y)),
                );
            }
            let phases = phase.at_times(times, tau, 1.0);
            let design = Design::new(&basis, &phases);
            fit_weights(&basis, &design, &targets, dof, method)?
        }
    };
    let dmp = Dmp::from_parts(az, bz, phase, basis, duration, start, start_velocity, goal, weights);

    let (rmse, max_error) = reproduction_error(&dmp, times, y)?;
    let report = FitReport { method, n_samples: n, n_basis: dmp.n_basis(), rmse, max_error };
    Ok((dmp, report))
}

/// The report's largest RK4 step, `RK4_OMEGA_STEP / ω` with `ω = √(α_z β_z) / τ_dmp`.
fn report_step(alpha_z: f64, beta_z: f64, duration: f64) -> f64 {
    RK4_OMEGA_STEP * duration / (alpha_z * beta_z).sqrt()
}

/// RMSE and max error per DoF of [`Dmp::rollout_at_times`] at the data's (relative) time stamps, RK4 steps
/// of at most `RK4_OMEGA_STEP / ω`, against the data `y[j * n + k]`.
fn reproduction_error(dmp: &Dmp, times: &[f64], y: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
    let (n, dof) = (times.len(), dmp.dof());
    let max_step = report_step(dmp.alpha_z(), dmp.beta_z(), dmp.duration());
    let rollout = dmp.rollout_at_times(1.0, times, max_step, Integrator::Rk4)?;
    // Both column-major: DoF j at sample k is entry j * n + k.
    let positions = rollout.positions.as_slice();
    let (mut rmse, mut max_error) = (vec![0.0; dof], vec![0.0f64; dof]);
    for j in 0..dof {
        let column = j * n..(j + 1) * n;
        let mut sq = 0.0;
        for (p, d) in positions[column.clone()].iter().zip(&y[column]) {
            let e = (p - d).abs();
            sq += e * e;
            max_error[j] = max_error[j].max(e);
        }
        rmse[j] = (sq / n as f64).sqrt();
    }
    Ok((rmse, max_error))
}
