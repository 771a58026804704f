//! What a robot refuses on its own, whoever commands it: commands from anyone but the lease holder
//! ([`super::lease`]), setpoints that jump or move faster than the limits ([`super::check_motion`]), and
//! a lease holder gone silent (the lease watchdog, a wall-time bound that works in both clocks). The
//! robot's node owns one [`CommandGuard`] beside its robot and asks it before applying a command or a
//! mode request; the robot's own value checks ([`super::check_command`]) run inside it, so that every
//! robot judges a command the same way and in the same order:
//!
//! 1. decodable (the node), 2. from the lease holder (or, unleased, naming no lease), 3. the seq against
//!    the clock (the node), 4. the values against the limits and the mode, 5. the setpoint's jump and
//!    velocity against the setpoint in effect.
//!
//! A command refused at 2 never takes effect, not even as a lockstep step; one refused at 4 or 5 comes
//! from the commanding client, so in lockstep it still answers its state (the arm runs on with the
//! command in effect and the client stays in step).

use std::time::{Duration, Instant};

use crate::msg::robot::{
    CommandKind, GuardSettings, JointLimits, ModeRequest, ModeStatus, RobotCommand, RobotMode,
};
use crate::msg::ErrorReply;

use super::command_check::{check_command, check_motion, CommandError, MotionLimits};
use super::lease::Lease;

/// How a robot guards itself.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuardOptions {
    pub motion: MotionLimits,
    /// Wall time without a command from the lease holder after which the robot holds and frees the lease.
    pub lease_watchdog: Duration,
}

impl GuardOptions {
    /// The lease watchdog's default: 1 s. A lockstep executor answers a state in well under a
    /// millisecond and waits at most the robot's republish interval (50 ms) for a fresh state after it
    /// took the lease, so 1 s is ≥ 20 times its longest legitimate silence, and short enough that an arm
    /// whose client died holds within a second.
    pub const LEASE_WATCHDOG: Duration = Duration::from_secs(1);

    pub fn validate(&self) -> Result<(), String> {
        self.motion.validate()?;
        if self.lease_watchdog.is_zero() {
            return Err("the lease watchdog must be longer than 0".into());
        }
        Ok(())
    }
}

impl Default for GuardOptions {
    fn default() -> Self {
        Self { motion: MotionLimits::default(), lease_watchdog: Self::LEASE_WATCHDOG }
    }
}

/// The guard's flags, shared by every robot's binary (plant-sim, fri-bridge).
#[derive(clap::Args, Clone, Debug)]
pub struct GuardArgs {
    /// Refuse a commanded setpoint q_d that moves a joint more than this from the setpoint in effect
    /// (or from the measured q when impedance is entered) [rad]. Default: the fastest LWR 4+ joint
    /// (3.56 rad/s) streamed at 1 kHz moves 3.6 mrad a period, 71 mrad over the 20 ms real-time
    /// watchdog; 0.1 rad is that with margin.
    #[arg(long, default_value_t = MotionLimits::MAX_JUMP, value_name = "RAD")]
    pub max_setpoint_jump: f64,
    /// Refuse a setpoint whose velocity (its change over the periods between the states two commands
    /// answer) passes this fraction of the joint's velocity limit (the URDF's, the LWR 4+ datasheet's).
    #[arg(long, default_value_t = MotionLimits::VELOCITY_SCALE, value_name = "FRACTION")]
    pub setpoint_velocity_scale: f64,
    /// Hold the arm and free the commanding lease after this long (wall time) without a command from
    /// the lease holder [ms]: lockstep's watchdog (its clock waits for commands), and in real time the
    /// backstop for a holder that took the lease but never streamed.
    #[arg(long, default_value_t = GuardOptions::LEASE_WATCHDOG.as_secs_f64() * 1e3, value_name = "MS")]
    pub lease_watchdog_ms: f64,
}

impl GuardArgs {
    /// The options these flags give, checked.
    pub fn to_options(&self) -> Result<GuardOptions, String> {
        let ms = self.lease_watchdog_ms;
        if !(ms.is_finite() && ms > 0.0 && ms <= 3.6e6) {
            return Err(format!(
                "--lease-watchdog-ms must be a number of milliseconds in (0, 3600000], got {ms}"
            ));
        }
        let options = GuardOptions {
            motion: MotionLimits {
                max_jump: self.max_setpoint_jump,
                velocity_scale: self.setpoint_velocity_scale,
            },
            lease_watchdog: Duration::from_secs_f64(ms / 1e3),
        };
        options.validate().map_err(|e| format!("--max-setpoint-jump / --setpoint-velocity-scale: {e}"))?;
        Ok(options)
    }
}

