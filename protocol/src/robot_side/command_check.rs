//! What a robot accepts on its command key, checked the same way by every robot implementation (the
//! simulated plant and a robot bridge): one entry per joint, finite, inside the joint limits, the stiffness
//! inside the robot's range, the normalised damping in [0, 1], the torque within the effort limits, and a
//! command kind that matches the robot's mode ([`check_command`]); a setpoint that neither jumps nor moves
//! faster than the limits allow ([`check_motion`]); and a sender holding the lease (`super::lease`). A
//! refused command leaves the one in effect unchanged.

use crate::msg::robot::{CommandKind, JointLimits, RobotCommand, RobotMode};

/// A command, disturbance or reset a robot refused. Every message says what was wrong, with the offending
/// value, and what would be right.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CommandError {
    #[error("`{field}` has {len} entries; expected {expected} (one per joint)")]
    Length { field: &'static str, len: usize, expected: usize },
    #[error("`{field}` must be empty in a {kind} command (it has {len} entries)")]
    NotEmpty { field: &'static str, kind: &'static str, len: usize },
    #[error("`{field}`[{joint}] is {value}; expected a finite number")]
    NotFinite { field: &'static str, joint: usize, value: f64 },
    #[error("`{field}`[{joint}] = {value} is outside [{min}, {max}]{unit}")]
    OutOfRange { field: &'static str, joint: usize, value: f64, min: f64, max: f64, unit: &'static str },
    #[error("`{field}` = {value}: {expected}")]
    BadValue { field: &'static str, value: f64, expected: &'static str },
    #[error(
        "{} command while the robot is in {} mode; {} (switch modes on the mode key)",
        kind_name(*kind),
        mode.as_str(),
        mode_hint(*kind)
    )]
    WrongMode { kind: CommandKind, mode: RobotMode },
    #[error(
        "command carrying lease {lease:#x} refused: the robot is leased to `{owner}`, and only its commands act \
         (take the lease through the mode key once it is free)"
    )]
    NotLeaseHolder { lease: u64, owner: String },
    #[error(
        "command carrying lease {lease:#x} refused: that lease is no longer held (it was released, or freed \
         by the watchdog); take a new one through the mode key"
    )]
    LeaseNotHeld { lease: u64 },
    #[error(
        "`q_desired`[{joint}] = {to} jumps {:.4} rad from the setpoint in effect {from}; at most {bound} rad \
         per command (setpoint jump limit)",
        (to - from).abs()
    )]
    Jump { joint: usize, from: f64, to: f64, bound: f64 },
    #[error(
        "`q_desired`[{joint}] moves at {velocity:.3} rad/s over {periods} period(s); at most {limit:.3} rad/s \
         (setpoint velocity limit)"
    )]
    Velocity { joint: usize, velocity: f64, limit: f64, periods: u64 },
}

impl CommandError {
    /// Whether the sender is not the robot's commanding client (the command must not even step the
    /// lockstep clock).
    pub fn is_foreign(&self) -> bool {
        matches!(self, Self::NotLeaseHolder { .. } | Self::LeaseNotHeld { .. })
    }
    /// Whether the setpoint was refused for its jump or velocity.
    pub fn is_motion(&self) -> bool {
        matches!(self, Self::Jump { .. } | Self::Velocity { .. })
    }
}

/// How far and how fast a setpoint may move from one accepted command to the next.
///
/// The defaults follow from the LWR 4+'s joint velocity limits (the datasheet's, in the URDF:
/// 110°/s on joints 0-1, 128°/s on 2-3, 204°/s on 4, 184°/s on 5-6; the fastest 3.56 rad/s) and FRI's
/// 1 kHz: a legitimate movement at those limits moves its setpoint at most 3.6 mrad per period, and in
/// real time a client that misses periods up to the 20 ms watchdog moves it at most 20 × 3.6 = 71 mrad
/// between two commands it gets through. The jump bound is that with margin: 0.1 rad (5.7°). The
/// velocity bound is the limits themselves (scale 1): the executor refuses a movement whose desired
/// velocity passes them before it runs (`executor::movement_limits`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MotionLimits {
    /// Largest |Δq_d| per joint from one accepted setpoint (or the measured q when impedance is entered)
    /// to the next command's [rad].
    pub max_jump: f64,
    /// |Δq_d| / (periods × period) must stay within this fraction of each joint's velocity limit.
    pub velocity_scale: f64,
}

impl MotionLimits {
    pub const MAX_JUMP: f64 = 0.1;
    pub const VELOCITY_SCALE: f64 = 1.0;

