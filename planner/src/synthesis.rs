//! From the sequence of eq. 19 to a new CMP: the kinematic DMP is fitted to a C¹ curve through the
//! sequence's mean positions *and* mean velocities (cubic Hermite segments, sampled every 2 ms at κ = 1),
//! and each torque DMP (eq. 13) to a Catmull-Rom curve through the mean torques at that κ's times (the
//! durations t_d scale with κ: t_d = κ Δ n_k / visits). Dense samples are needed because a path holds only
//! a few dozen nodes, too few for the DMP's derivative estimates.

use primitives::{Cmp, Dmp, DmpConfig, InitialVelocity, Regression};
use protocol::msg::planner::{SequencePoint, Synthesized};

/// Interval of the dense samples at κ = 1 [s].
pub const SAMPLE_INTERVAL: f64 = 0.002;

/// Cubic Hermite on [0, h] from (p0, m0) to (p1, m1) at s ∈ [0, h] (m are slopes per second).
pub(crate) fn hermite(p0: f64, m0: f64, p1: f64, m1: f64, h: f64, s: f64) -> f64 {
    let u = s / h;
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * p0
        + (u3 - 2.0 * u2 + u) * h * m0
        + (-2.0 * u3 + 3.0 * u2) * p1
        + (u3 - u2) * h * m1
}

/// Samples every `dt` on [times[0], times[last]] of the Hermite curve through `values` (one row per time)
/// with slopes `slopes`.
fn dense(times: &[f64], values: &[Vec<f64>], slopes: &[Vec<f64>], dt: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let end = *times.last().expect("at least two points");
    let n = (end / dt).ceil() as usize;
    let (mut ts, mut rows) = (Vec::with_capacity(n + 1), Vec::with_capacity(n + 1));
    let mut seg = 0;
    for k in 0..=n {
        // The last sample is the end itself; a grid point within dt/1000 of it becomes the end, so that
        // rounding never makes two equal (or nearly equal) time stamps, which the DMP fit refuses.
        let t = if k as f64 * dt >= end - 1e-3 * dt { end } else { k as f64 * dt };
        while seg + 2 < times.len() && t > times[seg + 1] {
            seg += 1;
        }
        let (a, b) = (times[seg], times[seg + 1]);
        let h = b - a;
        rows.push(
            (0..values[0].len())
                .map(|j| {
                    hermite(values[seg][j], slopes[seg][j], values[seg + 1][j], slopes[seg + 1][j], h, t - a)
                })
                .collect(),
        );
        ts.push(t);
        if t >= end {
            break;
        }
    }
    (ts, rows)
}

/// Catmull-Rom slopes (central differences; one-sided at the ends; zero at the ends for torques that
/// start and end at rest would be wrong: the torque at rest is not zero under friction, so one-sided).
fn finite_difference_slopes(times: &[f64], values: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = times.len();
    (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let h = times[b] - times[a];
            (0..values[i].len()).map(|j| (values[b][j] - values[a][j]) / h).collect()
        })
        .collect()
}

