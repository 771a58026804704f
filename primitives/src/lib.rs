//! # primitives — dynamic and compliant movement primitives
//!
//! The mathematical core of reach (paper sections II-A and II-B, eqs. 3-13): every movement —
//! demonstrated, learned or synthesised — is a compliant movement primitive ([`Cmp`]): a kinematic
//! [`Dmp`] and, for each time multiplier κ (`time_scale`), a torque DMP, all driven by one phase.
//! No I/O, no zenoh.
//!
//! | module | concept | paper |
//! |---|---|---|
//! | [`phase`] | canonical system, closed form `x(t) = exp(−α_x t/(κ τ))` | eqs. 7, 12 |
//! | [`basis`] | Gaussian basis in phase, underflow-safe normalisation, cutoff band | eqs. 5-6 |
//! | `forcing` | the forcing term at one phase (basis and weights) | eq. 5 |
//! | [`dmp`] | the multi-DoF DMP: constants, start, goal, forcing term, serde | eqs. 3-7, 10-11 |
//! | [`derivative`] | three-point derivatives on non-uniform grids | (for eq. 8) |
//! | [`regression`] | locally weighted regression and ridge least squares | eq. 8 |
//! | [`fit`] | learning a DMP from samples, and its reproduction report | eqs. 8, 13 |
//! | [`integrate`] | the transformation system's semi-implicit Euler and RK4 steps | eqs. 10-11 |
//! | [`runner`] | the one integrator: allocation-free real-time stepping | eqs. 10-12 |
//! | [`rollout`] | the one rollout: a runner stepped to each sample time | eqs. 10-12 |
//! | [`cmp`] | kinematic + torque DMPs per κ on one phase, and their runner | eqs. 10-13 |
//! | [`samples`] | input tables (`Vec<Vec<f64>>`, arrays, `DMatrix`), time-stamp checks | — |
//! | [`error`] | the crate's one error type | — |
//!
//! Dependencies run one way: `phase`, `basis` and `integrate` are leaves, `forcing` uses `basis`, `dmp`
//! holds a phase and a forcing term, `runner` steps a `dmp` with `integrate`, `rollout` samples a
//! `runner`, `fit` learns a `dmp` (with `regression`) and reports a `rollout`, `cmp` builds on all of them.
//!
//! Matrices at the edges ([`Rollout`], [`Dmp::weights`], fit input) are nalgebra `DMatrix` with one row per
//! sample and one column per DoF; the runner works on preallocated slices.
//! The forcing term is `f(x) = x Σ w_i ψ_i / Σ ψ_i` with weights in absolute units (see [`dmp`] for why);
//! the defaults are `α_z = 48`, `β_z = 12` (critically damped), `α_x = 2`, 50 basis functions.
//!
//! ```
//! use primitives::{Cmp, CmpRunner, DmpConfig, Regression};
//! // A 2 s, 2-DoF demonstration and the torques measured while replaying it twice as slow (κ = 2).
//! let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.005).collect();
//! let q: Vec<Vec<f64>> = times.iter().map(|t| vec![0.5 * (1.0 - (t * 1.5).cos()), -0.3 * t]).collect();
//! let (mut cmp, report) = Cmp::fit(&times, &q, &DmpConfig::default(), Regression::default())?;
//! assert!(report.worst_rmse() < 1e-4);
//! let slow: Vec<f64> = times.iter().map(|t| 2.0 * t).collect();
//! let tau: Vec<Vec<f64>> = times.iter().map(|t| vec![10.0 + t.sin(), 2.0 - t]).collect();
//! cmp.fit_torque(2.0, &slow, &tau, &DmpConfig::default(), Regression::default())?;
//! assert_eq!(cmp.kappas(), vec![2.0]);
//! let mut runner = CmpRunner::new(&cmp, 2.0)?;
//! while !runner.is_finished() {
//!     runner.step(&cmp, 0.001)?;
//!     let (_q_d, _qd_d, _tau_ff) = (runner.position(), runner.velocity(), runner.feedforward_torque());
//! }
//! # Ok::<(), primitives::PrimitivesError>(())
//! ```

pub mod basis;
pub mod cmp;
pub mod derivative;
pub mod dmp;
pub mod error;
pub mod fit;
mod forcing;
pub mod integrate;
pub mod phase;
pub mod regression;
pub mod rollout;
pub mod runner;
pub mod samples;

pub use basis::Basis;
pub use cmp::{Cmp, CmpRunner, KAPPA_TOLERANCE};
pub use dmp::{Dmp, DmpConfig, InitialVelocity, FORMAT_VERSION};
pub use error::{PrimitivesError, Result};
pub use fit::FitReport;
pub use integrate::Integrator;
pub use phase::Phase;
pub use regression::{Regression, DEFAULT_OUTPUT_ERROR_LAMBDA, DEFAULT_RIDGE_LAMBDA, TORQUE_REGRESSION};
pub use rollout::Rollout;
pub use runner::DmpRunner;
pub use samples::Samples;

/// DoF per fixed-size (vectorisable) chunk: the runner's per-DoF buffers and the forcing term's weight
/// rows are padded with zeros to a multiple of this.
pub(crate) const LANES: usize = 8;

/// `dof` rounded up to a multiple of [`LANES`].
#[inline]
pub(crate) fn padded_len(dof: usize) -> usize {
    dof.div_ceil(LANES) * LANES
}
