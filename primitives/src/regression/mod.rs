//! Learning the weights `w_i` of the forcing term (eq. 5) from target values `f_target` (eq. 8 / eq. 13).
//!
//! The forcing term of this crate is `f(x) = x · Σ w_i ψ_i(x) / Σ ψ_i(x)` (see [`crate::dmp`] for why the
//! phase factor `x`), so the model is linear in the weights: `f(x_k) = Σ_i φ_i(x_k) w_i` with design
//! rows `φ_i(x) = x ψ_i(x) / Σ_j ψ_j(x)`. Two estimators are provided:
//!
//! * [`Regression::Lwr`] — the paper's locally weighted regression ([`lwr`]): each weight is fitted on its
//!   own, `w_i = Σ_k ψ_i(x_k) x_k f_k / Σ_k ψ_i(x_k) x_k²`. Cheap and local, but biased where the target
//!   curves within a basis width.
//! * [`Regression::Ridge`] — global ridge least squares ([`ridge`]): `(ΦᵀΦ + λI) w = Φᵀ f`. The Gram matrix
//!   `ΦᵀΦ` is the same for every degree of freedom, so it is built and Cholesky-factored once and solved for
//!   all DoF together. Much more accurate for the same number of basis functions.
//!
//! * [`Regression::OutputError`] — the weights whose rollout is closest to the samples themselves
//!   ([`output_error`]): no derivative of the data, the maximum-likelihood weights under white measurement
//!   noise. For measured signals (the robot's joint torques), where the targets' second difference turns
//!   the sensors' noise into swings at the ends of the fit.
//!
//! The first two work on the sparse design by columns (`Design`: each function's run of samples within the
//! cutoff band of [`crate::basis`]), so the cost grows with samples × (active functions)², not
//! samples × N².

pub mod lwr;
pub(crate) mod output_error;
pub mod ridge;

use serde::{Deserialize, Serialize};

use crate::basis::Basis;
use crate::error::{PrimitivesError, Result};

/// Default ridge regularisation `λ` (on the Gram matrix `ΦᵀΦ`, whose diagonal is of the order of the
/// number of samples per basis function times `x²`, i.e. 0.1–20 for typical demonstrations): small enough
/// not to bias a fit measurably, large enough to keep the normal equations well conditioned.
pub const DEFAULT_RIDGE_LAMBDA: f64 = 1e-8;

/// Default output-error regularisation, relative to the mean diagonal of `GᵀG` ([`output_error`]): a guard
/// for the Cholesky, not a smoothing. Measured on a 2.3 s movement with 50 functions, the diagonals span
/// 3.7 to 4.2e−4 of their mean, so 1e−6 adds 0.24 % to the smallest (the last function's), 0.016 % to the
/// next and at most 4e−5 of the others.
pub const DEFAULT_OUTPUT_ERROR_LAMBDA: f64 = 1e-6;

/// How torque DMPs are fitted to a robot's torques (the torque learner, its benchmarks and tests):
/// output-error least squares, since a robot reports *measured* torques (the LWR's joint torque sensors),
/// whose noise the equation-error fit of eq. 13 — a second difference of the signal — turns into swings of
/// several N·m at the ends of the movement. On a noise-free signal the two fits agree
/// (`docs/feedforward.md`, "Fitting a measured torque").
pub const TORQUE_REGRESSION: Regression = Regression::OutputError { lambda: DEFAULT_OUTPUT_ERROR_LAMBDA };

/// How the forcing-term weights are learned from the targets of eq. 8.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Regression {
    /// Global ridge least squares with regularisation `lambda ≥ 0` added to the Gram matrix diagonal.
    Ridge { lambda: f64 },
    /// The paper's locally weighted regression (one weighted least-squares problem per basis function).
    Lwr,
    /// Output-error least squares: the weights whose RK4 rollout is closest to the samples, with
    /// regularisation `lambda ≥ 0` relative to the mean diagonal of the normal equations ([`output_error`]).
    OutputError { lambda: f64 },
}

impl Default for Regression {
    /// `Ridge { lambda: DEFAULT_RIDGE_LAMBDA }`.
    fn default() -> Self {
        Self::Ridge { lambda: DEFAULT_RIDGE_LAMBDA }
    }
}

