//! The forcing term of eq. 5, `f(x) = x · Σ w_i ψ_i(x) / Σ ψ_i(x)`, along a whole sequence of phases (the
//! samples of a rollout), evaluated **one basis function at a time**.
//!
//! A control loop needs `f` at one phase per call ([`crate::Dmp::forcing_term_into`]): find the peak,
//! evaluate the window of functions around it, combine them with the weights. A rollout knows all its
//! phases in advance, and along them each function is active on one contiguous run of samples
//! ([`crate::basis::BandSchedule`], the cutoff band of [`crate::basis`]). So the sum is turned around: for
//! each function `i`, over its run of ≈ 170 samples (1000 samples, 50 functions, 8.6 active per sample),
//! compute `a_k = exp(m_k − e_i(x_k))` in one vectorised loop and add `a_k` to the sample's denominator and
//! `a_k w_i` to its numerator; then `f_k = x_k · num_k / den_k`. The per-sample search and window
//! bookkeeping disappear and every loop runs long with a fixed body (docs/BENCHMARKS.md, fifth pass).
//!
//! The same terms as the per-sample evaluation (the same cutoff band, the same exponential, see
//! [`crate::basis`]), summed in another order: the two agree to rounding (test
//! `forcing_along_matches_the_per_sample_term`).

use crate::dmp::Dmp;

/// `f(x_k)` for every phase of `phases`, **column-major**: `out[j * n + k]` for DoF `j` and sample `k`
/// (`n = phases.len()`), the layout of a [`crate::Rollout`]'s matrices. Function by function when the basis
/// gives a schedule of `phases` ([`crate::Basis`]'s `schedule`: non-increasing phases in `[0, 1]`, a
/// unimodal basis, bands that only move up); anything else is evaluated sample by sample.
pub(crate) fn forcing_along(dmp: &Dmp, phases: &[f64]) -> Vec<f64> {
    let (weights, stride) = dmp.padded_weights();
    let (basis, dof, n) = (dmp.basis(), dmp.dof(), phases.len());
    let mut out = vec![0.0; n * dof];
    let Some(schedule) = basis.schedule(phases) else {
        let (mut scratch, mut row) = (vec![0.0; basis.len()], vec![0.0; stride]);
        let mut hint = None;
        for (k, &x) in phases.iter().enumerate() {
            hint = Some(dmp.forcing_term_near(x, hint, &mut scratch, &mut row));
            for (j, &f) in row[..dof].iter().enumerate() {
                out[j * n + k] = f;
            }
        }
        return out;
    };
    let mut den = vec![0.0; n];
    basis.activations_along(phases, &schedule, |i, k, a| {
        for (d, &a) in den[k..k + a.len()].iter_mut().zip(a) {
            *d += a;
        }
        // One DoF at a time along the samples: contiguous in both `out` and `a`, so the loop is
        // vectorised along k. (Rows of 8 DoF per sample were vectorised across pairs of samples with
        // shuffles instead: 29 instead of ≈ 14 instructions per active function and sample.)
        for (j, &w) in weights[i * stride..i * stride + dof].iter().enumerate() {
            let column = &mut out[j * n + k..j * n + k + a.len()];
            for (f, &a) in column.iter_mut().zip(a) {
                *f += a * w;
            }
        }
    });
    // f = x · Σ a w / Σ a.
    for (d, &x) in den.iter_mut().zip(phases) {
        *d = x / *d;
    }
    for column in out.chunks_exact_mut(n.max(1)) {
        for (f, &scale) in column.iter_mut().zip(&den) {
            *f *= scale;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DmpConfig, Regression};

    /// A 2 s, `dof`-DoF reach with some shape (the crate's test movement family).
    fn reach(dof: usize) -> Dmp {
        let times: Vec<f64> = (0..=1000).map(|k| k as f64 * 0.002).collect();
        let q: Vec<Vec<f64>> = times
            .iter()
            .map(|t| {
                let s = t / 2.0;
                let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                (0..dof).map(|j| (0.3 + 0.1 * j as f64) * blend + 0.05 * (3.0 * t + j as f64).sin()).collect()
            })
            .collect();
        Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap().0
    }

    /// Along rollout grids (uniform in time, at κ = 1 and 2, and the uneven phases of a fit) the
    /// function-by-function forcing term equals the per-sample one to rounding: the same ≈ 9 terms, each
    /// at most `x · max|w|`, summed in another order, so within a few ulp of that: bound
    /// `1e−14 · x · max|w|` per entry. Measured worst: 7.1e−16 (7 DoF), 5.3e−16 (11).
    #[test]
    fn forcing_along_matches_the_per_sample_term() {
        for dof in [7, 11] {
            let dmp = reach(dof);
            let max_w = dmp.weights().iter().fold(0.0f64, |m, w| m.max(w.abs()));
            let uneven: Vec<f64> = (0..=700).map(|k| (k as f64 / 700.0).powf(1.3) * 2.0).collect();
            let grids = [
                (0..=1000).map(|k| dmp.phase_at(k as f64 * 0.002, 1.0)).collect::<Vec<_>>(),
                (0..=1000).map(|k| dmp.phase_at(k as f64 * 0.004, 2.0)).collect(),
                uneven.iter().map(|&t| dmp.phase_at(t, 1.0)).collect(),
                // 20 s of the 2 s movement: past the last centre only the last function stays within the
                // cutoff (its width is its neighbour's, so its exponent stays ≈ 50 below the others).
                (0..=400).map(|k| dmp.phase_at(k as f64 * 0.05, 1.0)).collect(),
            ];
            for phases in &grids {
                assert!(dmp.basis().schedule(phases).is_some(), "the fast path is taken");
                let (along, n) = (forcing_along(&dmp, phases), phases.len());
                assert_eq!(along.len(), n * dof);
                let mut worst = 0.0f64;
                for (k, &x) in phases.iter().enumerate() {
                    let single = dmp.forcing_term(x);
                    for j in 0..dof {
                        worst = worst.max((along[j * n + k] - single[j]).abs() / (x * max_w));
                    }
                }
                assert!(worst < 1e-14, "{dof} DoF: worst difference {worst:e} of x·max|w|");
            }
        }
    }

    /// Sequences the schedule does not cover — increasing phases, phases above 1 (before the start) —
    /// take the per-sample path and give exactly its values.
    #[test]
    fn other_sequences_are_evaluated_sample_by_sample() {
        let dmp = reach(3);
        let increasing: Vec<f64> = (0..=300).rev().map(|k| dmp.phase_at(k as f64 * 0.01, 1.0)).collect();
        let before_the_start: Vec<f64> =
            (0..=300).map(|k| dmp.phase_at(k as f64 * 0.01 - 0.5, 1.0)).collect();
        for phases in [increasing, before_the_start] {
            assert!(dmp.basis().schedule(&phases).is_none());
            let (along, n) = (forcing_along(&dmp, &phases), phases.len());
            for (k, &x) in phases.iter().enumerate() {
                let single = dmp.forcing_term(x);
                assert_eq!([along[k], along[n + k], along[2 * n + k]].as_slice(), single.as_slice());
            }
        }
    }
}
