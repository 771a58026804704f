//! Sampled trajectories as input: one row per time stamp, one column per degree of freedom.
//!
//! [`Samples`] is implemented for `[Vec<f64>]`, `Vec<Vec<f64>>`, `[[f64; D]]`, `Vec<[f64; D]>` and
//! `DMatrix<f64>` (rows = samples, columns = DoF), so [`crate::Dmp::fit`] accepts any of them.

use nalgebra::DMatrix;

use crate::error::{PrimitivesError, Result};

/// A table of samples: `n_samples()` rows, row `k` holding `row_len(k)` values.
pub trait Samples {
    /// Number of samples (rows).
    fn n_samples(&self) -> usize;
    /// Number of values in row `k` (must be the same for every row).
    fn row_len(&self, k: usize) -> usize;
    /// Value of degree of freedom `j` at sample `k`.
    fn value(&self, k: usize, j: usize) -> f64;
}

impl Samples for [Vec<f64>] {
    fn n_samples(&self) -> usize {
        self.len()
    }
    fn row_len(&self, k: usize) -> usize {
        self[k].len()
    }
    fn value(&self, k: usize, j: usize) -> f64 {
        self[k][j]
    }
}

impl Samples for Vec<Vec<f64>> {
    fn n_samples(&self) -> usize {
        self.len()
    }
    fn row_len(&self, k: usize) -> usize {
        self[k].len()
    }
    fn value(&self, k: usize, j: usize) -> f64 {
        self[k][j]
    }
}

impl<const D: usize> Samples for [[f64; D]] {
    fn n_samples(&self) -> usize {
        self.len()
    }
    fn row_len(&self, _k: usize) -> usize {
        D
    }
    fn value(&self, k: usize, j: usize) -> f64 {
        self[k][j]
    }
}

impl<const D: usize> Samples for Vec<[f64; D]> {
    fn n_samples(&self) -> usize {
        self.len()
    }
    fn row_len(&self, _k: usize) -> usize {
        D
    }
    fn value(&self, k: usize, j: usize) -> f64 {
        self[k][j]
    }
}

impl Samples for DMatrix<f64> {
    fn n_samples(&self) -> usize {
        self.nrows()
    }
    fn row_len(&self, _k: usize) -> usize {
        self.ncols()
    }
    fn value(&self, k: usize, j: usize) -> f64 {
        self[(k, j)]
    }
}

/// Checks that there are at least `min` time stamps, all finite and strictly increasing.
pub fn validate_times(times: &[f64], min: usize) -> Result<()> {
    if times.len() < min {
        return Err(PrimitivesError::TooFewSamples { got: times.len(), min });
    }
    for (k, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(PrimitivesError::NonFinite { what: "time stamp", index: k, dof: 0, value: t });
        }
        if k > 0 && t <= times[k - 1] {
            return Err(PrimitivesError::NonMonotonicTime { index: k, previous: times[k - 1], value: t });
        }
    }
    Ok(())
}

/// Copies validated samples into one contiguous column per degree of freedom (`columns[j * n + k]`).
///
/// `what` names the data in error messages (e.g. "position"); `expected_dof` enforces a DoF count.
pub(crate) fn to_columns<S: Samples + ?Sized>(
    times: &[f64],
    samples: &S,
    what: &'static str,
    expected_dof: Option<usize>,
) -> Result<(usize, Vec<f64>)> {
    let n = samples.n_samples();
    if n != times.len() {
        return Err(PrimitivesError::LengthMismatch { times: times.len(), samples: n });
    }
    if n == 0 {
        return Err(PrimitivesError::TooFewSamples { got: 0, min: 3 });
    }
    let dof = samples.row_len(0);
    if dof == 0 {
        return Err(PrimitivesError::ZeroDof);
    }
    if let Some(expected) = expected_dof {
        if dof != expected {
            return Err(PrimitivesError::DofMismatch { what: format!("{what} samples"), expected, got: dof });
        }
    }
    for k in 0..n {
        let len = samples.row_len(k);
        if len != dof {
            return Err(PrimitivesError::DofMismatch {
                what: format!("{what} sample {k}"),
                expected: dof,
                got: len,
            });
        }
    }
    // One DoF at a time into reserved capacity (no zeroing pass over the `dof · n` entries); finiteness is
    // checked afterwards in one pass, and the error names the first bad value in sample order.
    let mut columns = Vec::with_capacity(dof * n);
    for j in 0..dof {
        columns.extend((0..n).map(|k| samples.value(k, j)));
    }
    if !columns.iter().all(|v| v.is_finite()) {
        for k in 0..n {
            for j in 0..dof {
                let v = columns[j * n + k];
                if !v.is_finite() {
                    return Err(PrimitivesError::NonFinite { what, index: k, dof: j, value: v });
                }
            }
        }
    }
    Ok((dof, columns))
}
