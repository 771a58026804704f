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
//! | [`basis`] | Gaussian basis in phase, underflow-safe normalisation | eqs. 5-6 |
//! | `forcing` | the forcing term along a rollout's phases, one basis function at a time | eq. 5 |
//! | [`derivative`] | three-point derivatives on non-uniform grids | (for eq. 8) |
//! | [`regression`] | locally weighted regression and ridge least squares | eq. 8 |
//! | [`dmp`] | the multi-DoF DMP, fitting, rollouts, serde | eqs. 3-8, 10-11 |
//! | [`integrate`] | semi-implicit Euler and RK4 steps | eqs. 10-11 |
//! | [`runner`] | allocation-free real-time stepping | eqs. 10-12 |
//! | [`cmp`] | kinematic + torque DMPs per κ on one phase | eqs. 10-13 |
//! | [`samples`] | input tables (`Vec<Vec<f64>>`, arrays, `DMatrix`), time-stamp checks | — |
//! | [`error`] | the crate's one error type | — |
//!
//! Matrices at the edges ([`Rollout`], [`Dmp::weights`], fit input) are nalgebra `DMatrix` with one row per
//! sample and one column per DoF; the hot paths work on preallocated slices.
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
mod exp;
mod forcing;
pub mod integrate;
pub mod phase;
pub mod regression;
pub mod runner;
pub mod samples;

pub use basis::Basis;
pub use cmp::{Cmp, CmpRollout, CmpRunner, CmpSample, KAPPA_TOLERANCE};
pub use dmp::{Dmp, DmpConfig, FitReport, InitialVelocity, Rollout, FORMAT_VERSION};
pub use error::{PrimitivesError, Result};
pub use integrate::Integrator;
pub use phase::Phase;
pub use regression::{Regression, DEFAULT_RIDGE_LAMBDA};
pub use runner::DmpRunner;
pub use samples::Samples;
