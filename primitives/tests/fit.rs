//! Learning DMPs from sampled trajectories: reproduction accuracy of both estimators, non-uniform
//! sampling, the input formats and the fit report.

// Matrix rows and DoF are indexed side by side; index loops read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

mod common;

use nalgebra::DMatrix;
use primitives::{Dmp, DmpConfig, Integrator, Regression};

/// Acceptance: a smooth 2 s, 7-DoF reach with 50 basis functions and global least squares reproduces the
/// data with RMSE ≤ 1e-4 rad. Measured 3.7e-6 rad (max error 2.1e-5 rad, near the end of the movement
/// where the phase factor x ≈ 0.135 weakens the forcing term); the bound leaves a factor 27.
#[test]
fn ridge_reproduces_a_7dof_reach_within_1e_4_rad() {
    let (times, samples) = common::reach_samples(1000, 2.0, 7);
    let (dmp, report) = Dmp::fit(&times, &samples, &DmpConfig::default(), Regression::default()).unwrap();
    assert_eq!((dmp.dof(), dmp.n_basis(), report.n_samples), (7, 50, 1000));
    assert!((dmp.duration() - 2.0).abs() < 1e-12);
    assert_eq!(dmp.start(), &samples[0][..]);
    assert_eq!(dmp.goal(), &samples[999][..]);
    assert!(report.worst_rmse() <= 1e-4, "RMSE {:e}", report.worst_rmse());
    // Measured max error 2.1e-5 rad.
    assert!(report.worst_max_error() <= 1e-4, "max error {:e}", report.worst_max_error());
}

/// The paper's locally weighted regression is biased where the target curves within a basis width.
/// Measured on the same reach: RMSE 1.86e-3 rad, max error 3.45e-3 rad with 50 basis functions; bounds
/// 2.5e-3 / 5e-3. It converges with more basis functions (measured 4.7e-4 rad at 100, 4× better),
/// and global least squares is at least 100× more accurate for the same basis.
#[test]
fn lwr_reproduces_within_its_stated_bound() {
    let (times, samples) = common::reach_samples(1000, 2.0, 7);
    let config = DmpConfig::default();
    let (_, lwr) = Dmp::fit(&times, &samples, &config, Regression::Lwr).unwrap();
    assert!(lwr.worst_rmse() <= 2.5e-3, "LWR RMSE {:e}", lwr.worst_rmse());
    assert!(lwr.worst_max_error() <= 5e-3, "LWR max error {:e}", lwr.worst_max_error());
    let more = DmpConfig { n_basis: 100, ..config };
    let (_, lwr100) = Dmp::fit(&times, &samples, &more, Regression::Lwr).unwrap();
    assert!(lwr100.worst_rmse() < lwr.worst_rmse() / 3.0, "100 basis: {:e}", lwr100.worst_rmse());
    let (_, ridge) = Dmp::fit(&times, &samples, &config, Regression::default()).unwrap();
    assert!(ridge.worst_rmse() * 100.0 < lwr.worst_rmse());
}

/// Non-uniform time stamps (jittered 1 kHz-ish sampling, spacing between 0.5 and 3.5 ms, shifted to start
/// at t = 5 s): the three-point derivatives are only first order where the spacing jumps, but the fit
/// still reproduces within the acceptance bound (measured RMSE 9.4e-6 rad, max 3.1e-5 rad).
#[test]
fn non_uniform_sampling_and_offset_start_time() {
    let mut times = vec![5.0];
    let mut k = 0u64;
    while *times.last().unwrap() < 7.0 {
        // Deterministic pseudo-random spacing in [0.5, 3.5] ms.
        k = k.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        let u = (k >> 11) as f64 / (1u64 << 53) as f64;
        times.push(times.last().unwrap() + 0.0005 + 0.003 * u);
    }
    let duration = times.last().unwrap() - 5.0;
    let samples: Vec<Vec<f64>> = times.iter().map(|t| common::reach(t - 5.0, duration, 7)).collect();
    let (dmp, report) = Dmp::fit(&times, &samples, &DmpConfig::default(), Regression::default()).unwrap();
    assert!((dmp.duration() - duration).abs() < 1e-12);
    assert!(report.worst_rmse() <= 1e-4, "RMSE {:e}", report.worst_rmse());
}

/// `Vec<Vec<f64>>`, slices of arrays and a `DMatrix` (rows = samples) are the same input; a rollout's
/// matrix can be fitted again.
#[test]
fn input_formats_agree() {
    let (times, samples) = common::reach_samples(400, 2.0, 3);
    let config = DmpConfig::default();
    let (a, _) = Dmp::fit(&times, &samples, &config, Regression::default()).unwrap();
    let m = DMatrix::from_fn(400, 3, |k, j| samples[k][j]);
    let (b, _) = Dmp::fit(&times, &m, &config, Regression::default()).unwrap();
    let arrays: Vec<[f64; 3]> = samples.iter().map(|s| [s[0], s[1], s[2]]).collect();
    let (c, _) = Dmp::fit(&times, &arrays[..], &config, Regression::default()).unwrap();
    assert_eq!(a, b);
    assert_eq!(a, c);
    let rollout = a.rollout(1.0, 0.005).unwrap();
    let (d, report) = Dmp::fit(&rollout.times, &rollout.positions, &config, Regression::default()).unwrap();
    // Re-fitting the DMP's own (coarser, 200 Hz) trajectory: measured 5.6e-6 rad.
    assert!(report.worst_rmse() < 3e-5, "{:e}", report.worst_rmse());
    assert_eq!(d.dof(), 3);
}