    /// Both bounds positive and finite.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in
            [("setpoint jump bound", self.max_jump), ("setpoint velocity scale", self.velocity_scale)]
        {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("the {name} must be a positive number, got {v}"));
            }
        }
        Ok(())
    }
}

impl Default for MotionLimits {
    fn default() -> Self {
        Self { max_jump: Self::MAX_JUMP, velocity_scale: Self::VELOCITY_SCALE }
    }
}

/// Whether the setpoint `q_desired` may follow `previous` (the setpoint in effect: the last accepted
/// one, or the configuration latched when impedance was entered) `periods` control periods of `period`
/// seconds later (the states the two answer; at least 1). Joint velocity limits that are not positive
/// (a robot that does not say) bound nothing. Allocation-free.
pub fn check_motion(
    q_desired: &[f64],
    previous: &[f64],
    periods: u64,
    period: f64,
    limits: &[JointLimits],
    motion: &MotionLimits,
) -> Result<(), CommandError> {
    let periods = periods.max(1);
    let dt = periods as f64 * period;
    for (j, ((to, from), l)) in q_desired.iter().zip(previous).zip(limits).enumerate() {
        let step = (to - from).abs();
        if step > motion.max_jump {
            return Err(CommandError::Jump { joint: j, from: *from, to: *to, bound: motion.max_jump });
        }
        let limit = l.velocity * motion.velocity_scale;
        // A relative tolerance of 1e-9: a movement planned exactly at the limit is not refused for rounding.
        if l.velocity > 0.0 && dt > 0.0 && step / dt > limit * (1.0 + 1e-9) {
            return Err(CommandError::Velocity { joint: j, velocity: step / dt, limit, periods });
        }
    }
    Ok(())
}

fn kind_name(kind: CommandKind) -> &'static str {
    match kind {
        CommandKind::Impedance => "an impedance",
        CommandKind::Torque => "a torque",
        CommandKind::Step => "a step",
    }
}

fn mode_hint(kind: CommandKind) -> &'static str {
    match kind {
        CommandKind::Impedance => "impedance commands need impedance mode",
        CommandKind::Torque => "torque commands need torque mode",
        CommandKind::Step => "step commands are accepted in every mode",
    }
}

/// `v` has one entry per joint.
pub fn check_length(field: &'static str, v: &[f64], dof: usize) -> Result<(), CommandError> {
    if v.len() == dof {
        Ok(())
    } else {
        Err(CommandError::Length { field, len: v.len(), expected: dof })
    }
}

/// `value` is finite.
pub fn check_finite(field: &'static str, joint: usize, value: f64) -> Result<(), CommandError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(CommandError::NotFinite { field, joint, value })
    }
}

/// `value` is finite and in `[min, max]`.
pub fn check_range(
    field: &'static str,
    joint: usize,
    value: f64,
    min: f64,
    max: f64,
    unit: &'static str,
) -> Result<(), CommandError> {
    check_finite(field, joint, value)?;
    if value >= min && value <= max {
        Ok(())
    } else {
        Err(CommandError::OutOfRange { field, joint, value, min, max, unit })
    }
}

