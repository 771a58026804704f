//! Global ridge least squares for the forcing-term weights.
//!
//! Solves `(ΦᵀΦ + λI) W = Φᵀ F` where row `k` of `Φ` is `x_k ψ_i(x_k) / Σ_j ψ_j(x_k)` and column `j` of `F`
//! holds the targets of DoF `j`. `ΦᵀΦ` does not depend on the DoF, so it is built once, Cholesky-factored
//! once (nalgebra, `N³/6` multiply-adds) and solved for all DoF columns at once.
//!
//! Each sample activates a band of ~9 neighbouring basis functions, so both products are accumulated from
//! per-sample outer products over fixed-width blocks (16 Gram columns, 8 DoF), which the compiler
//! vectorises. Wider bands or more than 8 DoF take a general path: `Φ` by columns (each basis function is
//! active on one contiguous run of samples, the phase decreasing monotonically) and every entry as a dot
//! product of two column segments over their overlap.

use nalgebra::DMatrix;

use super::Design;
use crate::error::{PrimitivesError, Result};

/// Weights `w[i * dof + j]` for column-major targets `targets[j * n + k]`.
pub(crate) fn fit(
    n_basis: usize,
    design: &Design,
    targets: &[f64],
    dof: usize,
    lambda: f64,
) -> Result<Vec<f64>> {
    if !(lambda.is_finite() && lambda >= 0.0) {
        return Err(PrimitivesError::InvalidParameter {
            name: "ridge lambda",
            value: lambda,
            expected: "finite and >= 0 (default 1e-8)",
        });
    }
    let n = design.phases.len();
    let widest = (0..n).map(|k| design.row(k).1.len()).max().unwrap_or(0);
    let (g, b) = if widest <= BLOCK && dof <= LANES {
        accumulate_blocks(n_basis, design, targets, dof)
    } else {
        accumulate_columns(n_basis, design, targets, dof)
    };
    let mut g = g;
    for a in 0..n_basis {
        g[(a, a)] += lambda;
    }
    let cholesky = g.cholesky().ok_or(PrimitivesError::NotPositiveDefinite { lambda })?;
    let w = cholesky.solve(&b);
    if w.iter().any(|v| !v.is_finite()) {
        return Err(PrimitivesError::NotPositiveDefinite { lambda });
    }
    let mut out = vec![0.0; n_basis * dof];
    for i in 0..n_basis {
        for j in 0..dof {
            out[i * dof + j] = w[(i, j)];
        }
    }
    Ok(out)
}

/// Gram-matrix columns updated per active function in the fixed-width path (wider bands use columns).
const BLOCK: usize = 16;
/// DoF handled by the fixed-width path.
const LANES: usize = 8;

/// `ΦᵀΦ` and `Φᵀ F` from per-sample outer products over fixed-width blocks (bands ≤ BLOCK, DoF ≤ LANES):
/// every update is a constant-length loop the compiler vectorises. The Gram rows are padded by BLOCK
/// columns so a block starting at any column fits; the padding only ever receives zeros.
fn accumulate_blocks(
    n_basis: usize,
    design: &Design,
    targets: &[f64],
    dof: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = design.phases.len();
    let row_len = n_basis + BLOCK;
    let mut gram = vec![0.0; n_basis * row_len];
    let mut rhs = vec![0.0; n_basis * LANES];
    for k in 0..n {
        let (lo, row) = design.row(k);
        let x = design.phases[k];
        let mut phi = [0.0f64; BLOCK];
        for (p, &r) in phi.iter_mut().zip(row) {
            *p = r * x;
        }
        let mut t = [0.0f64; LANES];
        for (j, t) in t.iter_mut().enumerate().take(dof) {
            *t = targets[j * n + k];
        }
        for (a, &pa) in phi.iter().enumerate().take(row.len()) {
            let i = lo + a;
            let g: &mut [f64; BLOCK] =
                (&mut gram[i * row_len + lo..i * row_len + lo + BLOCK]).try_into().expect("padded Gram row");
            for (g, &pb) in g.iter_mut().zip(&phi) {
                *g += pa * pb;
            }
            let r: &mut [f64; LANES] = (&mut rhs[i * LANES..(i + 1) * LANES]).try_into().expect("rhs row");
            for (r, &t) in r.iter_mut().zip(&t) {
                *r += pa * t;
            }
        }
    }
    let g = DMatrix::from_fn(n_basis, n_basis, |i, j| gram[i * row_len + j]);
    let b = DMatrix::from_fn(n_basis, dof, |i, j| rhs[i * LANES + j]);
    (g, b)
}

