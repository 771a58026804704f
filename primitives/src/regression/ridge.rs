//! Global ridge least squares for the forcing-term weights.
//!
//! Solves `(ΦᵀΦ + λI) W = Φᵀ F` where row `k` of `Φ` is `x_k ψ_i(x_k) / Σ_j ψ_j(x_k)` and column `j` of `F`
//! holds the targets of DoF `j`. `ΦᵀΦ` does not depend on the DoF, so it is built once, Cholesky-factored
//! once and solved for all DoF columns at once.
//!
//! Each sample activates a band of 5-10 neighbouring basis functions (8.6 on average for 50 functions,
//! [`crate::basis`]), so `ΦᵀΦ` is a symmetric band matrix: entry `(a, b)` is non-zero only if some sample
//! activates both, i.e. `|a − b| < w` for the widest per-sample band `w`. Both paths see `Φ` by columns
//! (each basis function is active on one contiguous run of samples, the phase decreasing monotonically)
//! and compute every entry as a dot product of two column segments over their overlap. The fast path
//! (w ≤ 16, ≤ 8 DoF) stores only the upper band (`W` = 12 or 16 diagonals) and factors it with a band
//! Cholesky `UᵀU` (no fill-in outside the band: `N W²/2` instead of `N³/6` multiply-adds) solved for all
//! DoF in fixed 8-wide lanes. Wider bands or more than 8 DoF take a general path: the full matrix and a
//! dense nalgebra Cholesky.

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
    let widest = design.widest;
    if dof <= LANES {
        if widest <= 12 {
            return banded::<12>(n_basis, design, targets, dof, lambda);
        }
        if widest <= 16 {
            return banded::<16>(n_basis, design, targets, dof, lambda);
        }
    }
    let (g, b) = accumulate_columns(n_basis, design, targets, dof);
    solve_normal_equations(g, &b, lambda, lambda)
}

