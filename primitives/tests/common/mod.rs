//! Shared test trajectories.
#![allow(dead_code)]

/// Minimum-jerk profile `s(u) = 10u³ − 15u⁴ + 6u⁵` (zero velocity and acceleration at both ends).
pub fn min_jerk(u: f64) -> f64 {
    let u = u.clamp(0.0, 1.0);
    u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
}

/// A smooth 7-DoF reach of `duration` seconds: joint `j` moves by `0.2 + 0.15 j` rad along a minimum-jerk
/// profile with a via-point-like bump `±0.1 sin(2π s)`; starts and ends at rest.
pub fn reach(t: f64, duration: f64, dof: usize) -> Vec<f64> {
    let s = min_jerk(t / duration);
    (0..dof)
        .map(|j| {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            -0.3 + 0.1 * j as f64
                + (0.2 + 0.15 * j as f64) * s
                + sign * 0.1 * (2.0 * std::f64::consts::PI * s).sin()
        })
        .collect()
}

/// Exact acceleration of [`reach`] (analytic derivatives of the minimum-jerk profile and the bump).
pub fn reach_acceleration(t: f64, duration: f64, dof: usize) -> Vec<f64> {
    let u = (t / duration).clamp(0.0, 1.0);
    let s = min_jerk(u);
    let sd = (30.0 * u * u - 60.0 * u * u * u + 30.0 * u.powi(4)) / duration;
    let sdd = (60.0 * u - 180.0 * u * u + 120.0 * u * u * u) / (duration * duration);
    let w = 2.0 * std::f64::consts::PI;
    (0..dof)
        .map(|j| {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            (0.2 + 0.15 * j as f64) * sdd
                + sign * 0.1 * (w * (w * s).cos() * sdd - w * w * (w * s).sin() * sd * sd)
        })
        .collect()
}

/// `n` uniform samples of [`reach`] over `[0, duration]`.
pub fn reach_samples(n: usize, duration: f64, dof: usize) -> (Vec<f64>, Vec<Vec<f64>>) {
    let times: Vec<f64> = (0..n).map(|k| duration * k as f64 / (n - 1) as f64).collect();
    let samples = times.iter().map(|&t| reach(t, duration, dof)).collect();
    (times, samples)
}

/// Largest absolute difference between two equally shaped matrices.
pub fn max_abs_diff(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    a.iter().zip(b.iter()).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}
