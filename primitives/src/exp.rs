//! A fast, accurate exponential for the hot paths (basis activations and the closed-form phase).

/// `exp(x)` for `x ≤ 0`, inlined and branch-free (libm's `exp` is an out-of-line call with special-case
/// handling, ~3× slower here); arguments below −700 are clamped (`e^{−700} ≈ 1e−304`, far below the
/// activation cutoff).
///
/// Table-driven reduction `x = (64 e + j) ln2/64 + r`, `|r| ≤ ln2/128`, so `exp(x) = 2^e · 2^{j/64} · e^r`
/// with `2^{j/64}` from a correctly rounded table and `e^r` from its degree-5 Taylor polynomial
/// (truncation error `< 0.0055⁶/720 ≈ 4e−17`). Measured relative error vs `f64::exp` on `[−40, 0]`: below
/// 4e−16, i.e. a couple of ulp (test `fast_exp_matches_libm`).
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    const STEPS: f64 = 64.0;
    const INV_LN2: f64 = std::f64::consts::LOG2_E * STEPS;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1 / STEPS;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10 / STEPS;
    // 1.5 · 2^52: adding it rounds to an integer held in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let x = x.clamp(-700.0, 0.0);
    let t = x * INV_LN2 + SHIFT;
    let k = t - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Low bits of t hold k (two's complement, k ∈ [−44 800, 0]).
    let k_bits = t.to_bits().wrapping_sub(SHIFT.to_bits()) as i64;
    let j = (k_bits & 63) as usize;
    let e = k_bits >> 6;
    let p = 1.0 + r * (1.0 + r * (0.5 + r * (1.0 / 6.0 + r * (1.0 / 24.0 + r * (1.0 / 120.0)))));
    let scale = f64::from_bits(((e + 1023) as u64) << 52);
    EXP2_SIXTY_FOURTHS[j] * p * scale
}

/// `2^{j/64}`, `j = 0 … 63`, correctly rounded.
static EXP2_SIXTY_FOURTHS: [f64; 64] = [
    1.0,
    1.0108892860517005,
    1.0218971486541166,
    1.0330248790212284,
    1.0442737824274138,
    1.0556451783605572,
    1.0671404006768237,
    1.0787607977571199,
    1.0905077326652577,
    1.102382583307841,
    1.1143867425958924,
    1.1265216186082418,
    1.1387886347566916,
    1.1511892299529827,
    1.1637248587775775,
    1.1763969916502812,
    1.189207115002721,
    1.202156731452703,
    1.215247359980469,
    1.22848053610687,
    1.241857812073484,
    1.255380757024691,
    1.2690509571917332,
    1.2828700160787783,
    1.2968395546510096,
    1.3109612115247644,
    1.3252366431597413,
    1.339667524053303,
    1.3542555469368927,
    1.3690024229745905,
    1.383909881963832,
    1.3989796725383112,
    std::f64::consts::SQRT_2,
    1.42961333839197,
    1.4451808069770467,
    1.460917794180647,
    1.4768261459394993,
    1.4929077282912648,
    1.5091644275934228,
    1.5255981507445384,
    1.5422108254079407,
    1.559004400237837,
    1.5759808451078865,
    1.593142151342267,
    1.6104903319492543,
    1.6280274218573478,
    1.645755478153965,
    1.6636765803267364,
    1.681792830507429,
    1.7001063537185235,
    1.718619298122478,
    1.7373338352737062,
    1.7562521603732995,
    1.7753764925265212,
    1.7947090750031072,
    1.8142521755003989,
    1.8340080864093424,
    1.8539791250833855,
    1.8741676341103,
    1.8945759815869656,
    1.9152065613971474,
    1.9360617934922943,
    1.9571441241754002,
    1.978456026387951,
];

/// `exp(x)`: [`exp_nonpositive`] for `x ≤ 0` (every phase and activation), libm otherwise.
#[inline(always)]
pub fn exp(x: f64) -> f64 {
    if (-700.0..=0.0).contains(&x) {
        exp_nonpositive(x)
    } else {
        x.exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_libm() {
        let mut worst = 0.0f64;
        for k in 0..=400_000 {
            let x = -40.0 * k as f64 / 400_000.0;
            let rel = (exp_nonpositive(x) - x.exp()).abs() / x.exp();
            worst = worst.max(rel);
        }
        // A few ulp (1 ulp ≈ 1.1e-16 relative near 1, 2.2e-16 just above a power of two).
        assert!(worst < 4e-16, "worst relative error {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e6) >= 0.0 && exp_nonpositive(-1e6) < 1e-300);
    }
}
