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
//! Both work on the sparse band of active basis functions per sample ([`crate::basis::Band`]), so the cost
//! grows with samples × (active functions)², not samples × N².

pub mod lwr;
pub mod ridge;

use serde::{Deserialize, Serialize};

use crate::basis::Basis;
use crate::error::Result;

/// Default ridge regularisation `λ` (on the Gram matrix `ΦᵀΦ`, whose diagonal is of the order of the
/// number of samples per basis function times `x²`, i.e. 0.1–20 for typical demonstrations): small enough
/// not to bias a fit measurably, large enough to keep the normal equations well conditioned.
pub const DEFAULT_RIDGE_LAMBDA: f64 = 1e-8;

/// How the forcing-term weights are learned from the targets of eq. 8.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum Regression {
    /// Global ridge least squares with regularisation `lambda ≥ 0` added to the Gram matrix diagonal.
    Ridge { lambda: f64 },
    /// The paper's locally weighted regression (one weighted least-squares problem per basis function).
    Lwr,
}

impl Default for Regression {
    /// `Ridge { lambda: DEFAULT_RIDGE_LAMBDA }`.
    fn default() -> Self {
        Self::Ridge { lambda: DEFAULT_RIDGE_LAMBDA }
    }
}

/// The design matrix stored as one band of active basis functions per sample.
pub(crate) struct Design {
    /// Per sample: first active basis function.
    pub lo: Vec<usize>,
    /// Per sample: offset of its band in `values` (band length = `offset[k+1] − offset[k]`).
    pub offset: Vec<usize>,
    /// Normalised activations `ψ_i / Σψ` of each band, concatenated.
    pub values: Vec<f64>,
    /// Per sample: the band's `(Σ exp(m − e_i), m)`, so that `Σψ = sum · exp(−m)` (the raw sum, possibly 0
    /// after underflow) — only LWR needs it, as a weight scale ([`Design::raw_sum`]); computing its
    /// exponential only there saves one `exp` per sample in the ridge fit.
    pub sum_and_min: Vec<(f64, f64)>,
    /// Per sample phase `x_k`.
    pub phases: Vec<f64>,
    /// `Φ` by columns when the rows came from a schedule (built there at little cost; else built from the
    /// rows when the ridge fit asks, [`Design::columns`]).
    columns: Option<Columns>,
}

impl Design {
    /// The rows at `phases`: from a [`crate::basis::BandSchedule`] (one function at a time, every fit's
    /// non-increasing sample phases) when the basis and phases allow it, else sample by sample. Both keep
    /// exactly the cutoff band of each sample.
    pub fn new(basis: &Basis, phases: &[f64]) -> Self {
        match basis.schedule(phases) {
            Some(schedule) => Self::from_schedule(basis, phases, schedule),
            None => Self::by_sample(basis, phases),
        }
    }

    /// Rows filled function by function ([`Basis::activations_along`]), then normalised per row, with
    /// `Φ` by columns for the ridge fit built in the same pass (docs/BENCHMARKS.md, fifth pass).
    fn from_schedule(basis: &Basis, phases: &[f64], schedule: crate::basis::BandSchedule) -> Self {
        let n = phases.len();
        let mut offset = Vec::with_capacity(n + 1);
        offset.push(0);
        for (lo, hi) in schedule.lo.iter().zip(&schedule.hi) {
            offset.push(offset[offset.len() - 1] + hi - lo + 1);
        }
        let mut values = vec![0.0; offset[n]];
        let mut sums = vec![0.0; n];
        // `Φ` by columns at the same time: function i's run is contiguous, so its activations append.
        let n_basis = basis.len();
        let (mut start, mut column_offset) = (vec![0; n_basis], Vec::with_capacity(n_basis + 1));
        let mut column_values = Vec::with_capacity(offset[n]);
        column_offset.push(0);
        let mut next = 0;
        basis.activations_along(phases, &schedule, |i, k0, a| {
            for (k, &a) in (k0..).zip(a) {
                values[offset[k] + i - schedule.lo[k]] = a;
                sums[k] += a;
            }
            // Functions never active (and so not visited) get an empty run.
            while next <= i {
                start[next] = k0;
                column_offset.push(column_values.len());
                next += 1;
            }
            column_values.extend_from_slice(a);
            *column_offset.last_mut().expect("offset") = column_values.len();
        });
        while next < n_basis {
            column_offset.push(column_values.len());
            next += 1;
        }
        for (k, &sum) in sums.iter().enumerate() {
            let inv = 1.0 / sum;
            values[offset[k]..offset[k + 1]].iter_mut().for_each(|v| *v *= inv);
        }
        // Column entries are x_k ψ_i / Σψ (the model's design, see the module doc).
        let scale: Vec<f64> = sums.iter().zip(phases).map(|(&sum, &x)| x / sum).collect();
        for (i, &s) in start.iter().enumerate() {
            let column = &mut column_values[column_offset[i]..column_offset[i + 1]];
            for (v, &scale) in column.iter_mut().zip(&scale[s..]) {
                *v *= scale;
            }
        }
        let sum_and_min = sums.into_iter().zip(schedule.min_exponent).collect();
        let columns = Columns { start, offset: column_offset, values: column_values };
        Self { lo: schedule.lo, offset, values, sum_and_min, phases: phases.to_vec(), columns: Some(columns) }
    }