/// `ΦᵀΦ` and `Φᵀ F` as dot products of column segments (any band width and DoF).
fn accumulate_columns(
    n_basis: usize,
    design: &Design,
    targets: &[f64],
    dof: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = design.phases.len();
    let columns = Columns::new(n_basis, design);
    let mut g = DMatrix::<f64>::zeros(n_basis, n_basis);
    for a in 0..n_basis {
        let (sa, ca) = columns.get(a);
        for b in a..n_basis {
            let (sb, cb) = columns.get(b);
            let start = sa.max(sb);
            let end = (sa + ca.len()).min(sb + cb.len());
            if start < end {
                let v = dot(&ca[start - sa..end - sa], &cb[start - sb..end - sb]);
                g[(a, b)] = v;
                g[(b, a)] = v;
            }
        }
    }
    let mut b = DMatrix::<f64>::zeros(n_basis, dof);
    for a in 0..n_basis {
        let (sa, ca) = columns.get(a);
        for j in 0..dof {
            b[(a, j)] = dot(ca, &targets[j * n + sa..j * n + sa + ca.len()]);
        }
    }
    (g, b)
}

/// `Φ` by columns: for basis function `a`, the samples `start[a] .. start[a] + len` and their entries
/// (zero where a sample inside the run does not activate `a`).
struct Columns {
    start: Vec<usize>,
    offset: Vec<usize>,
    values: Vec<f64>,
}

impl Columns {
    fn new(n_basis: usize, design: &Design) -> Self {
        let n = design.phases.len();
        let mut first = vec![usize::MAX; n_basis];
        let mut last = vec![0usize; n_basis];
        for k in 0..n {
            let (lo, row) = design.row(k);
            for i in lo..lo + row.len() {
                first[i] = first[i].min(k);
                last[i] = last[i].max(k);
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
        let mut values = vec![0.0; offset[n_basis]];
        for k in 0..n {
            let (lo, row) = design.row(k);
            let x = design.phases[k];
            for (a, &r) in row.iter().enumerate() {
                let i = lo + a;
                values[offset[i] + k - first[i]] = r * x;
            }
        }
        Self { start: first, offset, values }
    }

    #[inline]
    fn get(&self, a: usize) -> (usize, &[f64]) {
        (self.start[a], &self.values[self.offset[a]..self.offset[a + 1]])
    }
}

/// Dot product with eight independent accumulators (vectorisable; the summation order is fixed, so results
/// are deterministic).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    const L: usize = 8;
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f64; L];
    let (ca, cb) = (a.chunks_exact(L), b.chunks_exact(L));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..L {
            acc[l] += x[l] * y[l];
        }
    }
    let mut s = ((acc[0] + acc[1]) + (acc[2] + acc[3])) + ((acc[4] + acc[5]) + (acc[6] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;

    /// The fixed-width and the column paths build the same normal equations (up to summation order).
    #[test]
    fn block_and_column_accumulation_agree() {
        let basis = Basis::new(30, 2.0, 1.0).unwrap();
        let n = 700;
        let phases: Vec<f64> = (0..n).map(|k| (-2.0 * k as f64 / (n - 1) as f64).exp()).collect();
        let design = Design::new(&basis, &phases);
        let dof = 5;
        let targets: Vec<f64> = (0..dof * n).map(|i| ((i * 37) % 101) as f64 - 50.0).collect();
        let (g1, b1) = accumulate_blocks(30, &design, &targets, dof);
        let (g2, b2) = accumulate_columns(30, &design, &targets, dof);
        // Entries are sums of ≤ 700 products of magnitude ≤ 50: rounding differences ~1e-12.
        assert!((g1 - g2).abs().max() < 1e-12);
        assert!((b1 - b2).abs().max() < 1e-9);
    }
}