/// Weights `w[i * dof + j]` of the normal equations `(G + diagonal I) W = B` (`G` N × N symmetric, `B`
/// N × dof) by a dense Cholesky; `lambda` is the caller's regularisation, named in the error.
pub(super) fn solve_normal_equations(
    mut gram: DMatrix<f64>,
    rhs: &DMatrix<f64>,
    diagonal: f64,
    lambda: f64,
) -> Result<Vec<f64>> {
    let (n_basis, dof) = rhs.shape();
    for a in 0..n_basis {
        gram[(a, a)] += diagonal;
    }
    let cholesky = gram.cholesky().ok_or(PrimitivesError::NotPositiveDefinite { lambda })?;
    let w = cholesky.solve(rhs);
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

/// DoF handled by the fixed-width path.
const LANES: usize = 8;

/// The upper band of `ΦᵀΦ` (`gram[i * W + d] = G(i, i + d)`, `d < W`; rows padded by `W` so a block
/// starting at any row fits, the padding only ever receives zeros) and `Φᵀ F` in 8 lanes
/// (`rhs[i * LANES + j]`). Requires bands ≤ `W` and DoF ≤ `LANES`.
struct BandedNormal<const W: usize> {
    gram: Vec<f64>,
    rhs: Vec<f64>,
}

/// Builds `ΦᵀΦ` (upper band) and `Φᵀ F` from the columns of `Φ`: every entry is one dot product of two
/// column segments over the samples where both functions are active (see [`Design`]).
///
/// Why by columns: per-sample outer products would do `W` (= 12) Gram updates per active function, of
/// which on average only `(L + 1)/2 ≈ 5` are non-zero (`L ≈ 9` active functions per sample), each a
/// read-modify-write of the band row. A column of a 7-DoF, 1000-sample, 50-function fit is active on
/// ≈ 170 consecutive samples, so the Gram band is `50 · 9` dot products of ≤ 170 terms and `Φᵀ F`
/// `50 · 7` more, in register accumulators.
fn accumulate_banded<const W: usize>(
    n_basis: usize,
    design: &Design,
    targets: &[f64],
    dof: usize,
) -> BandedNormal<W> {
    let n = design.phases.len();
    let mut gram = vec![0.0; (n_basis + W) * W];
    let mut rhs = vec![0.0; n_basis * LANES];
    for (a, (g, r)) in gram.chunks_exact_mut(W).zip(rhs.chunks_exact_mut(LANES)).take(n_basis).enumerate() {
        let (sa, ca) = design.column(a);
        for (d, g) in g.iter_mut().enumerate().take(n_basis - a) {
            let (sb, cb) = design.column(a + d);
            let start = sa.max(sb);
            let end = (sa + ca.len()).min(sb + cb.len());
            if start < end {
                *g = dot(&ca[start - sa..end - sa], &cb[start - sb..end - sb]);
            }
        }
        for (j, r) in r.iter_mut().enumerate().take(dof) {
            *r = dot(ca, &targets[j * n + sa..j * n + sa + ca.len()]);
        }
    }
    BandedNormal { gram, rhs }
}

/// Ridge weights via the band Cholesky of `ΦᵀΦ + λI` (see the module doc).
fn banded<const W: usize>(
    n_basis: usize,
    design: &Design,
    targets: &[f64],
    dof: usize,
    lambda: f64,
) -> Result<Vec<f64>> {
    let BandedNormal { mut gram, mut rhs } = accumulate_banded::<W>(n_basis, design, targets, dof);
    for i in 0..n_basis {
        gram[i * W] += lambda;
    }
    band_cholesky::<W>(&mut gram, n_basis).ok_or(PrimitivesError::NotPositiveDefinite { lambda })?;
    band_solve::<W>(&gram, n_basis, &mut rhs);
    if rhs.iter().any(|v| !v.is_finite()) {
        return Err(PrimitivesError::NotPositiveDefinite { lambda });
    }
    let mut out = vec![0.0; n_basis * dof];
    for (o, r) in out.chunks_exact_mut(dof).zip(rhs.chunks_exact(LANES)) {
        o.copy_from_slice(&r[..dof]);
    }
    Ok(out)
}

/// In-place Cholesky `A = UᵀU` of a symmetric positive definite band matrix given by its upper band
/// (`a[i * W + d] = A(i, i + d)`); on success `a` holds `U` in the same layout. `None` when a pivot is not
/// positive (or not finite): the matrix is not numerically positive definite.
fn band_cholesky<const W: usize>(a: &mut [f64], n: usize) -> Option<()> {
    for i in 0..n {
        // U(k, i) for k ∈ [i − W + 1, i): column i of U above the diagonal, at a[k * W + (i − k)].
        let k0 = i.saturating_sub(W - 1);
        let mut col = [0.0f64; W];
        for (c, k) in col.iter_mut().zip(k0..i) {
            *c = a[k * W + (i - k)];
        }
        let m = i - k0;
        let mut diag = a[i * W];
        for c in &col[..m] {
            diag -= c * c;
        }
        if !(diag > 0.0 && diag.is_finite()) {
            return None;
        }
        let u_ii = diag.sqrt();
        a[i * W] = u_ii;
        let inv = 1.0 / u_ii;
        for d in 1..W.min(n - i) {
            let j = i + d;
            // U(i, j) = (A(i, j) − Σ_k U(k, i) U(k, j)) / U(i, i), k ≥ j − W + 1 (U(k, j) in the band).
            let mut s = a[i * W + d];
            for (c, k) in col[..m].iter().zip(k0..i).skip((j + 1).saturating_sub(W).saturating_sub(k0)) {
                s -= c * a[k * W + (j - k)];
            }
            a[i * W + d] = s * inv;
        }
    }
    Some(())
}

/// Solves `UᵀU X = B` in place for the 8-lane right-hand sides `b[i * LANES + l]` (`U` from
/// [`band_cholesky`]).
fn band_solve<const W: usize>(u: &[f64], n: usize, b: &mut [f64]) {
    // Forward: Uᵀ z = b, z_i = (b_i − Σ_{k<i} U(k, i) z_k) / U(i, i).
    for i in 0..n {
        let mut s: [f64; LANES] = b[i * LANES..(i + 1) * LANES].try_into().expect("lanes");
        for k in i.saturating_sub(W - 1)..i {
            let c = u[k * W + (i - k)];
            let z: &[f64; LANES] = b[k * LANES..(k + 1) * LANES].try_into().expect("lanes");
            for l in 0..LANES {
                s[l] -= c * z[l];
            }
        }
        let inv = 1.0 / u[i * W];
        for (b, s) in b[i * LANES..(i + 1) * LANES].iter_mut().zip(s) {
            *b = s * inv;
        }
    }
    // Back: U x = z, x_i = (z_i − Σ_{j>i} U(i, j) x_j) / U(i, i).
    for i in (0..n).rev() {
        let mut s: [f64; LANES] = b[i * LANES..(i + 1) * LANES].try_into().expect("lanes");
        for d in 1..W.min(n - i) {
            let c = u[i * W + d];
            let x: &[f64; LANES] = b[(i + d) * LANES..(i + d + 1) * LANES].try_into().expect("lanes");
            for l in 0..LANES {
                s[l] -= c * x[l];
            }
        }
        let inv = 1.0 / u[i * W];
        for (b, s) in b[i * LANES..(i + 1) * LANES].iter_mut().zip(s) {
            *b = s * inv;
        }
    }
}

/// `ΦᵀΦ` and `Φᵀ F` as dot products of column segments (any band width and DoF).
fn accumulate_columns(
    n_basis: usize,
    design: &Design,
    targets: &[f64],
    dof: usize,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = design.phases.len();
    let mut g = DMatrix::<f64>::zeros(n_basis, n_basis);
    for a in 0..n_basis {
        let (sa, ca) = design.column(a);
        for b in a..n_basis {
            let (sb, cb) = design.column(b);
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
        let (sa, ca) = design.column(a);
        for j in 0..dof {
            b[(a, j)] = dot(ca, &targets[j * n + sa..j * n + sa + ca.len()]);
        }
    }
    (g, b)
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
        // Fixed-size views: without them each `x[l]` keeps a bounds check and the loop stays scalar
        // (measured 3.4 instead of ≈ 1.3 instructions per product).
        let (x, y): (&[f64; L], &[f64; L]) = (x.try_into().expect("chunk"), y.try_into().expect("chunk"));
        for l in 0..L {
            acc[l] += x[l] * y[l];
        }
    }
    // Reduced as the SSE2 pairs (0, 1) … (6, 7) hold them: pairs (0, 1) + (4, 5) and (2, 3) + (6, 7), then
    // one more pair add and the horizontal sum. (The order ((0 + 1) + (2 + 3)) + … made the compiler pack
    // lanes (0, 4), (1, 5) … with two shuffles per load: 3.5 instead of ≈ 2 instructions per product.)
    let p = [acc[0] + acc[4], acc[1] + acc[5], acc[2] + acc[6], acc[3] + acc[7]];
    let mut s = (p[0] + p[2]) + (p[1] + p[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::basis::Basis;

    /// The banded and the column paths build the normal equations of their definition (a dense `Φ`, up to
    /// summation order), and the band Cholesky solves them like nalgebra's dense one.
    #[test]
    fn banded_and_dense_paths_agree() {
        let basis = Basis::new(30, 2.0, 1.0).unwrap();
        let n = 700;
        let phases: Vec<f64> = (0..n).map(|k| (-2.0 * k as f64 / (n - 1) as f64).exp()).collect();
        let design = Design::new(&basis, &phases);
        let dof = 5;
        let targets: Vec<f64> = (0..dof * n).map(|i| ((i * 37) % 101) as f64 - 50.0).collect();
        const W: usize = 16;
        let normal = accumulate_banded::<W>(30, &design, &targets, dof);
        let (g2, b2) = accumulate_columns(30, &design, &targets, dof);
        // The definition, densely: Φ from the design, ΦᵀΦ and ΦᵀF by nalgebra; for the fits' decreasing
        // phases (the schedule's runs) and increasing ones (sample by sample, runs from the rows).
        let reversed: Vec<f64> = phases.iter().rev().copied().collect();
        for design in [&design, &Design::new(&basis, &reversed)] {
            let phi = design.dense();
            let f = DMatrix::from_column_slice(n, dof, &targets);
            let (g_ref, b_ref) = (phi.transpose() * &phi, phi.transpose() * f);
            let (g, b) = accumulate_columns(30, design, &targets, dof);
            assert!((&g - &g_ref).abs().max() < 1e-12);
            assert!((&b - &b_ref).abs().max() < 1e-9);
        }
        let g1 = DMatrix::from_fn(30, 30, |i, j| {
            let (a, b) = (i.min(j), i.max(j));
            if b - a < W {
                normal.gram[a * W + (b - a)]
            } else {
                0.0
            }
        });
        let b1 = DMatrix::from_fn(30, dof, |i, j| normal.rhs[i * LANES + j]);
        // Entries are sums of ≤ 700 products of magnitude ≤ 50: rounding differences ~1e-12.
        assert!((&g1 - &g2).abs().max() < 1e-12);
        assert!((&b1 - &b2).abs().max() < 1e-9);
        let lambda = 1e-8;
        let w = banded::<W>(30, &design, &targets, dof, lambda).unwrap();
        let mut g = g2.clone();
        for a in 0..30 {
            g[(a, a)] += lambda;
        }
        let dense = g.cholesky().unwrap().solve(&b2);
        let scale = dense.abs().max();
        for i in 0..30 {
            for j in 0..dof {
                assert!((w[i * dof + j] - dense[(i, j)]).abs() <= 1e-9 * scale, "({i}, {j})");
            }
        }
    }
}