/// Encode `sequence` (times at κ = `kappa`) as a CMP with torque DMPs for every κ in `kappas` (the order of
/// each point's `torques`).
pub fn synthesize(sequence: &[SequencePoint], kappa: f64, kappas: &[f64]) -> primitives::Result<Synthesized> {
    if sequence.len() < 2 {
        return Err(primitives::PrimitivesError::TooFewSamples { got: sequence.len(), min: 2 });
    }
    let dof = sequence[0].state.len() / 2;
    let unit_times: Vec<f64> = sequence.iter().map(|p| p.time_s / kappa).collect();
    let q: Vec<Vec<f64>> = sequence.iter().map(|p| (0..dof).map(|j| p.state[2 * j]).collect()).collect();
    let qd: Vec<Vec<f64>> = sequence.iter().map(|p| (0..dof).map(|j| p.state[2 * j + 1]).collect()).collect();
    let (times, positions) = dense(&unit_times, &q, &qd, SAMPLE_INTERVAL);
    let (kinematic, kinematic_fit) =
        Dmp::fit(&times, &positions, &DmpConfig::default(), Regression::default())?;
    let mut cmp = Cmp::new(kinematic);
    let torque_config = DmpConfig { initial_velocity: InitialVelocity::Zero, ..DmpConfig::default() };
    let mut torque_fits = Vec::with_capacity(kappas.len());
    for (m, &k) in kappas.iter().enumerate() {
        let tk: Vec<f64> = unit_times.iter().map(|t| t * k).collect();
        let tau: Vec<Vec<f64>> = sequence.iter().map(|p| p.torques[m].clone()).collect();
        let slopes = finite_difference_slopes(&tk, &tau);
        let (times_k, torques) = dense(&tk, &tau, &slopes, SAMPLE_INTERVAL * k);
        let fit = cmp.fit_torque(k, &times_k, &torques, &torque_config, Regression::default())?;
        torque_fits.push((k, fit));
    }
    Ok(Synthesized {
        cmp: serde_json::to_value(&cmp).expect("CMPs serialise"),
        duration_s: *unit_times.last().expect("two points"),
        kinematic_fit,
        torque_fits,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dense_samples_strictly_increase_when_the_end_is_a_rounding_away_from_the_grid() {
        // 1130 × 2 ms in floating point, and the next representable time after it: the end of a
        // synthesized path can land there.
        let grid = 1130.0 * SAMPLE_INTERVAL;
        for end in [grid, f64::from_bits(grid.to_bits() + 1), f64::from_bits(grid.to_bits() - 1), grid + 1e-9]
        {
            let (times, rows) =
                dense(&[0.0, end], &[vec![0.0], vec![1.0]], &[vec![0.0], vec![0.0]], SAMPLE_INTERVAL);
            assert!(times.windows(2).all(|w| w[1] - w[0] > 1e-3 * SAMPLE_INTERVAL), "end {end}");
            assert_eq!(*times.last().unwrap(), end);
            assert_eq!(rows.len(), times.len());
            assert!((rows.last().unwrap()[0] - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn hermite_interpolates_values_and_slopes() {
        let (p0, m0, p1, m1, h) = (0.2, 1.0, 0.8, -0.5, 0.3);
        assert!((hermite(p0, m0, p1, m1, h, 0.0) - p0).abs() < 1e-15);
        assert!((hermite(p0, m0, p1, m1, h, h) - p1).abs() < 1e-15);
        let e = 1e-7;
        let slope0 = (hermite(p0, m0, p1, m1, h, e) - p0) / e;
        assert!((slope0 - m0).abs() < 1e-5, "{slope0}");
    }

    #[test]
    fn a_sequence_becomes_a_cmp_that_starts_and_ends_on_it() {
        // A straight 1 s reach of two joints, as 11 sequence points with their velocities.
        let seq: Vec<SequencePoint> = (0..=10)
            .map(|i| {
                let s = i as f64 / 10.0;
                let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
                let v = 30.0 * s * s * (1.0 - s) * (1.0 - s);
                SequencePoint {
                    state: vec![p, v, -p, -v],
                    torques: vec![vec![1.0 + p, 0.5], vec![1.0 + p, 0.5]],
                    time_s: 2.0 * s,
                }
            })
            .collect();
        let out = synthesize(&seq, 2.0, &[1.0, 2.0]).unwrap();
        let cmp = Cmp::from_json(&out.cmp.to_string()).unwrap();
        assert!((out.duration_s - 1.0).abs() < 1e-12);
        assert_eq!(cmp.kappas(), vec![1.0, 2.0]);
        assert_eq!(cmp.kinematic().start(), &[0.0, 0.0]);
        assert_eq!(cmp.kinematic().goal(), &[1.0, -1.0]);
        assert!(out.kinematic_fit.worst_rmse() < 1e-3, "{:?}", out.kinematic_fit);
        for (_, f) in &out.torque_fits {
            assert!(f.worst_rmse() < 1e-2, "{f:?}");
        }
        assert!(synthesize(&seq[..1], 1.0, &[1.0]).is_err());
    }
}
