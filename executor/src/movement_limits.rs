//! Whether a movement can be run at all: its desired trajectory at κ, stepped exactly as the run will step
//! it (one control period at a time), must stay within the robot's joint limits — positions, velocities and,
//! with C_low + τ_ff, the feed-forward torque against the effort limit. Checked before the robot is claimed,
//! so a movement the robot cannot follow (a synthesized path that cuts a corner past a limit, a torque DMP
//! that overshoots) is refused with the first violation instead of being run until the robot's own limit
//! flags abort it.

use primitives::Cmp;
use protocol::msg::executor::Controller;
use protocol::msg::robot::JointLimits;

use crate::reference::Reference;

/// The first point where the movement leaves a limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("at t = {time:.3} s joint {joint}'s {what} {value:.4} {unit} is outside {bound}")]
pub struct LimitViolation {
    pub time: f64,
    pub joint: usize,
    pub what: &'static str,
    pub value: f64,
    pub unit: &'static str,
    pub bound: String,
}

/// Why the movement cannot be checked or run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LimitsError {
    #[error(transparent)]
    Violation(#[from] LimitViolation),
    #[error("the robot gives {limits} joint limits for {dof} joints")]
    Count { limits: usize, dof: usize },
    #[error("the movement does not roll out: {0}")]
    Reference(String),
    #[error("the control period {0} s is not a positive number")]
    Period(f64),
}

/// Steps `cmp` at κ for `controller` every `period` seconds from its start to its end and checks every
/// desired position against [lower, upper], every desired velocity against ±velocity and, when the
/// controller feeds forward, every τ_ff against ±effort. A limit that is not a positive finite number (a
/// robot that does not say) is not checked.
pub fn check(
    cmp: &Cmp,
    kappa: f64,
    controller: Controller,
    limits: &[JointLimits],
    period: f64,
) -> Result<(), LimitsError> {
    if limits.len() != cmp.dof() {
        return Err(LimitsError::Count { limits: limits.len(), dof: cmp.dof() });
    }
    if !(period.is_finite() && period > 0.0) {
        return Err(LimitsError::Period(period));
    }
    let mut reference = Reference::for_controller(cmp, kappa, controller)
        .map_err(|e| LimitsError::Reference(e.to_string()))?;
    let duration = reference.duration();
    let known = |v: f64| v.is_finite() && v > 0.0;
    loop {
        let t = reference.time();
        for (j, l) in limits.iter().enumerate() {
            let (q, qd, tau) =
                (reference.q_desired()[j], reference.qd_desired()[j], reference.feedforward_torque()[j]);
            let violation = |what, value, unit, bound: String| LimitViolation {
                time: t,
                joint: j,
                what,
                value,
                unit,
                bound,
            };
            if !(q.is_finite() && qd.is_finite() && tau.is_finite()) {
                return Err(violation("desired state", f64::NAN, "", "the finite numbers".into()).into());
            }
            if !(l.lower..=l.upper).contains(&q) {
                return Err(violation(
                    "desired position",
                    q,
                    "rad",
                    format!("[{}, {}] rad", l.lower, l.upper),
                )
                .into());
            }
            if known(l.velocity) && qd.abs() > l.velocity {
                return Err(
                    violation("desired velocity", qd, "rad/s", format!("±{} rad/s", l.velocity)).into()
                );
            }
            if controller.uses_feedforward() && known(l.effort) && tau.abs() > l.effort {
                return Err(violation("feed-forward torque", tau, "N·m", format!("±{} N·m", l.effort)).into());
            }
        }
        if t >= duration {
            return Ok(());
        }
        reference
            .advance(period.min(duration - t).max(1e-12))
            .map_err(|e| LimitsError::Reference(e.to_string()))?;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use primitives::{DmpConfig, Regression};

    /// One joint from 0 to 1 rad in 1 s (minimum jerk), with a constant 10 N·m torque learned at κ = 1.
    fn cmp() -> Cmp {
        let times: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let q: Vec<Vec<f64>> =
            times.iter().map(|&t| vec![t.powi(3) * (10.0 - 15.0 * t + 6.0 * t * t)]).collect();
        let (mut c, _) = Cmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap();
        let tau: Vec<Vec<f64>> = times.iter().map(|_| vec![10.0]).collect();
        c.fit_torque(1.0, &times, &tau, &DmpConfig::default(), Regression::default()).unwrap();
        c
    }

    fn limits(lower: f64, upper: f64, velocity: f64, effort: f64) -> Vec<JointLimits> {
        vec![JointLimits { lower, upper, velocity, effort }]
    }

    #[test]
    fn a_movement_inside_its_limits_passes_and_the_first_violation_is_named() {
        let c = cmp();
        let ff = Controller::LowWithFeedForward;
        check(&c, 1.0, ff, &limits(-1.0, 1.5, 3.0, 50.0), 1e-3).unwrap();
        // The path reaches 1 rad: an upper limit of 0.8 rad is crossed part-way.
        let e = check(&c, 1.0, ff, &limits(-1.0, 0.8, 3.0, 50.0), 1e-3).unwrap_err();
        let LimitsError::Violation(v) = &e else { panic!("{e}") };
        assert_eq!((v.joint, v.what), (0, "desired position"));
        assert!(v.value > 0.8 && v.value < 0.81 && v.time > 0.4 && v.time < 0.7, "{e}");
        // The minimum-jerk peak speed is 1.875 rad/s: a 1.5 rad/s limit is exceeded, at 2 (κ = 2: half)
        // it is not.
        let e = check(&c, 1.0, Controller::High, &limits(-1.0, 1.5, 1.5, 50.0), 1e-3).unwrap_err();
        assert!(e.to_string().contains("desired velocity"), "{e}");
        // The 10 N·m torque only counts when it is fed forward.
        let e = check(&c, 1.0, ff, &limits(-1.0, 1.5, 3.0, 5.0), 1e-3).unwrap_err();
        assert!(e.to_string().contains("feed-forward torque"), "{e}");
        check(&c, 1.0, Controller::Low, &limits(-1.0, 1.5, 3.0, 5.0), 1e-3).unwrap();
        // Unknown limits are not checked; a wrong count or an unlearned κ is an error, not a pass.
        check(&c, 1.0, ff, &limits(-1.0, 1.5, 0.0, f64::NAN), 1e-3).unwrap();
        assert!(matches!(check(&c, 1.0, ff, &[], 1e-3), Err(LimitsError::Count { .. })));
        assert!(matches!(
            check(&c, 2.0, ff, &limits(-1.0, 1.5, 3.0, 50.0), 1e-3),
            Err(LimitsError::Reference(_))
        ));
    }
}