/// The lease, the setpoint bookkeeping and the counters of refusals. Allocation-free on the path of an
/// accepted command.
#[derive(Debug)]
pub struct CommandGuard {
    pub lease: Lease,
    options: GuardOptions,
    /// The state seq the setpoint in effect answered, or at which it was latched (impedance entered).
    setpoint_seq: u64,
    /// Commands refused for not carrying the lease in force.
    pub rejected_lease: u32,
    /// Setpoints refused for their jump or velocity.
    pub rejected_motion: u32,
}

impl CommandGuard {
    pub fn new(options: GuardOptions) -> Self {
        Self { lease: Lease::new(), options, setpoint_seq: 0, rejected_lease: 0, rejected_motion: 0 }
    }

    pub fn options(&self) -> &GuardOptions {
        &self.options
    }

    /// Step 2: the sender. A refusal is counted here (the node counts it as rejected too).
    pub fn admit_sender(&mut self, cmd: &RobotCommand, now: Instant) -> Result<(), CommandError> {
        let r = self.lease.check_command(cmd.lease, now);
        if r.is_err() {
            self.rejected_lease = self.rejected_lease.saturating_add(1);
        }
        r
    }

    /// Steps 4 and 5 for a robot in `mode` whose setpoint in effect is `setpoint` (one per joint), with
    /// `limits`, `max_stiffness` [N·m/rad] and control `period` [s]. A motion refusal is counted here.
    pub fn check(
        &mut self,
        cmd: &RobotCommand,
        mode: RobotMode,
        setpoint: &[f64],
        limits: &[JointLimits],
        max_stiffness: f64,
        period: f64,
    ) -> Result<(), CommandError> {
        check_command(cmd, mode, limits, max_stiffness)?;
        if cmd.kind == CommandKind::Impedance {
            let periods = cmd.seq.saturating_sub(self.setpoint_seq);
            let r = check_motion(&cmd.q_desired, setpoint, periods, period, limits, &self.options.motion);
            if r.is_err() {
                self.rejected_motion = self.rejected_motion.saturating_add(1);
            }
            r?;
        }
        Ok(())
    }

    /// The robot installed `cmd` (it passed [`CommandGuard::check`]).
    pub fn accepted(&mut self, cmd: &RobotCommand) {
        if cmd.kind == CommandKind::Impedance {
            self.setpoint_seq = cmd.seq;
        }
    }

    /// Whether a mode request may be applied (the lease's rules).
    pub fn admit_mode(&mut self, req: &ModeRequest, now: Instant) -> Result<(), ErrorReply> {
        self.lease.admit(req, now)
    }

    /// After the robot applied an admitted mode request and is in `mode` at state `seq`: the lease is
    /// granted, kept or freed, and a new setpoint latched. Returns the lease id for the reply.
    pub fn mode_applied(
        &mut self,
        req: &ModeRequest,
        mode: RobotMode,
        seq: u64,
        now: Instant,
    ) -> Option<u64> {
        if req.mode.is_some() || req.reset.is_some() {
            self.setpoint_seq = seq;
        }
        self.lease.settle(req, mode, now)
    }

    /// The robot changed mode on its own (a watchdog, a lost link) and is in `mode` at state `seq`.
    pub fn follow(&mut self, mode: RobotMode, seq: u64) {
        self.setpoint_seq = seq;
        self.lease.follow(mode);
    }

    /// The lease holder has been silent for longer than the lease watchdog.
    pub fn watchdog_due(&self, now: Instant) -> bool {
        self.lease.silent(now, self.options.lease_watchdog)
    }