    /// `Φ` by columns ([`Columns`]): the one built with the rows, or one built from them now.
    pub fn columns(&self, n_basis: usize) -> std::borrow::Cow<'_, Columns> {
        match &self.columns {
            Some(c) => std::borrow::Cow::Borrowed(c),
            None => std::borrow::Cow::Owned(Columns::from_rows(n_basis, self)),
        }
    }

    /// Rows sample by sample from the evaluated window ([`Basis::activate_near`]), trimmed to the cutoff.
    fn by_sample(basis: &Basis, phases: &[f64]) -> Self {
        let n = phases.len();
        let mut scratch = vec![0.0; basis.len()];
        let mut lo = Vec::with_capacity(n);
        let mut offset = Vec::with_capacity(n + 1);
        let mut values = Vec::with_capacity(n * 12);
        let mut sum_and_min = Vec::with_capacity(n);
        offset.push(0);
        let mut hint = None;
        // Rows keep only the cutoff band of the evaluated window (`exp(m − e_i) ≥ e^{−20}`, see
        // [`crate::basis`]): 8.6 instead of 10.5 entries per sample on the test reach, so the Gram band,
        // `Φᵀ F` and the fit report's forcing sums do ≈ 20 % less work (fourth pass, together with the
        // column dot products: ridge fit 236 → 196 µs, fastest of 300). The dropped entries are below
        // 2.1e−9 of the row's largest, the same order as the window's own truncation. Counted without
        // branches (they are a prefix and a suffix of the window: the activations rise towards the peak).
        let threshold = crate::exp::exp_nonpositive(-crate::basis::ACTIVATION_CUTOFF);
        for &x in phases {
            let band = basis.activate_near(x, hint, &mut scratch);
            hint = Some(band.peak);
            let window = &scratch[band.lo..=band.hi];
            let split = band.peak - band.lo;
            let below = |s: &[f64]| s.iter().map(|&a| usize::from(a < threshold)).sum::<usize>();
            let (first, last) = (below(&window[..split]), below(&window[split + 1..]));
            let row_lo = band.lo + first;
            let inv = 1.0 / band.sum;
            values.extend(scratch[row_lo..=band.hi - last].iter().map(|a| a * inv));
            lo.push(row_lo);
            offset.push(values.len());
            sum_and_min.push((band.sum, band.min_exponent));
        }
        Self { lo, offset, values, sum_and_min, phases: phases.to_vec(), columns: None }
    }

    /// `Σψ` at sample `k` (raw sum of eq. 5's denominator, possibly 0 after underflow).
    #[inline]
    pub fn raw_sum(&self, k: usize) -> f64 {
        let (sum, m) = self.sum_and_min[k];
        sum * crate::exp::exp_nonpositive(-m)
    }

    /// Band of sample `k`: first index and the normalised activations.
    #[inline]
    pub fn row(&self, k: usize) -> (usize, &[f64]) {
        (self.lo[k], &self.values[self.offset[k]..self.offset[k + 1]])
    }
}

#[derive(Clone)]
/// `Φ` by columns: for basis function `a`, the samples `start[a] .. start[a] + len` and their entries
/// (zero where a sample inside the run does not activate `a`).
pub(crate) struct Columns {
    start: Vec<usize>,
    offset: Vec<usize>,
    values: Vec<f64>,
}