/// Known derivatives (here central differences with h = 1e-5 s, accurate to ~1e-9) can replace the
/// three-point ones: measured RMSE 1.07e-6 vs 1.30e-6 rad with the data's own differences.
#[test]
fn fit_with_known_derivatives() {
    let (times, samples) = common::reach_samples(1000, 2.0, 2);
    let h = 1e-5;
    let d =
        |t: f64, j: usize| (common::reach(t + h, 2.0, 2)[j] - common::reach(t - h, 2.0, 2)[j]) / (2.0 * h);
    let dd = |t: f64, j: usize| {
        (common::reach(t + h, 2.0, 2)[j] - 2.0 * common::reach(t, 2.0, 2)[j]
            + common::reach(t - h, 2.0, 2)[j])
            / (h * h)
    };
    let vel: Vec<Vec<f64>> = times.iter().map(|&t| (0..2).map(|j| d(t, j)).collect()).collect();
    let acc: Vec<Vec<f64>> = times.iter().map(|&t| (0..2).map(|j| dd(t, j)).collect()).collect();
    let (_, report) =
        Dmp::fit_with_derivatives(&times, &samples, &vel, &acc, &DmpConfig::default(), Regression::default())
            .unwrap();
    assert!(report.worst_rmse() <= 1e-4, "{:e}", report.worst_rmse());
}

/// The report (the rollout at the data's time stamps, RK4 steps of at most `RK4_OMEGA_STEP / ω`) equals a
/// fine-step rollout: measured difference in RMSE 4.5e-11 rad (1000 samples), 4.2e-10 rad (300); bound
/// 2e-9.
#[test]
fn report_equals_a_fine_rollout() {
    for n in [1000, 1001, 300] {
        let (times, samples) = common::reach_samples(n, 2.0, 7);
        let (dmp, report) = Dmp::fit(&times, &samples, &DmpConfig::default(), Regression::default()).unwrap();
        let fine = dmp.rollout_at_times(1.0, &times, 1e-4, Integrator::Rk4).unwrap();
        for j in 0..7 {
            let sq: f64 = (0..n).map(|k| (fine.positions[(k, j)] - samples[k][j]).powi(2)).sum();
            let rmse = (sq / n as f64).sqrt();
            assert!(
                (rmse - report.rmse[j]).abs() < 2e-9,
                "n = {n}, dof {j}: {rmse:e} vs {:e}",
                report.rmse[j]
            );
        }
    }
}

/// Configurable constants are honoured and stored.
#[test]
fn custom_constants() {
    let (times, samples) = common::reach_samples(500, 1.0, 2);
    let config = DmpConfig { n_basis: 30, alpha_z: 25.0, beta_z: 6.25, alpha_x: 3.0, ..DmpConfig::default() };
    let (dmp, report) = Dmp::fit(&times, &samples, &config, Regression::default()).unwrap();
    assert_eq!((dmp.n_basis(), dmp.alpha_z(), dmp.beta_z()), (30, 25.0, 6.25));
    assert_eq!(dmp.phase_system().alpha_x, 3.0);
    // Measured 4.9e-6 rad with 30 basis functions over 1 s.
    assert!(report.worst_rmse() < 1e-4, "{:e}", report.worst_rmse());
}

/// Measured torques (the stages' fixture at κ = 1 plus white noise of σ = 0.05 N·m at 1 kHz, the LWR's
/// torque sensors as the plant models them): the noise adds less than one σ to the output-error fit's worst
/// deviation from the noise-free signal (measured 0.116 N·m, 0.081 fitted on the noise-free signal), while
/// the equation-error fit, whose targets are the signal's second difference, swings at the start (measured
/// 8.2 N·m). On the noise-free signal the output-error fit is the closer one too (0.081 against 0.45 N·m:
/// the fixture's torque is not at rest at the start, which a start at rest leaves to the weights).
#[test]
fn output_error_fits_noisy_torques_without_the_start_swing() {
    let (times, clean) = common::recorded_torques(1.0);
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    };
    let noisy: Vec<Vec<f64>> = clean
        .iter()
        .map(|row| {
            row.iter()
                .map(|x| {
                    let (a, b) = (uniform(), uniform());
                    x + 0.05 * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
                })
                .collect()
        })
        .collect();
    let config = DmpConfig { initial_velocity: primitives::InitialVelocity::Zero, ..DmpConfig::default() };
    let deviation = |data: &Vec<Vec<f64>>, method| {
        let (dmp, _) = Dmp::fit(&times, data, &config, method).unwrap();
        let r = dmp.rollout_at_times(1.0, &times, 1e-3, Integrator::Rk4).unwrap();
        let mut worst = 0.0f64;
        for k in 0..times.len() {
            for j in 0..clean[k].len() {
                worst = worst.max((r.positions[(k, j)] - clean[k][j]).abs());
            }
        }
        worst
    };
    let oe = primitives::TORQUE_REGRESSION;
    let (oe_noisy, ridge_noisy) = (deviation(&noisy, oe), deviation(&noisy, Regression::default()));
    let (oe_clean, ridge_clean) = (deviation(&clean, oe), deviation(&clean, Regression::default()));
    assert!(oe_noisy <= oe_clean + 0.05, "output error: {oe_noisy} on noisy, {oe_clean} on clean torques");
    assert!(ridge_noisy > 10.0 * oe_noisy, "equation error on noisy torques: {ridge_noisy}");
    assert!(oe_clean <= ridge_clean, "clean: output error {oe_clean}, ridge {ridge_clean}");
}