    /// The guard's part of a status reply; `lease` is the id to show (the requester's own, else none).
    pub fn annotate(&self, status: &mut ModeStatus, lease: Option<u64>) {
        self.lease.annotate(status, lease);
        status.commands_rejected_lease = self.rejected_lease;
        status.commands_rejected_motion = self.rejected_motion;
        status.guard = Some(GuardSettings {
            max_setpoint_jump: self.options.motion.max_jump,
            setpoint_velocity_scale: self.options.motion.velocity_scale,
            lease_watchdog_timeout: self.options.lease_watchdog.as_secs_f64(),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Vec<JointLimits> {
        vec![JointLimits { lower: -2.0, upper: 2.0, velocity: 2.0, effort: 100.0 }; 2]
    }

    fn imp(seq: u64, lease: u64, q: [f64; 2]) -> RobotCommand {
        RobotCommand { lease, ..RobotCommand::impedance(seq, &q, &[500.0; 2], &[0.7; 2], &[0.0; 2]) }
    }

    #[test]
    fn a_leased_robot_judges_sender_values_and_motion_in_turn() {
        let t0 = Instant::now();
        let mut g = CommandGuard::new(GuardOptions::default());
        let take = ModeRequest { owner: Some("exec".into()), ..ModeRequest::mode(RobotMode::Impedance) };
        g.admit_mode(&take, t0).unwrap();
        let id = g.mode_applied(&take, RobotMode::Impedance, 10, t0).unwrap();
        let (l, sp) = (limits(), [0.0, 0.0]);
        // Anyone else is refused first, whatever the command.
        let e = g.admit_sender(&imp(10, 0, [0.0, 0.0]), t0).unwrap_err();
        assert!(e.is_foreign());
        assert_eq!(g.rejected_lease, 1);
        // The holder's command: 2 mrad in the period after the latch passes, 3 mrad does not.
        let ok = imp(10, id, [0.002, 0.0]);
        g.admit_sender(&ok, t0).unwrap();
        assert_eq!(g.check(&ok, RobotMode::Impedance, &sp, &l, 1000.0, 1e-3), Ok(()));
        g.accepted(&ok);
        let fast = imp(11, id, [0.002 + 0.003, 0.0]);
        assert!(g
            .check(&fast, RobotMode::Impedance, &[0.002, 0.0], &l, 1000.0, 1e-3)
            .unwrap_err()
            .is_motion());
        assert_eq!(g.rejected_motion, 1);
        // Two periods later the same step is within the limit.
        let later = imp(12, id, [0.002 + 0.003, 0.0]);
        assert_eq!(g.check(&later, RobotMode::Impedance, &[0.002, 0.0], &l, 1000.0, 1e-3), Ok(()));
        // Value checks come before motion (a NaN is not a jump).
        let nan = imp(12, id, [f64::NAN, 0.0]);
        assert!(matches!(
            g.check(&nan, RobotMode::Impedance, &sp, &l, 1000.0, 1e-3),
            Err(CommandError::NotFinite { .. })
        ));
        let mut s = ModeStatus::default();
        g.annotate(&mut s, None);
        assert_eq!((s.lease_owner.as_deref(), s.lease, s.commands_rejected_lease), (Some("exec"), None, 1));
        assert_eq!(s.guard.unwrap().max_setpoint_jump, MotionLimits::MAX_JUMP);
    }

    #[test]
    fn the_lease_watchdog_fires_after_silence_and_following_hold_frees_the_lease() {
        let t0 = Instant::now();
        let opts = GuardOptions { lease_watchdog: Duration::from_millis(500), ..GuardOptions::default() };
        let mut g = CommandGuard::new(opts);
        let take = ModeRequest { owner: Some("exec".into()), ..ModeRequest::mode(RobotMode::Torque) };
        g.admit_mode(&take, t0).unwrap();
        let id = g.mode_applied(&take, RobotMode::Torque, 0, t0).unwrap();
        assert!(!g.watchdog_due(t0 + Duration::from_millis(400)));
        g.admit_sender(
            &RobotCommand { lease: id, ..RobotCommand::torque(0, &[0.0; 2]) },
            t0 + Duration::from_millis(400),
        )
        .unwrap();
        assert!(!g.watchdog_due(t0 + Duration::from_millis(800)));
        assert!(g.watchdog_due(t0 + Duration::from_millis(901)));
        g.follow(RobotMode::Hold, 5);
        assert!(g.lease.holder().is_none());
        assert!(!g.watchdog_due(t0 + Duration::from_secs(10)));
        let next = ModeRequest { owner: Some("next".into()), ..ModeRequest::mode(RobotMode::Impedance) };
        g.admit_mode(&next, t0).unwrap();
        assert!(g.mode_applied(&next, RobotMode::Impedance, 5, t0).is_some(), "a new owner takes it");
    }
}
