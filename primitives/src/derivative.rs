//! Velocities and accelerations of sampled trajectories: three-point finite differences on (possibly)
//! non-uniform grids.
//!
//! Each derivative at sample `k` is the exact derivative of the quadratic through three neighbouring
//! samples. With `h₁ = t_k − t_{k−1}`, `h₂ = t_{k+1} − t_k`:
//!
//! ```text
//! ẏ_k = −h₂/(h₁(h₁+h₂))·y_{k−1} + (h₂−h₁)/(h₁h₂)·y_k + h₁/(h₂(h₁+h₂))·y_{k+1}
//! ÿ_k = 2·[ y_{k−1}/(h₁(h₁+h₂)) − y_k/(h₁h₂) + y_{k+1}/(h₂(h₁+h₂)) ]
//! ```
//!
//! At the two ends the same quadratic through the first (last) three samples is differentiated at the end
//! point (one-sided).
//!
//! **Accuracy** (Taylor expansion): interior velocity error `h₁h₂/6·|y⁽³⁾|` (second order, also on
//! non-uniform grids); interior acceleration error `|h₂−h₁|/3·|y⁽³⁾| + (h₁²−h₁h₂+h₂²)/12·|y⁽⁴⁾|` — second
//! order on uniform grids, first order where the spacing changes abruptly; at the end points the velocity
//! error is `h₁(h₁+h₂)/6·|y⁽³⁾|` and the acceleration is only first order (`≈ h·|y⁽³⁾|`). For a 2 s reach
//! sampled at 500 Hz this is ~1e−6 rad/s² in the interior, which changes the fitted positions by < 1e−8 rad.
//!
//! Noise: a second difference amplifies white noise by `√6/h²`, but the least-squares projection onto
//! smooth basis functions moves the differences onto the basis (summation by parts), so fitting noisy
//! data stays well behaved; pass known derivatives to [`crate::Dmp::fit_with_derivatives`] when available.

use crate::error::Result;
use crate::samples::validate_times;

/// Velocities and accelerations of one sampled signal (see the module doc); validates the time stamps.
pub fn first_and_second(times: &[f64], values: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
    validate_times(times, 3)?;
    if values.len() != times.len() {
        return Err(crate::PrimitivesError::LengthMismatch { times: times.len(), samples: values.len() });
    }
    let mut d1 = vec![0.0; values.len()];
    let mut d2 = vec![0.0; values.len()];
    first_and_second_into(times, values, &mut d1, &mut d2);
    Ok((d1, d2))
}

/// Unchecked core of [`first_and_second`]: `times` strictly increasing, all slices of equal length ≥ 3.
pub(crate) fn first_and_second_into(times: &[f64], y: &[f64], d1: &mut [f64], d2: &mut [f64]) {
    Stencils::new(times).apply(y, d1, d2);
}

/// The three-point weights of every sample (they depend on the time stamps only, so they are computed
/// once and applied to every DoF).
pub(crate) struct Stencils {
    /// Per sample: `[w_{k−1}, w_k, w_{k+1}]` of the first derivative (for the ends, of samples 0-2 and
    /// n−3 … n−1).
    first: Vec<[f64; 3]>,
    /// Same for the second derivative.
    second: Vec<[f64; 3]>,
}

impl Stencils {
    /// Weights for strictly increasing `times` (length ≥ 3).
    pub fn new(times: &[f64]) -> Self {
        let n = times.len();
        debug_assert!(n >= 3);
        let mut first = Vec::with_capacity(n);
        let mut second = Vec::with_capacity(n);
        // Start: quadratic through samples 0, 1, 2 differentiated at t_0.
        let (h1, h2) = (times[1] - times[0], times[2] - times[1]);
        first.push([-(2.0 * h1 + h2) / (h1 * (h1 + h2)), (h1 + h2) / (h1 * h2), -h1 / (h2 * (h1 + h2))]);
        second.push(second_weights(h1, h2));
        for k in 1..n - 1 {
            let (h1, h2) = (times[k] - times[k - 1], times[k + 1] - times[k]);
            let s = h1 + h2;
            // One division per sample: with d = 1/(h1 h2 s), 1/(h1 s) = h2 d, 1/(h1 h2) = s d and
            // 1/(h2 s) = h1 d (six `divsd` per sample were ≈ 3 % of a 1000-sample fit; the weights move by
            // an ulp or two).
            let d = 1.0 / (h1 * h2 * s);
            first.push([-h2 * h2 * d, (h2 - h1) * s * d, h1 * h1 * d]);
            second.push([2.0 * h2 * d, -2.0 * s * d, 2.0 * h1 * d]);
        }
        // End: quadratic through samples n−3, n−2, n−1 differentiated at t_{n−1}.
        let (h1, h2) = (times[n - 2] - times[n - 3], times[n - 1] - times[n - 2]);
        first.push([h2 / (h1 * (h1 + h2)), -(h1 + h2) / (h1 * h2), (2.0 * h2 + h1) / (h2 * (h1 + h2))]);
        second.push(second_weights(h1, h2));
        Self { first, second }
    }