impl Columns {
    /// From the design's rows (any bands; zeros fill a run where a sample skips the function).
    fn from_rows(n_basis: usize, design: &Design) -> Self {
        let n = design.phases.len();
        let mut first = vec![usize::MAX; n_basis];
        let mut last = vec![0usize; n_basis];
        let ends = |k: usize| (design.lo[k], design.lo[k] + (design.offset[k + 1] - design.offset[k]));
        let monotone = (1..n).all(|k| {
            let ((a0, b0), (a1, b1)) = (ends(k - 1), ends(k));
            a1 >= a0 && b1 >= b0
        });
        if monotone {
            // Bands moving up with the sample index (every fit: the phase decreases, the band follows it):
            // function i is active from the first sample whose band reaches it to the last whose band
            // starts at or below it, without gaps. Two sweeps over the samples instead of a min/max per
            // band entry (≈ 10 k), which cost ≈ 150 k instructions per fit.
            let mut i = 0;
            for k in 0..n {
                let (lo, end) = ends(k);
                while i < end {
                    if i >= lo {
                        first[i] = k;
                    }
                    i += 1;
                }
            }
            let mut i = n_basis;
            for k in (0..n).rev() {
                let (lo, _) = ends(k);
                while i > lo {
                    i -= 1;
                    if first[i] != usize::MAX {
                        last[i] = k;
                    }
                }
            }
        } else {
            for k in 0..n {
                let (lo, row) = design.row(k);
                let band = lo..lo + row.len();
                for f in &mut first[band.clone()] {
                    *f = (*f).min(k);
                }
                // Samples come in order, so the latest one to activate a function is its last.
                last[band].fill(k);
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
        // Scattered sample by sample: entry (k, i) lives at `offset[i] + k − first[i]`, with the per-column
        // base `offset[i] − first[i]` computed once (k ≥ first[i] for every active i, so the index never
        // wraps). The zeroed storage (≈ 10 k entries) provides the zeros inside a run where a sample does
        // not activate the function.
        let base: Vec<usize> = (0..n_basis).map(|i| offset[i].wrapping_sub(first[i])).collect();
        let mut values = vec![0.0; offset[n_basis]];
        for k in 0..n {
            let (lo, row) = design.row(k);
            let x = design.phases[k];
            for (&b, &r) in base[lo..lo + row.len()].iter().zip(row) {
                values[b.wrapping_add(k)] = r * x;
            }
        }
        Self { start: first, offset, values }
    }

    #[inline]
    pub fn get(&self, a: usize) -> (usize, &[f64]) {
        (self.start[a], &self.values[self.offset[a]..self.offset[a + 1]])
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
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The design rows keep the cutoff band of each sample: every entry within 4.4e−9 of the full,
    /// untruncated normalised activation (the bound of [`crate::basis`]), every dropped function beyond
    /// the cutoff, for 10, 50 and 200 functions on fine phase grids. Measured worst differences: 1.5e−9
    /// (10), 2.0e−9 (50), 1.9e−9 (200).
    #[test]
    fn design_rows_within_the_bound() {
        for n_basis in [10, 50, 200] {
            let basis = Basis::new(n_basis, 2.0, 1.0).unwrap();
            let phases: Vec<f64> = (0..=4000).map(|k| (-2.5 * k as f64 / 4000.0).exp()).collect();
            let design = Design::new(&basis, &phases);
            let mut worst = 0.0f64;
            for (k, &x) in phases.iter().enumerate() {
                let e: Vec<f64> = (0..n_basis)
                    .map(|i| basis.widths()[i] * (x - basis.centres()[i]) * (x - basis.centres()[i]))
                    .collect();
                let m = e.iter().copied().fold(f64::INFINITY, f64::min);
                let full: Vec<f64> = e.iter().map(|e| (m - e).exp()).collect();
                let s: f64 = full.iter().sum();
                let (lo, row) = design.row(k);
                for i in 0..n_basis {
                    let kept = i >= lo && i < lo + row.len();
                    let value = if kept { row[i - lo] } else { 0.0 };
                    worst = worst.max((full[i] / s - value).abs());
                    if !kept {
                        let beyond = e[i] - m > crate::basis::ACTIVATION_CUTOFF * (1.0 - 1e-12);
                        assert!(beyond, "{n_basis} functions, x = {x}: function {i} dropped");
                    }
                }
            }
            assert!(worst < 4.4e-9, "{n_basis} functions: worst difference {worst:e}");
        }
    }
}
