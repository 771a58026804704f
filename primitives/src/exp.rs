//! A fast, accurate exponential for the hot paths (basis activations and the closed-form phase).

/// `exp(x)` for `x ≤ 0`, inlined and branch-free (libm's `exp` is an out-of-line call with special-case
/// handling, ~3× slower here); arguments below −700 are clamped (`e^{−700} ≈ 1e−304`, far below the
/// activation cutoff).
///
/// Reduction `x = k ln2 + r`, `|r| ≤ ln2/2` (`k` rounded with the 1.5·2^52 shift trick, `k ln2` subtracted
/// in two parts; the high part has 21 trailing zero bits, so `k · LN2_HI` is exact), then
/// `exp(x) = 2^k · (1 + r + r² q(r))` with `q` a degree-9 Chebyshev fit of `(e^r − 1 − r)/r²` on
/// `|r| ≤ ln2/2` (`mpmath.chebyfit` at 50 digits; with the coefficients rounded to f64 the polynomial's
/// relative error is 1.6e−17, far below rounding), evaluated by Estrin's scheme. `2^k` is added to the
/// exponent field as an integer.
///
/// There is no table lookup (the previous version used a 64-entry `2^{j/64}` table with a degree-5
/// polynomial): every operation is a plain f64 or u64 lane operation, so a loop of these exponentials
/// (the basis window) is vectorised by the compiler even with plain SSE2, two per instruction. Measured
/// relative error vs `f64::exp`: 2.2e−16 (≈ 1 ulp) on `[−40, 0]` and on `[−700, 0]` (test
/// `fast_exp_matches_libm`, bound 4e−16, which the table version also met).
#[inline(always)]
pub fn exp_nonpositive(x: f64) -> f64 {
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // 1.5 · 2^52: adding it rounds to an integer held in the low mantissa bits.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // q(r) ≈ (e^r − 1 − r)/r², highest degree first (see above).
    const Q: [f64; 10] = [
        2.510_038_549_551_032e-8,
        2.762_008_844_540_974_6e-7,
        2.755_726_845_999_706_4e-6,
        2.480_152_129_595_437_6e-5,
        1.984_126_986_305_361_8e-4,
        1.388_888_891_721_371_7e-3,
        8.333_333_333_330_062e-3,
        4.166_666_666_662_413e-2,
        1.666_666_666_666_666_9e-1,
        5.000_000_000_000_001e-1,
    ];
    let x = x.clamp(-700.0, 0.0);
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let k = t - SHIFT;
    let r = (x - k * LN2_HI) - k * LN2_LO;
    // Estrin's scheme: the same polynomial as Horner's rule, but 5 dependent multiply-adds deep instead
    // of 9, so consecutive exponentials of a vectorised loop overlap (fifth pass: the basis activations of
    // a rollout waited on Horner's chain).
    let r2 = r * r;
    let r4 = r2 * r2;
    let c = |i: usize| Q[9 - i];
    let (p01, p23, p45, p67, p89) =
        (c(0) + c(1) * r, c(2) + c(3) * r, c(4) + c(5) * r, c(6) + c(7) * r, c(8) + c(9) * r);
    let q = (p01 + p23 * r2) + (p45 + p67 * r2) * r4 + p89 * (r4 * r4);
    let p = 1.0 + (r + r2 * q);
    // The low bits of t hold k (two's complement, k ∈ [−1010, 0]); p ∈ [0.70, 1.42], so adding k to its
    // exponent field stays in the normal range.
    let k_bits = t.to_bits().wrapping_sub(SHIFT.to_bits());
    f64::from_bits(p.to_bits().wrapping_add(k_bits << 52))
}

/// `exp(x)` for the basis activations, `x ∈ [−64, 0]`, to a relative error below 1e−13 (test
/// `activation_exp_matches_libm`: measured 7.9e−14, asserted < 2e−13) — far below the 2e−9 by which the cutoff of
/// [`crate::basis`] already truncates the activations — in ≈ 25 instead of ≈ 35 operations: the
/// polynomial has degree 7 instead of 9 (Chebyshev fit of `(e^r − 1 − r)/r²`, `mpmath.chebyfit` at 50
/// digits; relative error 7.4e−14), `ln 2` is one constant (`|k| ≤ 93` keeps its rounding below 1e−14
/// in `r`) and there is no clamp. Fifth pass: the exponentials were half of a rollout's time.
/// Arguments below −64 are not clamped: callers keep them within (a cutoff band's `m − e_i ≥ −20`).
#[inline(always)]
pub fn exp_activation(x: f64) -> f64 {
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    // q(r) ≈ (e^r − 1 − r)/r², lowest degree first.
    const Q: [f64; 8] = [
        0.499_999_999_999_551_1,
        0.166_666_666_666_625_86,
        0.041_666_666_786_265_73,
        0.008_333_333_344_202_98,
        0.001_388_883_911_057_200_9,
        0.000_198_412_245_996_560_11,
        2.486_787_017_968_772_7e-5,
        2.761_756_478_587_608_6e-6,
    ];
    let t = x * std::f64::consts::LOG2_E + SHIFT;
    let k = t - SHIFT;
    let r = x - k * std::f64::consts::LN_2;
    let (r2, p01, p23, p45, p67) =
        (r * r, Q[0] + Q[1] * r, Q[2] + Q[3] * r, Q[4] + Q[5] * r, Q[6] + Q[7] * r);
    let q = (p01 + p23 * r2) + (p45 + p67 * r2) * (r2 * r2);
    let p = 1.0 + (r + r2 * q);
    let k_bits = t.to_bits().wrapping_sub(SHIFT.to_bits());
    f64::from_bits(p.to_bits().wrapping_add(k_bits << 52))
}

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
    fn activation_exp_matches_libm() {
        let mut worst = 0.0f64;
        for k in 0..=640_000 {
            let x = -64.0 * k as f64 / 640_000.0;
            worst = worst.max((exp_activation(x) - x.exp()).abs() / x.exp());
        }
        for k in 0..=93 {
            for dr in [-0.5, 0.5] {
                let x = ((-(k as f64) + dr) * std::f64::consts::LN_2).clamp(-64.0, 0.0);
                worst = worst.max((exp_activation(x) - x.exp()).abs() / x.exp());
            }
        }
        assert!(worst < 2e-13, "worst relative error on [-64, 0]: {worst:e}");
        assert_eq!(exp_activation(0.0), 1.0);
    }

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
        // The whole clamped range, every reduction interval k ∈ [−1010, 0] (incl. the ends of
        // |r| ≤ ln2/2), and tiny arguments where 1 + r must not lose r.
        let mut worst = 0.0f64;
        for k in 0..=1_400_000 {
            let x = -700.0 * k as f64 / 1_400_000.0;
            worst = worst.max((exp_nonpositive(x) - x.exp()).abs() / x.exp());
        }
        for k in 0..=1010 {
            for dr in [-0.5, 0.5] {
                let x = ((-(k as f64) + dr) * std::f64::consts::LN_2).clamp(-700.0, 0.0);
                worst = worst.max((exp_nonpositive(x) - x.exp()).abs() / x.exp());
            }
        }
        for e in 1..300 {
            let x = -(10f64.powi(-e));
            worst = worst.max((exp_nonpositive(x) - x.exp()).abs() / x.exp());
        }
        assert!(worst < 4e-16, "worst relative error on [-700, 0]: {worst:e}");
        assert_eq!(exp_nonpositive(0.0), 1.0);
        assert!(exp_nonpositive(-1e6) >= 0.0 && exp_nonpositive(-1e6) < 1e-300);
    }
}