/// Whether a robot in `mode` with `limits` (one per joint) and `max_stiffness` [N·m/rad] accepts `cmd`.
/// [`CommandKind::Step`] is accepted in every mode. Does not look at `seq` (the clock does).
pub fn check_command(
    cmd: &RobotCommand,
    mode: RobotMode,
    limits: &[JointLimits],
    max_stiffness: f64,
) -> Result<(), CommandError> {
    let n = limits.len();
    match cmd.kind {
        CommandKind::Step => Ok(()),
        CommandKind::Impedance => {
            if mode != RobotMode::Impedance {
                return Err(CommandError::WrongMode { kind: cmd.kind, mode });
            }
            check_length("q_desired", &cmd.q_desired, n)?;
            check_length("stiffness", &cmd.stiffness, n)?;
            check_length("damping", &cmd.damping, n)?;
            check_length("tau_ff", &cmd.tau_ff, n)?;
            for (j, l) in limits.iter().enumerate() {
                check_range("q_desired", j, cmd.q_desired[j], l.lower, l.upper, " rad (position limits)")?;
                check_range("stiffness", j, cmd.stiffness[j], 0.0, max_stiffness, " N·m/rad")?;
                check_range("damping", j, cmd.damping[j], 0.0, 1.0, " (normalised damping)")?;
                check_range("tau_ff", j, cmd.tau_ff[j], -l.effort, l.effort, " N·m (effort limit)")?;
            }
            Ok(())
        }
        CommandKind::Torque => {
            if mode != RobotMode::Torque {
                return Err(CommandError::WrongMode { kind: cmd.kind, mode });
            }
            check_length("tau_ff", &cmd.tau_ff, n)?;
            for (field, v) in
                [("q_desired", &cmd.q_desired), ("stiffness", &cmd.stiffness), ("damping", &cmd.damping)]
            {
                if !v.is_empty() {
                    return Err(CommandError::NotEmpty { field, kind: "torque", len: v.len() });
                }
            }
            for (j, l) in limits.iter().enumerate() {
                check_range("tau_ff", j, cmd.tau_ff[j], -l.effort, l.effort, " N·m (effort limit)")?;
            }
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setpoints_that_jump_or_move_too_fast_are_refused() {
        let l = limits(3); // 2 rad/s
        let m = MotionLimits { max_jump: 0.1, velocity_scale: 1.0 };
        let prev = [0.0, 0.5, -0.5];
        // At the limit: 2 mrad in one 1 ms period passes; just over it does not.
        assert_eq!(check_motion(&[0.002, 0.5, -0.5], &prev, 1, 1e-3, &l, &m), Ok(()));
        let e = check_motion(&[0.0, 0.5021, -0.5], &prev, 1, 1e-3, &l, &m).unwrap_err();
        assert!(matches!(e, CommandError::Velocity { joint: 1, periods: 1, .. }), "{e}");
        assert!(e.is_motion() && !e.is_foreign());
        // Over 20 periods the same step is slow enough.
        assert_eq!(check_motion(&[0.0, 0.5021, -0.5], &prev, 20, 1e-3, &l, &m), Ok(()));
        // However slow, a jump beyond the bound is refused.
        let e = check_motion(&[0.0, 0.5, -0.65], &prev, 1_000_000, 1e-3, &l, &m).unwrap_err();
        assert!(matches!(e, CommandError::Jump { joint: 2, .. }), "{e}");
        assert!(e.to_string().contains("jumps 0.1500 rad"), "{e}");
        // Zero periods (two commands answering one state) count as one.
        assert!(check_motion(&[0.003, 0.5, -0.5], &prev, 0, 1e-3, &l, &m).is_err());
        // A robot without velocity limits bounds only the jump.
        let free = vec![JointLimits { velocity: 0.0, ..l[0].clone() }; 3];
        assert_eq!(check_motion(&[0.05, 0.5, -0.5], &prev, 1, 1e-3, &free, &m), Ok(()));
        assert!(MotionLimits { max_jump: 0.0, velocity_scale: 1.0 }.validate().is_err());
        assert!(MotionLimits::default().validate().is_ok());
    }

    fn limits(n: usize) -> Vec<JointLimits> {
        vec![JointLimits { lower: -2.0, upper: 2.0, velocity: 2.0, effort: 100.0 }; n]
    }

    #[test]
    fn a_good_command_passes_and_each_bad_field_is_named() {
        let l = limits(3);
        let good = RobotCommand::impedance(0, &[0.1; 3], &[1000.0; 3], &[0.7; 3], &[1.0; 3]);
        assert_eq!(check_command(&good, RobotMode::Impedance, &l, 5000.0), Ok(()));
        let mut c = good.clone();
        c.q_desired.push(0.0);
        assert!(matches!(
            check_command(&c, RobotMode::Impedance, &l, 5000.0),
            Err(CommandError::Length { field: "q_desired", len: 4, expected: 3 })
        ));
        let mut c = good.clone();
        c.stiffness[1] = 6000.0;
        let e = check_command(&c, RobotMode::Impedance, &l, 5000.0).unwrap_err();
        assert!(e.to_string().contains("`stiffness`[1] = 6000"), "{e}");
        let mut c = good.clone();
        c.tau_ff[2] = f64::NAN;
        assert!(matches!(
            check_command(&c, RobotMode::Impedance, &l, 5000.0),
            Err(CommandError::NotFinite { field: "tau_ff", joint: 2, .. })
        ));
        assert!(matches!(
            check_command(&good, RobotMode::Hold, &l, 5000.0),
            Err(CommandError::WrongMode { .. })
        ));
        assert_eq!(check_command(&RobotCommand::step(0), RobotMode::Hold, &l, 5000.0), Ok(()));
        let mut t = RobotCommand::torque(0, &[1.0; 3]);
        assert_eq!(check_command(&t, RobotMode::Torque, &l, 5000.0), Ok(()));
        t.stiffness = vec![0.0; 3];
        assert!(matches!(
            check_command(&t, RobotMode::Torque, &l, 5000.0),
            Err(CommandError::NotEmpty { field: "stiffness", .. })
        ));
    }
}