/// The design matrix `Φ` of the model, row `k` = `φ_i(x_k) = x_k ψ_i(x_k) / Σ_j ψ_j(x_k)`, stored **by
/// columns**: function `i` is active on one run of consecutive samples (the cutoff band of
/// [`crate::basis`] moves with the phase), kept as `start[i]` and the run's entries. Everything that reads
/// `Φ` reads it this way: the ridge normal equations as dot products of column segments ([`ridge`]), the
/// LWR sums per function ([`lwr`]). A fit's non-increasing phases take a [`crate::basis::BandSchedule`],
/// and the columns are filled directly, one function at a time.
pub(crate) struct Design {
    /// Per function: the first sample of its run (any sample for a function no sample activates: its run
    /// is empty).
    start: Vec<usize>,
    /// Per function: offset of its run in `values` (run length = `offset[i+1] − offset[i]`).
    offset: Vec<usize>,
    /// The runs' entries `φ_i(x_k)`, concatenated (zero where a sample inside a run does not activate the
    /// function, which only the sample-by-sample path produces).
    values: Vec<f64>,
    /// The most functions active at one sample (the band width of `ΦᵀΦ`).
    pub widest: usize,
    /// Per sample: the band's `(Σ exp(m − e_i), m)`, so that `Σψ = sum · exp(−m)` (the raw sum, possibly 0
    /// after underflow) — only LWR needs it, as a weight scale ([`Design::raw_sum`]); computing its
    /// exponential only there saves one `exp` per sample in the ridge fit.
    pub sum_and_min: Vec<(f64, f64)>,
    /// Per sample phase `x_k`.
    pub phases: Vec<f64>,
}

impl Design {
    /// `Φ` at `phases`: from a [`crate::basis::BandSchedule`] (one function at a time; every fit's
    /// non-increasing sample phases) when the basis and phases allow it, else sample by sample. Both keep
    /// exactly the cutoff band of each sample.
    pub fn new(basis: &Basis, phases: &[f64]) -> Self {
        match basis.schedule(phases) {
            Some(schedule) => Self::from_schedule(basis, phases, schedule),
            None => Self::by_sample(basis, phases),
        }
    }

    /// Columns filled function by function ([`Basis::activations_along`]): each block of a function's run
    /// appends to its column; the rows' sums come along, and a last pass scales every entry by
    /// `x_k / Σ_i a_ki`.
    fn from_schedule(basis: &Basis, phases: &[f64], schedule: crate::basis::BandSchedule) -> Self {
        let (n, n_basis) = (phases.len(), basis.len());
        let entries: usize = schedule.lo.iter().zip(&schedule.hi).map(|(lo, hi)| hi + 1 - lo).sum();
        let widest = schedule.lo.iter().zip(&schedule.hi).map(|(lo, hi)| hi + 1 - lo).max().unwrap_or(0);
        let (mut start, mut offset) = (vec![0; n_basis], Vec::with_capacity(n_basis + 1));
        let mut values = Vec::with_capacity(entries);
        let mut sums = vec![0.0; n];
        offset.push(0);
        let mut next = 0;
        basis.activations_along(phases, &schedule, |i, k0, a| {
            for (s, &a) in sums[k0..k0 + a.len()].iter_mut().zip(a) {
                *s += a;
            }
            // The first block of function i (and empty runs for functions never visited before it).
            while next <= i {
                start[next] = k0;
                offset.push(values.len());
                next += 1;
            }
            values.extend_from_slice(a);
            *offset.last_mut().expect("offset") = values.len();
        });
        while next < n_basis {
            offset.push(values.len());
            next += 1;
        }
        let scale: Vec<f64> = sums.iter().zip(phases).map(|(&sum, &x)| x / sum).collect();
        for (i, &s) in start.iter().enumerate() {
            let column = &mut values[offset[i]..offset[i + 1]];
            for (v, &scale) in column.iter_mut().zip(&scale[s..]) {
                *v *= scale;
            }
        }
        let sum_and_min = sums.into_iter().zip(schedule.min_exponent).collect();
        Self { start, offset, values, widest, sum_and_min, phases: phases.to_vec() }
    }

    /// Sample by sample ([`Basis::activate_near`]), then transposed into runs (zeros inside a run where a sample does not activate the function).
    fn by_sample(basis: &Basis, phases: &[f64]) -> Self {
        let (n, n_basis) = (phases.len(), basis.len());
        let mut scratch = vec![0.0; n_basis];
        let mut lo = Vec::with_capacity(n);
        let mut row_offset = Vec::with_capacity(n + 1);
        let mut rows = Vec::with_capacity(n * 12);
        let mut sum_and_min = Vec::with_capacity(n);
        row_offset.push(0);
        let mut hint = None;
        // Each row is the sample's cutoff band ([`Basis::activate_near`]), the functions of a schedule.
        for &x in phases {
            let band = basis.activate_near(x, hint, &mut scratch);
            hint = Some(band.peak);
            let scale = x / band.sum;
            rows.extend(scratch[band.lo..=band.hi].iter().map(|a| a * scale));
            lo.push(band.lo);
            row_offset.push(rows.len());
            sum_and_min.push((band.sum, band.min_exponent));
        }
        let row = |k: usize| (lo[k], &rows[row_offset[k]..row_offset[k + 1]]);
        let widest = (0..n).map(|k| row(k).1.len()).max().unwrap_or(0);
        // Each function's run: from the first sample that activates it to the last.
        let (mut first, mut last) = (vec![usize::MAX; n_basis], vec![0usize; n_basis]);
        for k in 0..n {
            let (lo, r) = row(k);
            for i in lo..lo + r.len() {
                first[i] = first[i].min(k);
                last[i] = k;
            }
        }
        let mut offset = Vec::with_capacity(n_basis + 1);
        offset.push(0);
        for i in 0..n_basis {
            let len = if first[i] == usize::MAX { 0 } else { last[i] + 1 - first[i] };
            offset.push(offset[i] + len);
            if first[i] == usize::MAX {
                first[i] = 0;
            }
        }
        // Entry (k, i) lives at `offset[i] + k − first[i]` (k ≥ first[i] for every active i, so the
        // wrapping base never wraps back below zero when k is added).
        let base: Vec<usize> = (0..n_basis).map(|i| offset[i].wrapping_sub(first[i])).collect();
        let mut values = vec![0.0; offset[n_basis]];
        for k in 0..n {
            let (lo, r) = row(k);
            for (&b, &v) in base[lo..lo + r.len()].iter().zip(r) {
                values[b.wrapping_add(k)] = v;
            }
        }
        Self { start: first, offset, values, widest, sum_and_min, phases: phases.to_vec() }
    }

