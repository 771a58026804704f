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
pub(crate) fn fit(n_basis: usize, design: &Design, targets: &[f64], dof: usize) -> Vec<f64> {
    let n = design.phases.len();
    let mut numerator = vec![0.0; n_basis * dof];
    let mut denominator = vec![0.0; n_basis];
    for k in 0..n {
        let (lo, row) = design.row(k);
        let s = design.phases[k];
        let scale = design.raw_sum(k);
        for (a, &p) in row.iter().enumerate() {
            let i = lo + a;
            let psi = p * scale;
            denominator[i] += psi * s * s;
            let num = &mut numerator[i * dof..(i + 1) * dof];
            for (j, num) in num.iter_mut().enumerate() {
                *num += psi * s * targets[j * n + k];
            }
        }
    }
    for i in 0..n_basis {
        let d = denominator[i];
        for w in &mut numerator[i * dof..(i + 1) * dof] {
            *w = if d > f64::MIN_POSITIVE { *w / d } else { 0.0 };
        }
    }
    numerator
}
