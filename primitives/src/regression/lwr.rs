//! The paper's locally weighted regression (section II-A, after Schaal et al.).
//!
//! For every basis function `i` and degree of freedom `j` independently, minimise
//! `Σ_k ψ_i(x_k) (f_target,kj − w_ij s_k)²` with `s_k = x_k` (the phase factor of our forcing term), whose
//! solution is `w_ij = Σ_k ψ_i(x_k) s_k f_kj / Σ_k ψ_i(x_k) s_k²`. The raw activations `ψ_i` (eq. 6) weight
//! the samples; the prediction then blends the local models with the normalised activations of eq. 5.
//! A basis function that no sample activates (a gap in the data wider than a few basis spacings) gets
//! `w_i = 0`.

use super::Design;

/// Weights `w[i * dof + j]` for column-major targets `targets[j * n + k]`.
///
/// By columns of the design ([`Design`]): its entries are `φ_i = x ψ_i / Σψ`, so with the raw sum `Σψ`
/// of each sample `ψ_i s = φ_i Σψ` and the sums above run along each function's samples.
pub(crate) fn fit(n_basis: usize, design: &Design, targets: &[f64], dof: usize) -> Vec<f64> {
    let n = design.len();
    let raw_sums: Vec<f64> = (0..n).map(|k| design.raw_sum(k)).collect();
    let mut weights = vec![0.0; n_basis * dof];
    let mut psi_s = Vec::with_capacity(n);
    for (i, w) in weights.chunks_exact_mut(dof).enumerate() {
        let (s, column) = design.column(i);
        let k = s..s + column.len();
        // ψ_i(x_k) s_k for the run.
        psi_s.clear();
        psi_s.extend(column.iter().zip(&raw_sums[k.clone()]).map(|(phi, sum)| phi * sum));
        let d: f64 = psi_s.iter().zip(&design.phases[k.clone()]).map(|(p, x)| p * x).sum();
        for (j, w) in w.iter_mut().enumerate() {
            let num: f64 =
                psi_s.iter().zip(&targets[j * n + k.start..j * n + k.end]).map(|(p, f)| p * f).sum();
            *w = if d > f64::MIN_POSITIVE { num / d } else { 0.0 };
        }
    }
    weights
}
