//! The torque signal τ_j(t) that eq. 13 learns, from one high-gain (C_high) run.
//!
//! The paper learns "the control torque τ_ff produced by the high gain feedback controller":
//! [`Target::Commanded`] (the default) is that torque, τ_cmd(t) as the robot reports it. Along the C_high
//! run τ_cmd is exactly the torque the motion needed beyond the robot's own gravity compensation (the arm
//! moved under it).
//!
//! [`Target::LowGainCompensated`] adds the damping torque C_low will apply along the same motion,
//! recovered from the impedance law τ_cmd = K (q_d − q) − D (q̇ − α q̇_d) + τ_ff itself, model-free:
//!
//! τ_j(t) = τ_cmd,j(t) + √(K_low / K_high) · (K_high (q_d − q) + τ_ff − τ_cmd),
//!
//! since the same normalised damping ζ and the same m_jj(q) give D ∝ √K. Where the robot damps the
//! measured velocity (α = 0) this removes C_low's damping lag e ≈ 2ζ q̇ √(m_jj / K_low), which the literal
//! torque leaves; where it damps the velocity error (α = 1, the calibrated plant) it is a small correction.
//! The figures of both are in `docs/feedforward.md`. The result is tied to the C_low gains it is learned
//! for (`low_ratio`, ζ), which the learner stores with the CMP's fit report.

use protocol::msg::executor::{Controller, Gains, RunSamples};
use protocol::msg::learner::Target;

/// Why a run cannot be learned from.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TargetError {
    #[error("the run has {0} usable periods; at least 10 consecutive ones are needed")]
    TooShort(usize),
    #[error("the run's rows are ragged: {0}")]
    Ragged(String),
    #[error("non-finite torque or position at row {0}")]
    NonFinite(usize),
}

/// Times [s] and torques (one row per time, one column per joint) to fit the torque DMP on.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueSamples {
    pub times: Vec<f64>,
    pub torques: Vec<Vec<f64>>,
}

/// τ_j(t) of eq. 13 from a C_high run. Row k of the run holds the setpoint sent at state k and the state
/// k's measured q; the torque of the period that setpoint governed arrives with state k + 1. Pairs are
/// taken only where the seqs are consecutive (real time may skip a state).
pub fn feedforward_target(
    run: &RunSamples,
    gains: &Gains,
    target: Target,
) -> Result<TorqueSamples, TargetError> {
    let n = run.len();
    let dof = run.dof;
    for (what, len) in [
        ("q_desired", run.q_desired.len()),
        ("q", run.q.len()),
        ("tau_commanded", run.tau_commanded.len()),
        ("tau_ff", run.tau_ff.len()),
    ] {
        if len != n * dof {
            return Err(TargetError::Ragged(format!("{what} has {len} values for {n} rows of {dof}")));
        }
    }
    if run.seq.len() != n {
        return Err(TargetError::Ragged(format!("seq has {} values for {n} rows", run.seq.len())));
    }
    let scale = (1.0 / gains.low_ratio).sqrt();
    let mut out = TorqueSamples { times: Vec::with_capacity(n), torques: Vec::with_capacity(n) };
    for k in 0..n.saturating_sub(1) {
        if run.seq[k + 1] != run.seq[k] + 1 {
            continue;
        }
        let (qd, q, tau_next, ff) = (
            run.row(&run.q_desired, k),
            run.row(&run.q, k),
            run.row(&run.tau_commanded, k + 1),
            run.row(&run.tau_ff, k),
        );
        let mut row = Vec::with_capacity(dof);
        for j in 0..dof {
            let tau = tau_next[j];
            let v = match target {
                Target::Commanded => tau,
                Target::LowGainCompensated => {
                    let k_high = gains.stiffness(Controller::High, j);
                    // D_high q̇ from the law itself: τ_cmd = K (q_d − q) − D q̇ + τ_ff.
                    let damping_high = k_high * (qd[j] - q[j]) + ff[j] - tau;
                    tau + scale * damping_high
                }
            };
            if !v.is_finite() {
                return Err(TargetError::NonFinite(k));
            }
            row.push(v);
        }
        out.times.push(run.time[k]);
        out.torques.push(row);
    }
    if out.times.len() < 10 {
        return Err(TargetError::TooShort(out.times.len()));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A synthetic C_high run of one joint with known inertia m: row k + 1 carries the law's torque at
    /// row k's inputs, τ = K_high (q_d − q) − D_high q̇. The compensated target must be τ + D_low q̇.
    #[test]
    fn compensation_recovers_the_low_gain_damping_torque() {
        let gains = Gains::default();
        let (k_high, zeta, m): (f64, f64, f64) = (1000.0, gains.damping, 2.0);
        let d_high = 2.0 * zeta * (k_high * m).sqrt();
        let d_low = 2.0 * zeta * (k_high / gains.low_ratio * m).sqrt();
        let velocity = |k: usize| 0.1 + 0.01 * k as f64;
        let mut run = RunSamples { dof: 1, ..RunSamples::default() };
        let mut law = 0.0;
        for k in 0..50usize {
            let (q, qd) = (0.001 * k as f64, 0.001 * k as f64 + 1e-3 * (k % 3) as f64);
            run.seq.push(k as u64 + 7);
            run.time.push(k as f64 * 1e-3);
            run.q_desired.push(qd);
            run.q.push(q);
            run.tau_ff.push(0.0);
            run.tracking_error.push(0.0);
            run.tau_commanded.push(law);
            law = k_high * (qd - q) - d_high * velocity(k);
        }
        let lit = feedforward_target(&run, &gains, Target::Commanded).unwrap();
        let comp = feedforward_target(&run, &gains, Target::LowGainCompensated).unwrap();
        assert_eq!(lit.times.len(), 49);
        for k in 0..49 {
            assert_eq!(lit.torques[k][0], run.tau_commanded[k + 1]);
            let expected = lit.torques[k][0] + d_low * velocity(k);
            assert!(
                (comp.torques[k][0] - expected).abs() < 1e-9,
                "row {k}: {} vs {expected}",
                comp.torques[k][0]
            );
        }
    }

    #[test]
    fn skips_non_consecutive_states_and_refuses_short_or_ragged_runs() {
        let mut run = RunSamples { dof: 1, ..RunSamples::default() };
        for k in 0..30u64 {
            run.seq.push(if k < 15 { k } else { k + 1 });
            run.time.push(k as f64 * 1e-3);
            run.q_desired.push(0.0);
            run.q.push(0.0);
            run.tau_commanded.push(1.0);
            run.tau_ff.push(0.0);
            run.tracking_error.push(0.0);
        }
        assert_eq!(feedforward_target(&run, &Gains::default(), Target::Commanded).unwrap().times.len(), 28);
        run.q.pop();
        assert!(matches!(
            feedforward_target(&run, &Gains::default(), Target::Commanded),
            Err(TargetError::Ragged(_))
        ));
        let short = RunSamples {
            dof: 1,
            seq: vec![0, 1],
            time: vec![0.0, 1e-3],
            q_desired: vec![0.0; 2],
            q: vec![0.0; 2],
            tau_commanded: vec![0.0; 2],
            tau_ff: vec![0.0; 2],
            tracking_error: vec![0.0; 2],
        };
        assert_eq!(
            feedforward_target(&short, &Gains::default(), Target::Commanded),
            Err(TargetError::TooShort(1))
        );
    }
}
