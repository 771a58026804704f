//! Output-error least squares for the forcing-term weights: the weights whose rollout is closest to the
//! samples themselves, with no derivative of the data.
//!
//! The equation-error fit ([`super::ridge`], [`super::lwr`]) regresses the targets of eq. 8 / eq. 13,
//! `f = T² ÿ + α_z T ẏ − α_z β_z (g − y)`, whose `ÿ` is a second difference of the samples. For a
//! measured signal that is the wrong error to minimise: white noise of σ at 1 kHz becomes
//! `√6 σ / h² ≈ 1.2·10⁵ σ` per sample in `ÿ`. Inside the data the projection onto the smooth basis sums
//! that by parts onto the basis' curvature, but at the two ends the sum by parts leaves boundary terms of
//! `σ / h²` on the first (fully active) function, so the fitted DMP starts with a swing of several units
//! (measured on a C_high run's joint torques with the LWR's sensor noise, σ = 0.05 N·m: −6.75 N·m at
//! 0.1 s where the signal was 0.04 N·m).
//!
//! The transformation system (eqs. 3-4, 10-11) is linear in its weights for a fixed start, start velocity
//! and goal, so its RK4 rollout at the samples' times is `ŷ(w) = y_free + G w`: `y_free` the rollout with
//! every weight zero, column `i` of `G` the rollout from rest at 0 with weight `i` one and all others zero
//! (both exact decompositions, since RK4 is linear on a linear system). Minimising
//! `Σ_k (y_k − ŷ_k)² + λ' ‖w‖²` is then the normal equations `(GᵀG + λ' I) W = Gᵀ (Y − Y_free)` for all
//! DoF at once (`G` is shared: the DoF differ only in start and goal). Under white measurement noise these
//! are the maximum-likelihood weights, and what they minimise is exactly the fit report's error.
//!
//! `G` is computed as one rollout of an `N`-DoF DMP whose weight matrix is the identity (one basis
//! evaluation per step for all columns). Cost: that rollout, `n N²` multiply-adds for `GᵀG` (n samples)
//! and an `N × N` Cholesky: 14.7 ms for a 7-DoF, 4601-sample, 50-function fit with its report
//! (`fit_torque_7dof_kappa2_4601_samples`, docs/BENCHMARKS.md).
//!
//! **Regularisation.** The last functions act on the data only through its last samples, so their
//! columns of `G` are small: on a 2.3 s movement with 50 functions the diagonal of `GᵀG` spans 3.7 to
//! 4.2e−4 of its mean (the last function, centred at the last sample). `λ' = λ · tr(GᵀG) / N` (λ relative
//! to the mean diagonal, [`super::DEFAULT_OUTPUT_ERROR_LAMBDA`]) is a guard for the Cholesky, not a
//! smoothing: at λ = 1e−6 it adds 0.24 % to the last diagonal, 0.016 % to the one before and at most
//! 4e−5 of the others.

use nalgebra::DMatrix;

use crate::basis::Basis;
use crate::dmp::Dmp;
use crate::error::{PrimitivesError, Result};
use crate::integrate::Integrator;
use crate::phase::Phase;

/// The DMP whose weights are sought: everything but the weights.
pub(crate) struct Unweighted<'a> {
    pub alpha_z: f64,
    pub beta_z: f64,
    pub phase: Phase,
    pub basis: &'a Basis,
    pub duration: f64,
    pub start: &'a [f64],
    pub start_velocity: &'a [f64],
    pub goal: &'a [f64],
}

/// Weights `w[i * dof + j]` minimising the rollout's squared error against column-major samples
/// `y[j * n + k]` at relative `times` (strictly increasing, from 0), RK4 steps of at most `max_step`.
pub(crate) fn fit(
    dmp: &Unweighted<'_>,
    times: &[f64],
    y: &[f64],
    max_step: f64,
    lambda: f64,
) -> Result<Vec<f64>> {
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Err(PrimitivesError::InvalidParameter {
            name: "output-error lambda",
            value: lambda,
            expected: "finite and >= 0 (relative to the mean diagonal of GᵀG; default 1e-6)",
        });
    }
    let (n, dof, n_basis) = (times.len(), dmp.start.len(), dmp.basis.len());
    let build = |start: Vec<f64>, start_velocity: Vec<f64>, goal: Vec<f64>, weights: Vec<f64>| {
        Dmp::from_parts(
            dmp.alpha_z,
            dmp.beta_z,
            dmp.phase,
            dmp.basis.clone(),
            dmp.duration,
            start,
            start_velocity,
            goal,
            weights,
        )
    };
    let free =
        build(dmp.start.to_vec(), dmp.start_velocity.to_vec(), dmp.goal.to_vec(), vec![0.0; n_basis * dof])
            .rollout_at_times(1.0, times, max_step, Integrator::Rk4)?
            .positions;
    let mut identity = vec![0.0; n_basis * n_basis];
    for i in 0..n_basis {
        identity[i * n_basis + i] = 1.0;
    }
    let g = build(vec![0.0; n_basis], vec![0.0; n_basis], vec![0.0; n_basis], identity)
        .rollout_at_times(1.0, times, max_step, Integrator::Rk4)?
        .positions;
    let residual = DMatrix::from_fn(n, dof, |k, j| y[j * n + k] - free[(k, j)]);
    let gram = g.tr_mul(&g);
    let diagonal = lambda * gram.trace() / n_basis as f64;
    super::ridge::solve_normal_equations(gram, &g.tr_mul(&residual), diagonal, lambda)
}