    /// Number of samples.
    #[inline]
    pub fn len(&self) -> usize {
        self.phases.len()
    }

    /// Column `i` of `Φ`: the first sample of its run and the run's entries.
    #[inline]
    pub fn column(&self, i: usize) -> (usize, &[f64]) {
        (self.start[i], &self.values[self.offset[i]..self.offset[i + 1]])
    }

    /// `Σψ` at sample `k` (raw sum of eq. 5's denominator, possibly 0 after underflow).
    #[inline]
    pub fn raw_sum(&self, k: usize) -> f64 {
        let (sum, m) = self.sum_and_min[k];
        sum * (-m).exp()
    }

    /// `Φ` as a dense `n × N` matrix (tests).
    #[cfg(test)]
    pub fn dense(&self) -> nalgebra::DMatrix<f64> {
        let mut phi = nalgebra::DMatrix::zeros(self.len(), self.start.len());
        for i in 0..self.start.len() {
            let (s, column) = self.column(i);
            for (t, &v) in column.iter().enumerate() {
                phi[(s + t, i)] = v;
            }
        }
        phi
    }
}

/// Learns weights `w[i * dof + j]` for column-major targets `targets[j * n + k]` at the design's phases.
pub(crate) fn fit_weights(
    basis: &Basis,
    design: &Design,
    targets: &[f64],
    dof: usize,
    method: Regression,
) -> Result<Vec<f64>> {
    match method {
        Regression::Ridge { lambda } => ridge::fit(basis.len(), design, targets, dof, lambda),
        Regression::Lwr => Ok(lwr::fit(basis.len(), design, targets, dof)),
        // Fitted on the samples themselves, not on targets (`crate::fit`).
        Regression::OutputError { lambda } => Err(PrimitivesError::InvalidParameter {
            name: "regression",
            value: lambda,
            expected: "an equation-error method (ridge or lwr) for targets",
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `Φ` keeps the cutoff band of each sample: every entry within `4.4e−9 · x` of the full, untruncated
    /// `x ψ_i / Σψ` (the bound of [`crate::basis`]), every dropped function beyond the cutoff, for 10, 50
    /// and 200 functions on fine phase grids, decreasing (the schedule) and increasing (sample by sample).
    /// Measured worst differences: 1.5e−9 (10), 2.0e−9 (50), 1.9e−9 (200).
    #[test]
    fn design_within_the_bound() {
        for n_basis in [10, 50, 200] {
            let basis = Basis::new(n_basis, 2.0, 1.0).unwrap();
            let phases: Vec<f64> = (0..=4000).map(|k| (-2.5 * k as f64 / 4000.0).exp()).collect();
            let increasing: Vec<f64> = phases.iter().rev().copied().collect();
            assert!(basis.schedule(&phases).is_some() && basis.schedule(&increasing).is_none());
            for phases in [phases, increasing] {
                let design = Design::new(&basis, &phases);
                let phi = design.dense();
                let mut worst = 0.0f64;
                let mut widest = 0;
                for (k, &x) in phases.iter().enumerate() {
                    let e: Vec<f64> = (0..n_basis)
                        .map(|i| basis.widths()[i] * (x - basis.centres()[i]) * (x - basis.centres()[i]))
                        .collect();
                    let m = e.iter().copied().fold(f64::INFINITY, f64::min);
                    let full: Vec<f64> = e.iter().map(|e| (m - e).exp()).collect();
                    let s: f64 = full.iter().sum();
                    widest = widest.max((0..n_basis).filter(|&i| phi[(k, i)] != 0.0).count());
                    for i in 0..n_basis {
                        worst = worst.max((full[i] / s - phi[(k, i)] / x).abs());
                        if phi[(k, i)] == 0.0 {
                            let beyond = e[i] - m > crate::basis::ACTIVATION_CUTOFF * (1.0 - 1e-12);
                            assert!(beyond, "{n_basis} functions, x = {x}: function {i} dropped");
                        }
                    }
                }
                assert!(worst < 4.4e-9, "{n_basis} functions: worst difference {worst:e}");
                assert_eq!(design.widest, widest);
            }
        }
    }
}
