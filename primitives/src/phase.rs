//! The canonical system: the phase `x` that drives every DMP of a movement (eqs. 7 and 12 of the paper).
//!
//! `κ τ_dmp ẋ = −α_x x` with `x(0) = 1` has the closed form `x(t) = exp(−α_x t / (κ τ_dmp))`, which is what
//! this crate uses everywhere (no numerical integration of the phase, so the phase is exact to rounding and
//! every DMP stepped with the same `t`, `κ`, `τ_dmp` and `α_x` sees bit-identical phase values). The
//! exponential is an inlined, table-free one accurate to a couple of ulp (see `exp.rs`).

use serde::{Deserialize, Serialize};

use crate::error::{positive, Result};

/// The phase (canonical) system of eq. 7 / eq. 12: decay constant `α_x`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Phase {
    /// `α_x` of eq. 7 (> 0). The phase at the demonstrated duration is `exp(−α_x)`.
    pub alpha_x: f64,
}

impl Phase {
    /// A phase system with decay constant `α_x`.
    pub fn new(alpha_x: f64) -> Result<Self> {
        Ok(Self { alpha_x: positive("alpha_x", alpha_x)? })
    }

    /// `x(t) = exp(−α_x t / (κ τ_dmp))`, the closed-form solution of eq. 12 (eq. 7 for κ = 1).
    ///
    /// `time` is seconds since the start of the movement, `duration` is `τ_dmp` (seconds at κ = 1) and
    /// `time_scale` is κ.
    #[inline]
    pub fn at_time(&self, time: f64, duration: f64, time_scale: f64) -> f64 {
        crate::exp::exp(-self.alpha_x * time / (time_scale * duration))
    }

    /// [`Phase::at_time`] at `t_k = (k + offset) · dt` for `k = 0 … n−1` (the same arithmetic per
    /// element: `exp(−α_x t_k / (κ τ_dmp))`): the exponents in one pass, then the exponentials in a
    /// vectorised one (building both in one `collect` left the exponential scalar: ≈ 11 µs of a 1000-step
    /// rollout's ≈ 110, fifth pass).
    pub(crate) fn at_grid(&self, dt: f64, offset: f64, n: usize, duration: f64, time_scale: f64) -> Vec<f64> {
        let (alpha, scaled) = (self.alpha_x, time_scale * duration);
        let out: Vec<f64> = (0..n).map(|k| -alpha * ((k as f64 + offset) * dt) / scaled).collect();
        exponentials(out)
    }

    /// [`Phase::at_time`] at every one of `times` (the same arithmetic per element; used for a fit's sample
    /// phases), vectorised like [`Phase::at_grid`].
    pub(crate) fn at_times(&self, times: &[f64], duration: f64, time_scale: f64) -> Vec<f64> {
        let (alpha, scaled) = (self.alpha_x, time_scale * duration);
        exponentials(times.iter().map(|&t| -alpha * t / scaled).collect())
    }

    /// Inverse of [`Phase::at_time`]: the time at which the phase reaches `phase` (∈ (0, 1]).
    #[inline]
    pub fn time_at(&self, phase: f64, duration: f64, time_scale: f64) -> f64 {
        -phase.ln() * time_scale * duration / self.alpha_x
    }

    /// Phase velocity `ẋ = −α_x x / (κ τ_dmp)` (eq. 12).
    #[inline]
    pub fn derivative(&self, phase: f64, duration: f64, time_scale: f64) -> f64 {
        -self.alpha_x * phase / (time_scale * duration)
    }

    /// Phase reached at the end of the demonstrated duration, `exp(−α_x)` (independent of κ).
    pub fn final_phase(&self) -> f64 {
        crate::exp::exp(-self.alpha_x)
    }
}

/// `exp` of every exponent, in place: one vectorised loop of [`crate::exp::exp_nonpositive`] when all lie
/// in `[−700, 0]` (every phase up to 350 κτ with the default α_x), else [`crate::exp::exp`] per element
/// (libm outside that range).
fn exponentials(mut exponents: Vec<f64>) -> Vec<f64> {
    if exponents.iter().all(|a| (-700.0..=0.0).contains(a)) {
        exponents.iter_mut().for_each(|a| *a = crate::exp::exp_nonpositive(*a));
    } else {
        exponents.iter_mut().for_each(|a| *a = crate::exp::exp(*a));
    }
    exponents
}

impl Default for Phase {
    /// `α_x = 2` (the project default; the phase falls to `e^{−2} ≈ 0.135` at `t = κ τ_dmp`).
    fn default() -> Self {
        Self { alpha_x: 2.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closed_form_solves_eq_12() {
        let p = Phase::new(2.0).unwrap();
        let (tau, kappa) = (2.0, 1.5);
        assert_eq!(p.at_time(0.0, tau, kappa), 1.0);
        // Central difference of the closed form vs the right-hand side of eq. 12: the truncation error
        // of a central difference is h²/6·|x'''| ≈ 1e-10 for h = 1e-4, so 1e-8 is loose.
        for &t in &[0.1, 0.7, 2.9] {
            let h = 1e-4;
            let fd = (p.at_time(t + h, tau, kappa) - p.at_time(t - h, tau, kappa)) / (2.0 * h);
            let rhs = p.derivative(p.at_time(t, tau, kappa), tau, kappa);
            assert!((fd - rhs).abs() < 1e-8, "t = {t}: {fd} vs {rhs}");
            // Inverse round trip to rounding (a few ulp of t).
            assert!((p.time_at(p.at_time(t, tau, kappa), tau, kappa) - t).abs() < 1e-12);
        }
        // x(κ τ) = e^{−α_x} for any κ.
        assert!((p.at_time(kappa * tau, tau, kappa) - p.final_phase()).abs() < 1e-15);
    }

    #[test]
    fn rejects_non_positive_alpha() {
        assert!(Phase::new(0.0).is_err());
        assert!(Phase::new(f64::NAN).is_err());
    }
}