    /// Velocities `d1` and accelerations `d2` of the samples `y`.
    pub fn apply(&self, y: &[f64], d1: &mut [f64], d2: &mut [f64]) {
        let n = y.len();
        debug_assert!(self.first.len() == n && d1.len() == n && d2.len() == n);
        let apply = |w: &[f64; 3], y: &[f64]| w[0] * y[0] + w[1] * y[1] + w[2] * y[2];
        d1[0] = apply(&self.first[0], &y[..3]);
        d2[0] = apply(&self.second[0], &y[..3]);
        let interior = (d1[1..n - 1].iter_mut().zip(&mut d2[1..n - 1]))
            .zip(self.first[1..n - 1].iter().zip(&self.second[1..n - 1]))
            .zip(y.windows(3));
        for (((d1, d2), (w1, w2)), y) in interior {
            *d1 = apply(w1, y);
            *d2 = apply(w2, y);
        }
        d1[n - 1] = apply(&self.first[n - 1], &y[n - 3..]);
        d2[n - 1] = apply(&self.second[n - 1], &y[n - 3..]);
    }
}

impl Stencils {
    /// [`Stencils::apply`] appending the `n` velocities and accelerations to `d1` and `d2` (a fit's
    /// per-DoF columns, written once into reserved capacity instead of into zeroed buffers).
    pub fn append(&self, y: &[f64], d1: &mut Vec<f64>, d2: &mut Vec<f64>) {
        let n = y.len();
        debug_assert!(self.first.len() == n && n >= 3);
        let apply = |w: &[f64; 3], y: &[f64]| w[0] * y[0] + w[1] * y[1] + w[2] * y[2];
        d1.push(apply(&self.first[0], &y[..3]));
        d2.push(apply(&self.second[0], &y[..3]));
        let interior = self.first[1..n - 1].iter().zip(&self.second[1..n - 1]).zip(y.windows(3));
        d1.extend(interior.clone().map(|((w1, _), y)| apply(w1, y)));
        d2.extend(interior.map(|((_, w2), y)| apply(w2, y)));
        d1.push(apply(&self.first[n - 1], &y[n - 3..]));
        d2.push(apply(&self.second[n - 1], &y[n - 3..]));
    }
}

/// Second-derivative weights of the quadratic through three samples spaced `h1`, `h2`.
fn second_weights(h1: f64, h2: f64) -> [f64; 3] {
    let s = h1 + h2;
    [2.0 / (h1 * s), -2.0 / (h1 * h2), 2.0 / (h2 * s)]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_for_quadratics_on_non_uniform_grids() {
        let t: Vec<f64> = (0..20).map(|k| (k as f64 * 0.1).powf(1.3)).collect();
        let y: Vec<f64> = t.iter().map(|&t| 3.0 - 2.0 * t + 0.7 * t * t).collect();
        let (d1, d2) = first_and_second(&t, &y).unwrap();
        for k in 0..t.len() {
            // Exact up to rounding: values O(10), spacings ≥ 0.05 → cancellation ~1e-13.
            assert!((d1[k] - (-2.0 + 1.4 * t[k])).abs() < 1e-10, "k = {k}");
            assert!((d2[k] - 1.4).abs() < 1e-9, "k = {k}");
        }
    }

    #[test]
    fn second_order_on_uniform_grids() {
        // sin on [0, 1]: halving h must divide the interior errors by ≈ 4.
        let err = |n: usize| {
            let t: Vec<f64> = (0..n).map(|k| k as f64 / (n - 1) as f64).collect();
            let y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
            let (d1, d2) = first_and_second(&t, &y).unwrap();
            let mut e = (0.0f64, 0.0f64);
            for k in 1..n - 1 {
                e.0 = e.0.max((d1[k] - t[k].cos()).abs());
                e.1 = e.1.max((d2[k] + t[k].sin()).abs());
            }
            e
        };
        let (a, b) = (err(51), err(101));
        assert!((3.6..4.4).contains(&(a.0 / b.0)), "velocity ratio {}", a.0 / b.0);
        assert!((3.6..4.4).contains(&(a.1 / b.1)), "acceleration ratio {}", a.1 / b.1);
    }
}
