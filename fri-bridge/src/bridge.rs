//! The robot side of the bridge, without I/O: what reach's robot keys say (mode, state, commands, mode
//! requests) in terms of FRI's joint-impedance mode, one measured-data packet and one command packet at a
//! time. The node (`crate::node`) feeds it packets and zenoh events and sends what it writes.
//!
//! | reach                 | FRI command packet (joint impedance, in the KRC's command state)          |
//! |-----------------------|----------------------------------------------------------------------------|
//! | impedance (q_d, K, ζ, τ_ff) | `jntPos` q_d, `jntStiffness` K, `jntDamping` ζ, `addJntTrq` τ_ff      |
//! | torque (τ)            | stiffness 0, damping 0, `addJntTrq` τ (the KRC still compensates gravity)  |
//! | teach                 | stiffness, damping and torque 0: the LWR's gravity compensation, guided by hand |
//! | hold                  | the configuration latched when hold began, with the hold gains              |
//!
//! What comes back: q = `msrJntPos`; q̇ = its finite difference over the packets' cycle (FRI sends no
//! velocity); q_d = `cmdJntPos + cmdJntPosFriOffset` (the setpoint in effect on the KRC);
//! τ_measured = `msrJntTrq`; τ_external = `estExtJntTrq`; τ_commanded = `msrJntTrq − gravity`, the torque
//! the joint torque loop applied beyond the KRC's gravity compensation (on the simulated KRC exactly the
//! law's torque plus the torque sensors' noise). `gravity` and `massMatrix` are the robot's own model terms
//! and go out on the `dynamics` key.
//!
//! Commands and mode requests pass the robot's guard first (`protocol::robot_side::CommandGuard`, the
//! plant's too): only the lease holder commands; setpoints that jump or move faster than the joint
//! velocity limits are refused; a silent holder is held and loses the lease. Reset is forwarded only to a
//! KRC that marks itself a simulator (`$FRI_TO_INT[SIMULATOR]`, which the lab's KRL program never sets):
//! on a real arm it is refused.
//!
//! The bridge commands only while the KRC is in FRI's command state at a quality of at least
//! `min_quality`; below it, or when the KRC drops to monitor mode, the bridge holds (reason `link`),
//! asks the KRL program to stop, and commands nothing again until a client asks for a mode.

use fri::{cmd_flags, krl, CmdData, InterfaceState, MsrData, Quality, DOF};
use protocol::msg::robot::{
    limit_flag, ClockMode, CommandKind, DampingReference, HoldReason, JointLimits, ModeRequest, ModeStatus,
    RobotCommand, RobotDynamics, RobotInfo, RobotMode, RobotState,
};
use protocol::msg::ErrorReply;
use protocol::realtime::LatencyHistogram;
use protocol::robot_side::{check_length, check_range, CommandError, CommandGuard, GuardOptions};
use std::time::Instant;

/// What the bridge is configured with.
#[derive(Clone, Debug)]
pub struct BridgeSettings {
    pub robot: String,
    /// The robot's URDF (served on `info`), its joint names and limits.
    pub urdf: String,
    pub joint_names: Vec<String>,
    pub limits: Vec<JointLimits>,
    pub clock: ClockMode,
    pub max_stiffness: f64,
    /// Hold gains: stiffness [N·m/rad] and normalised damping.
    pub hold_stiffness: f64,
    pub hold_damping: f64,
    /// The lowest FRI quality at which the bridge commands.
    pub min_quality: Quality,
    /// What the KRC's joint-impedance law damps (KUKA does not document it; `docs/plant.md`).
    pub damping_reference: DampingReference,
    /// Real time: silence of the commanding client after which the bridge holds [s].
    pub watchdog_timeout: f64,
    /// The setpoint limits and the lease watchdog.
    pub guard: GuardOptions,
}

impl BridgeSettings {
    /// The largest stiffness accepted by default [N·m/rad] (plant-sim's: stable at 1 kHz).
    pub const MAX_STIFFNESS: f64 = 5000.0;
    /// Hold stiffness [N·m/rad]: the design's C_high, a common KRL axis stiffness.
    pub const HOLD_STIFFNESS: f64 = 1000.0;
    /// Hold damping, normalised: the usual FRI setting.
    pub const HOLD_DAMPING: f64 = 0.7;
    /// The lowest quality at which FRI allows commanding (`friComm.h`).
    pub const MIN_QUALITY: Quality = Quality::Bad;
    /// Real-time watchdog [s], as plant-sim's.
    pub const WATCHDOG_TIMEOUT: f64 = 0.02;

    /// The defaults for a robot with these joints, on `clock`; KUKA does not document what its law damps,
    /// the calibrated plant damps the velocity error (`docs/plant.md`).
    pub fn new(
        robot: &str,
        urdf: String,
        joint_names: Vec<String>,
        limits: Vec<JointLimits>,
        clock: ClockMode,
    ) -> Self {
        Self {
            robot: robot.to_string(),
            urdf,
            joint_names,
            limits,
            clock,
            max_stiffness: Self::MAX_STIFFNESS,
            hold_stiffness: Self::HOLD_STIFFNESS,
            hold_damping: Self::HOLD_DAMPING,
            min_quality: Self::MIN_QUALITY,
            damping_reference: DampingReference::SetpointVelocity,
            watchdog_timeout: Self::WATCHDOG_TIMEOUT,
            guard: GuardOptions::default(),
        }
    }

    /// [`BridgeSettings::new`] for the robot a URDF describes (its joint names and limits).
    pub fn from_model(robot: &str, model: &robot_model::RobotModel, clock: ClockMode) -> Self {
        let limits = model
            .limits()
            .iter()
            .map(|l| JointLimits { lower: l.lower, upper: l.upper, velocity: l.velocity, effort: l.effort })
            .collect();
        Self::new(robot, model.urdf().to_string(), model.joint_names().to_vec(), limits, clock)
    }
}

/// Counters of the state and the mode status.
#[derive(Clone, Debug, Default)]
pub struct Counters {
    pub rejected: u32,
    pub late: u32,
    pub missed: u32,
    pub last_rejection: Option<String>,
}

/// A reset the simulated KRC was asked for: done when a packet echoes its token.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PendingReset {
    pub token: i32,
    pub q: [f32; DOF],
}

/// What a mode request asks of the node.
// The status is moved once per mode request, never on the control path: boxing it buys nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, PartialEq)]
pub enum ModeOutcome {
    /// Done: reply with this status.
    Done(ModeStatus),
    /// A reset: reply once a packet echoes the token (see [`Bridge::reset_done`]).
    Reset(i32),
}

/// The bridge's robot: mode, the FRI command in effect, the newest packet and what reach sees of it.
pub struct Bridge {
    settings: BridgeSettings,
    mode: RobotMode,
    hold_reason: HoldReason,
    /// The joint-impedance command in effect (what the packet to the KRC carries in command state).
    q_d: [f64; DOF],
    stiffness: [f64; DOF],
    damping: [f64; DOF],
    tau: [f64; DOF],
    /// The newest measured-data packet and the reach seq it got.
    msr: MsrData,
    seq: u64,
    period: f64,
    qd: [f64; DOF],
    prev: Option<(u64, [f64; DOF])>,
    /// The KRC has been in command state since the bridge started (the handshake is done).
    ready: bool,
    /// The link was lost: the next packet latches the hold (the arm may have moved meanwhile).
    relatch: bool,
    simulated: bool,
    reset: Option<PendingReset>,
    reset_tokens: i32,
    send_seq: u16,
    guard: CommandGuard,
    pub counters: Counters,
    pub latency: LatencyHistogram,
    /// Real time: the bridge's own time per answered cycle ([`ModeStatus::bridge_latency`]).
    pub own_latency: LatencyHistogram,
    pub periods_streamed: u64,
    pub periods_stale: u64,
}

impl Bridge {
    pub fn new(settings: BridgeSettings) -> Result<Self, String> {
        let n = settings.limits.len();
        if n != DOF || settings.joint_names.len() != DOF {
            return Err(format!(
                "FRI 1.x carries {DOF} joints; the URDF has {n} joints with limits and {} names",
                settings.joint_names.len()
            ));
        }
        let guard = CommandGuard::new(settings.guard);
        Ok(Self {
            settings,
            mode: RobotMode::Hold,
            hold_reason: HoldReason::None,
            q_d: [0.0; DOF],
            stiffness: [0.0; DOF],
            damping: [0.0; DOF],
            tau: [0.0; DOF],
            msr: MsrData::default(),
            seq: 0,
            period: 0.0,
            qd: [0.0; DOF],
            prev: None,
            ready: false,
            relatch: false,
            simulated: false,
            reset: None,
            reset_tokens: 0,
            send_seq: 0,
            guard,
            counters: Counters::default(),
            latency: LatencyHistogram::default(),
            own_latency: LatencyHistogram::default(),
            periods_streamed: 0,
            periods_stale: 0,
        })
    }

    pub fn settings(&self) -> &BridgeSettings {
        &self.settings
    }
    pub fn mode(&self) -> RobotMode {
        self.mode
    }
    pub fn hold_reason(&self) -> HoldReason {
        self.hold_reason
    }
    pub fn seq(&self) -> u64 {
        self.seq
    }
    /// The control period the KRC runs at [s] (0 before the first packet).
    pub fn period(&self) -> f64 {
        self.period
    }
    /// Whether the KRC has entered command mode once: the robot keys are served from then on.
    pub fn ready(&self) -> bool {
        self.ready
    }
    pub fn krc_state(&self) -> Option<InterfaceState> {
        self.msr.state()
    }
    pub fn quality(&self) -> Option<Quality> {
        self.msr.quality()
    }
    /// Whether commands from clients can take effect now: the KRC in command state at enough quality.
    pub fn commanding(&self) -> bool {
        self.krc_state() == Some(InterfaceState::Command)
            && self.quality().is_some_and(|q| q >= self.settings.min_quality)
    }

    fn measured(&self) -> [f64; DOF] {
        let mut q = [0.0; DOF];
        for (q, m) in q.iter_mut().zip(&self.msr.data.msr_jnt_pos) {
            *q = f64::from(*m);
        }
        q
    }

    /// Take a measured-data packet as state `seq` (the node numbers them: a resend keeps its seq). Updates
    /// the velocity estimate, the handshake, and holds if the link no longer allows commanding.
    pub fn on_msr(&mut self, msr: &MsrData, seq: u64) {
        self.msr = *msr;
        self.seq = seq;
        // FRI cycles are whole milliseconds (1-100 ms); the float32 field is rounded back to them.
        let t = f64::from(msr.intf.desired_msr_sample_time);
        if t.is_finite() && t > 0.0 {
            self.period = (t * 1e6).round() / 1e6;
        }
        let q = self.measured();
        match self.prev {
            Some((s, p)) if s < seq && self.period > 0.0 => {
                let dt = (seq - s) as f64 * self.period;
                for j in 0..DOF {
                    self.qd[j] = (q[j] - p[j]) / dt;
                }
                self.prev = Some((seq, q));
            }
            // A resend of the same cycle: the velocity stands (a simulator's reset, which moves the arm
            // without a cycle, zeroes it in `reset_done`).
            Some((s, _)) if s == seq => self.prev = Some((seq, q)),
            _ => {
                self.qd = [0.0; DOF];
                self.prev = Some((seq, q));
            }
        }
        self.simulated = msr.krl.int[krl::SIMULATOR] == krl::SIMULATOR_MARK;
        if std::mem::take(&mut self.relatch) && self.mode == RobotMode::Hold {
            self.latch_hold();
        }
        if self.krc_state() == Some(InterfaceState::Command) && !self.ready {
            self.ready = true;
            self.latch_hold();
        }
        if self.ready && self.mode != RobotMode::Hold && !self.commanding() {
            self.hold(HoldReason::Link);
        }
        if self.mode == RobotMode::Teach || self.mode == RobotMode::Torque {
            // Zero stiffness: the setpoint follows the arm, so that nothing jumps when stiffness returns.
            self.q_d = q;
        }
    }

    /// The KRC went silent, or restarted: hold (reason `link`); the next packet starts a new velocity
    /// estimate, and the hold latches where the arm is then, never where it was.
    pub fn on_link_lost(&mut self) {
        self.prev = None;
        self.qd = [0.0; DOF];
        if self.ready {
            self.hold(HoldReason::Link);
            self.relatch = true;
        }
    }

    /// Latch the hold at the measured configuration (after a lost link: at the next packet's).
    fn latch_hold(&mut self) {
        self.q_d = self.measured();
        self.stiffness = [self.settings.hold_stiffness; DOF];
        self.damping = [self.settings.hold_damping; DOF];
        self.tau = [0.0; DOF];
    }

    /// Enter hold with `reason` (already holding: only the reason changes); the lease is freed.
    pub fn hold(&mut self, reason: HoldReason) {
        if self.mode != RobotMode::Hold {
            self.mode = RobotMode::Hold;
            self.latch_hold();
        }
        self.hold_reason = reason;
        self.guard.follow(self.mode, self.seq);
    }

    /// Who holds the commanding lease.
    pub fn lease_owner(&self) -> Option<&str> {
        self.guard.lease.holder().map(|h| h.owner.as_str())
    }

    /// The lease holder has been silent for the lease watchdog: hold (reason watchdog), free the lease.
    /// Returns whether it fired.
    pub fn lease_watchdog(&mut self, now: Instant) -> bool {
        if !self.guard.watchdog_due(now) {
            return false;
        }
        tracing::warn!(
            "lease watchdog: no command from `{}` for {:?}; holding the arm and freeing its lease",
            self.lease_owner().unwrap_or_default(),
            self.guard.options().lease_watchdog
        );
        self.hold(HoldReason::Watchdog);
        true
    }

    fn set_mode(&mut self, mode: RobotMode) {
        if mode == RobotMode::Hold {
            self.hold(HoldReason::Requested);
            return;
        }
        if mode == self.mode {
            return;
        }
        self.mode = mode;
        self.hold_reason = HoldReason::None;
        self.q_d = self.measured();
        self.tau = [0.0; DOF];
        match mode {
            RobotMode::Impedance => {
                self.stiffness = [self.settings.hold_stiffness; DOF];
                self.damping = [self.settings.hold_damping; DOF];
            }
            _ => {
                self.stiffness = [0.0; DOF];
                self.damping = [0.0; DOF];
            }
        }
    }

    fn reject(&mut self, reason: String) {
        self.counters.rejected = self.counters.rejected.saturating_add(1);
        self.counters.last_rejection = Some(reason);
    }

    /// A command that could not be decoded (counted as rejected).
    pub fn reject_undecodable(&mut self, reason: String) {
        self.reject(reason);
    }

    /// Whether a decoded command comes from the commanding client (the lease holder, or, unleased, a
    /// client naming no lease), judged before its seq. A refusal is counted; such a command must take no
    /// effect, not even as a lockstep answer.
    pub fn admit_sender(&mut self, cmd: &RobotCommand, now: Instant) -> Result<(), CommandError> {
        let r = self.guard.admit_sender(cmd, now);
        if let Err(e) = &r {
            self.reject(e.to_string());
        }
        r
    }

    /// A command from the client (its sender admitted, its seq judged by the clock): installed if the
    /// robot accepts it (values, mode, the setpoint's jump and velocity), else counted as rejected and
    /// the one in effect stays.
    pub fn on_command(&mut self, cmd: &RobotCommand) -> Result<(), CommandError> {
        let period = if self.period > 0.0 { self.period } else { 1e-3 };
        let checked = self.guard.check(
            cmd,
            self.mode,
            &self.q_d,
            &self.settings.limits,
            self.settings.max_stiffness,
            period,
        );
        if let Err(e) = &checked {
            self.reject(e.to_string());
            return checked;
        }
        self.guard.accepted(cmd);
        match cmd.kind {
            CommandKind::Step => {}
            CommandKind::Impedance => {
                self.q_d.copy_from_slice(&cmd.q_desired);
                self.stiffness.copy_from_slice(&cmd.stiffness);
                self.damping.copy_from_slice(&cmd.damping);
                self.tau.copy_from_slice(&cmd.tau_ff);
            }
            CommandKind::Torque => self.tau.copy_from_slice(&cmd.tau_ff),
        }
        Ok(())
    }

    /// A request on the mode key.
    pub fn on_mode(&mut self, req: &ModeRequest) -> Result<ModeOutcome, ErrorReply> {
        let now = Instant::now();
        self.guard.admit_mode(req, now)?;
        if let Some(reset) = &req.reset {
            if !self.simulated {
                return Err(ErrorReply::new(
                    "unsupported",
                    "reset refused: this bridge drives a real arm (its KRC does not mark itself a simulator in \
                     $FRI_TO_INT[SIMULATOR]) and reset teleports, which only a simulation can; bring the arm \
                     to a configuration with a run (the executor's approach) or by hand in teach mode",
                ));
            }
            if reset.qd.as_ref().is_some_and(|v| v.iter().any(|x| *x != 0.0)) {
                return Err(ErrorReply::new(
                    "unsupported",
                    "a reset over FRI puts the arm at rest; give no qd",
                ));
            }
            let bad = |e: CommandError| ErrorReply::new("bad_request", format!("reset refused: {e}"));
            check_length("q", &reset.q, DOF).map_err(bad)?;
            for (j, l) in self.settings.limits.iter().enumerate() {
                check_range("q", j, reset.q[j], l.lower, l.upper, " rad (position limits)").map_err(bad)?;
            }
            self.reset_tokens = self.reset_tokens.wrapping_add(1).max(1);
            let mut q = [0.0f32; DOF];
            for (q, r) in q.iter_mut().zip(&reset.q) {
                *q = *r as f32;
            }
            self.reset = Some(PendingReset { token: self.reset_tokens, q });
            return Ok(ModeOutcome::Reset(self.reset_tokens));
        }
        if let Some(mode) = req.mode {
            if mode != RobotMode::Hold && !self.commanding() {
                return Err(ErrorReply::new(
                    "unavailable",
                    format!(
                        "the KRC cannot be commanded now: FRI {} at quality {} (commanding needs the command \
                         state at quality {} or better)",
                        self.krc_state().map_or("unknown", InterfaceState::as_str),
                        self.quality().map_or("unknown", Quality::as_str),
                        self.settings.min_quality.as_str()
                    ),
                ));
            }
            self.set_mode(mode);
        }
        let lease = self.guard.mode_applied(req, self.mode, self.seq, now);
        let mut status = self.status();
        self.guard.annotate(&mut status, lease);
        Ok(ModeOutcome::Done(status))
    }

    /// The token of the pending reset if the newest packet shows it done; the bridge then holds there.
    pub fn reset_done(&mut self) -> Option<i32> {
        let pending = self.reset?;
        if self.msr.krl.int[krl::RESET_TOKEN] != pending.token {
            return None;
        }
        self.reset = None;
        self.qd = [0.0; DOF];
        self.mode = RobotMode::Hold;
        self.hold_reason = HoldReason::Requested;
        self.latch_hold();
        self.guard.follow(self.mode, self.seq);
        Some(pending.token)
    }

    pub fn status(&self) -> ModeStatus {
        let mut status = ModeStatus {
            mode: self.mode,
            hold_reason: self.hold_reason,
            seq: self.seq,
            time: self.seq as f64 * self.period,
            commands_rejected: self.counters.rejected,
            commands_late: self.counters.late,
            commands_missed: self.counters.missed,
            last_rejection: self.counters.last_rejection.clone(),
            command_latency: self.latency.summary(),
            bridge_latency: self.own_latency.summary(),
            wake_lateness: None,
            periods_streamed: self.periods_streamed,
            periods_stale: self.periods_stale,
            ..ModeStatus::default()
        };
        self.guard.annotate(&mut status, None);
        status
    }

    /// The command packet answering the newest measured-data packet: the command in effect (in the KRC's
    /// command state), the request to the KRL program, a pending reset.
    pub fn fill_cmd(&mut self, out: &mut CmdData) {
        self.send_seq = self.send_seq.wrapping_add(1);
        out.head.send_seq = self.send_seq;
        out.head.refl_seq = self.msr.head.send_seq;
        out.krl = fri::KrlData::default();
        let link_ok = self.quality().is_some_and(|q| q >= self.settings.min_quality);
        out.krl.int[krl::REQUEST] = if link_ok { krl::REQUEST_START } else { krl::REQUEST_STOP };
        out.krl.int[krl::STRATEGY] = krl::STRATEGY_JOINT_IMPEDANCE;
        if let Some(r) = self.reset {
            out.krl.int[krl::RESET_TOKEN] = r.token;
            out.krl.real[..DOF].copy_from_slice(&r.q);
        }
        let c = &mut out.cmd;
        c.flags = cmd_flags::JOINT_IMPEDANCE;
        let q = self.measured();
        let (held, teach) = (self.mode == RobotMode::Hold, self.mode == RobotMode::Teach);
        for (j, q) in q.iter().enumerate() {
            let q_d = if self.ready { self.q_d[j] } else { *q };
            c.jnt_pos[j] = q_d as f32;
            let (k, zeta, tau) = if !self.ready || held {
                (self.settings.hold_stiffness, self.settings.hold_damping, 0.0)
            } else if teach {
                (0.0, 0.0, 0.0)
            } else {
                (self.stiffness[j], self.damping[j], self.tau[j])
            };
            c.jnt_stiffness[j] = k as f32;
            c.jnt_damping[j] = zeta as f32;
            c.add_jnt_trq[j] = tau as f32;
        }
    }

    /// What reach sees of the newest packet. Allocation-free once `out` is sized.
    pub fn state_into(&self, out: &mut RobotState) {
        let d = &self.msr.data;
        fn fill(out: &mut Vec<f64>, f: impl Fn(usize) -> f64) {
            out.clear();
            out.extend((0..DOF).map(f));
        }
        out.seq = self.seq;
        out.time = self.seq as f64 * self.period;
        out.mode = self.mode;
        out.hold_reason = self.hold_reason;
        fill(&mut out.q, |j| f64::from(d.msr_jnt_pos[j]));
        fill(&mut out.qd, |j| self.qd[j]);
        match self.mode {
            RobotMode::Impedance | RobotMode::Hold => fill(&mut out.q_desired, |j| {
                f64::from(d.cmd_jnt_pos[j]) + f64::from(d.cmd_jnt_pos_fri_offset[j])
            }),
            RobotMode::Teach | RobotMode::Torque => fill(&mut out.q_desired, |j| f64::from(d.msr_jnt_pos[j])),
        }
        fill(&mut out.tau_commanded, |j| f64::from(d.msr_jnt_trq[j]) - f64::from(d.gravity[j]));
        fill(&mut out.tau_measured, |j| f64::from(d.msr_jnt_trq[j]));
        fill(&mut out.tau_external, |j| f64::from(d.est_ext_jnt_trq[j]));
        // FRI reports no limit flags: position and torque come from what it measures; no velocity flag,
        // since q̇ is only the bridge's finite difference (one encoder count per cycle is 0.17 rad/s) and
        // the KRC's own velocity monitoring stops the arm.
        out.limit_flags.clear();
        for (j, l) in self.settings.limits.iter().enumerate() {
            let q = f64::from(d.msr_jnt_pos[j]);
            let mut flags = 0;
            if q <= l.lower || q >= l.upper {
                flags |= limit_flag::POSITION;
            }
            if f64::from(d.msr_jnt_trq[j]).abs() >= l.effort {
                flags |= limit_flag::TORQUE;
            }
            out.limit_flags.push(flags);
        }
        out.commands_rejected = self.counters.rejected;
        out.commands_late = self.counters.late;
        out.commands_missed = self.counters.missed;
    }

    /// The robot's own model terms from the newest packet.
    pub fn dynamics_into(&self, out: &mut RobotDynamics) {
        let d = &self.msr.data;
        out.seq = self.seq;
        out.gravity.clear();
        out.gravity.extend(d.gravity.iter().map(|x| f64::from(*x)));
        out.mass_matrix.clear();
        out.mass_matrix.extend(d.mass_matrix.iter().map(|x| f64::from(*x)));
    }

    /// The reply of the info queryable (valid once [`Bridge::ready`]).
    pub fn info(&self) -> RobotInfo {
        RobotInfo {
            robot: self.settings.robot.clone(),
            urdf: self.settings.urdf.clone(),
            joint_names: self.settings.joint_names.clone(),
            limits: self.settings.limits.clone(),
            period: self.period,
            clock: self.settings.clock,
            simulated: self.simulated,
            gravity_compensation: true,
            damping_reference: self.settings.damping_reference,
            max_stiffness: self.settings.max_stiffness,
            watchdog_timeout: self.settings.watchdog_timeout,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings() -> BridgeSettings {
        let limits = vec![JointLimits { lower: -2.9, upper: 2.9, velocity: 1.9, effort: 176.0 }; DOF];
        let names = (0..DOF).map(|j| format!("j{j}")).collect();
        // Commanding from ok quality up, so that `bad` is a drop below it.
        BridgeSettings {
            min_quality: Quality::Ok,
            ..BridgeSettings::new("lwr", "<robot/>".into(), names, limits, ClockMode::Lockstep)
        }
    }

    fn msr(seq: u16, state: InterfaceState, quality: Quality, q0: f32) -> MsrData {
        let mut m = MsrData::default();
        m.head.send_seq = seq;
        m.intf.state = state.as_u16();
        m.intf.quality = quality.as_u16();
        m.intf.desired_msr_sample_time = 0.001;
        m.data.msr_jnt_pos[0] = q0;
        m.data.cmd_jnt_pos[0] = q0;
        m.data.msr_jnt_trq[1] = 12.5;
        m.data.gravity[1] = 10.0;
        m.krl.int[krl::SIMULATOR] = krl::SIMULATOR_MARK;
        m
    }

    /// A setpoint one period's legitimate motion away from an arm at `q0` on joint 0 and 0 elsewhere.
    fn near(q0: f64) -> [f64; DOF] {
        let mut q = [0.001; DOF];
        q[0] = q0 + 0.001;
        q
    }

    fn take(b: &mut Bridge, owner: &str) -> u64 {
        let req = ModeRequest { owner: Some(owner.into()), ..ModeRequest::mode(RobotMode::Impedance) };
        let ModeOutcome::Done(s) = b.on_mode(&req).unwrap() else { panic!("a mode switch is done at once") };
        s.lease.expect("the reply carries the lease")
    }

    #[test]
    fn the_guard_refuses_other_clients_wild_setpoints_and_a_silent_holder() {
        let mut b = Bridge::new(settings()).unwrap();
        b.on_msr(&msr(1, InterfaceState::Command, Quality::Perfect, 0.5), 1);
        let id = take(&mut b, "exec-a");
        let t = Instant::now();
        // A second client is refused, naming the holder; its command never reaches the KRC.
        let e = b
            .on_mode(&ModeRequest { owner: Some("exec-b".into()), ..ModeRequest::mode(RobotMode::Impedance) })
            .unwrap_err();
        assert!(e.kind == "leased" && e.error.contains("exec-a"), "{e:?}");
        let foreign = RobotCommand::impedance(1, &near(0.5), &[50.0; DOF], &[0.7; DOF], &[0.0; DOF]);
        assert!(b.admit_sender(&foreign, t).unwrap_err().is_foreign());
        // The holder's jump is refused; the hold-gain entry stays.
        let mut jump = RobotCommand { lease: id, ..foreign.clone() };
        jump.q_desired[0] = 0.7;
        b.admit_sender(&jump, t).unwrap();
        assert!(b.on_command(&jump).unwrap_err().is_motion());
        let s = b.status();
        assert_eq!((s.commands_rejected, s.commands_rejected_lease, s.commands_rejected_motion), (2, 1, 1));
        assert_eq!(s.lease_owner.as_deref(), Some("exec-a"));
        assert_eq!(s.lease, None, "the id is shown to its holder only");
        let mut c = CmdData::default();
        b.fill_cmd(&mut c);
        assert_eq!(c.cmd.jnt_pos[0], 0.5);
        // Silent past the lease watchdog: hold, reason watchdog, lease free for the next owner.
        assert!(!b.lease_watchdog(t));
        assert!(b.lease_watchdog(t + GuardOptions::LEASE_WATCHDOG + std::time::Duration::from_millis(1)));
        assert_eq!(
            (b.mode(), b.hold_reason(), b.lease_owner()),
            (RobotMode::Hold, HoldReason::Watchdog, None)
        );
        assert_ne!(take(&mut b, "exec-b"), id);
    }

    #[test]
    fn the_handshake_then_commands_become_fri_joint_impedance() {
        let mut b = Bridge::new(settings()).unwrap();
        b.on_msr(&msr(1, InterfaceState::Monitor, Quality::Perfect, 0.5), 1);
        assert!(!b.ready());
        let mut c = CmdData::default();
        b.fill_cmd(&mut c);
        assert_eq!(c.krl.int[krl::REQUEST], krl::REQUEST_START);
        assert_eq!(c.krl.int[krl::STRATEGY], krl::STRATEGY_JOINT_IMPEDANCE);
        assert_eq!(c.head.refl_seq, 1);
        assert_eq!(c.cmd.jnt_pos[0], 0.5, "before the handshake the arm is held where it is");
        b.on_msr(&msr(2, InterfaceState::Command, Quality::Perfect, 0.5), 2);
        assert!(b.ready() && b.commanding());
        assert_eq!(b.period(), 0.001, "the float32 cycle rounds back to 1 ms");
        let ModeOutcome::Done(s) = b
            .on_mode(&ModeRequest { owner: Some("test".into()), ..ModeRequest::mode(RobotMode::Impedance) })
            .unwrap()
        else {
            panic!("a mode switch is done at once")
        };
        assert_eq!(s.mode, RobotMode::Impedance);
        let cmd = RobotCommand::impedance(2, &near(0.5), &[50.0; DOF], &[0.7; DOF], &[1.5; DOF]);
        b.on_command(&cmd).unwrap();
        b.fill_cmd(&mut c);
        assert_eq!(c.cmd.flags, cmd_flags::JOINT_IMPEDANCE);
        assert_eq!((c.cmd.jnt_pos[3], c.cmd.jnt_stiffness[3], c.cmd.add_jnt_trq[3]), (0.001, 50.0, 1.5));
        let mut s = RobotState::zeroed(DOF);
        b.state_into(&mut s);
        assert_eq!(s.tau_commanded[1], 2.5, "measured torque less the KRC's gravity");
        assert_eq!(s.time, 0.002);
    }

    #[test]
    fn bad_commands_are_counted_and_change_nothing() {
        let mut b = Bridge::new(settings()).unwrap();
        b.on_msr(&msr(1, InterfaceState::Command, Quality::Perfect, 0.5), 1);
        b.on_mode(&ModeRequest { owner: Some("test".into()), ..ModeRequest::mode(RobotMode::Impedance) })
            .unwrap();
        let mut bad = RobotCommand::impedance(1, &[0.6; DOF], &[50.0; DOF], &[0.7; DOF], &[0.0; DOF]);
        bad.damping[2] = 2.0;
        assert!(b.on_command(&bad).is_err());
        bad.damping[2] = 0.7;
        bad.q_desired[0] = f64::NAN;
        assert!(b.on_command(&bad).is_err());
        assert!(b.on_command(&RobotCommand::torque(1, &[0.0; DOF])).is_err(), "wrong mode");
        assert_eq!(b.counters.rejected, 3);
        let mut c = CmdData::default();
        b.fill_cmd(&mut c);
        assert_eq!((c.cmd.jnt_pos[0], c.cmd.jnt_stiffness[0]), (0.5, 1000.0), "the hold-gain entry stays");
    }

    #[test]
    fn a_bad_link_holds_and_asks_the_krl_program_to_stop() {
        let mut b = Bridge::new(settings()).unwrap();
        b.on_msr(&msr(1, InterfaceState::Command, Quality::Perfect, 0.5), 1);
        b.on_mode(&ModeRequest { owner: Some("test".into()), ..ModeRequest::mode(RobotMode::Impedance) })
            .unwrap();
        b.on_msr(&msr(2, InterfaceState::Command, Quality::Bad, 0.52), 2);
        assert_eq!((b.mode(), b.hold_reason()), (RobotMode::Hold, HoldReason::Link));
        let mut c = CmdData::default();
        b.fill_cmd(&mut c);
        assert_eq!(c.krl.int[krl::REQUEST], krl::REQUEST_STOP);
        assert_eq!(c.cmd.jnt_pos[0], 0.52, "held where the arm was when the link went bad");
        let e = b
            .on_mode(&ModeRequest { owner: Some("test".into()), ..ModeRequest::mode(RobotMode::Impedance) })
            .unwrap_err();
        assert_eq!(e.kind, "unavailable");
        assert!(e.error.contains("quality bad"), "{}", e.error);
        // The link comes back; the bridge asks to start again but commands nothing until asked.
        b.on_msr(&msr(3, InterfaceState::Monitor, Quality::Perfect, 0.53), 3);
        b.fill_cmd(&mut c);
        assert_eq!(c.krl.int[krl::REQUEST], krl::REQUEST_START);
        assert_eq!(b.mode(), RobotMode::Hold);
    }

    #[test]
    fn a_lost_link_latches_the_hold_where_the_arm_is_when_it_comes_back() {
        let mut b = Bridge::new(settings()).unwrap();
        b.on_msr(&msr(1, InterfaceState::Command, Quality::Perfect, 0.5), 1);
        b.on_mode(&ModeRequest { owner: Some("test".into()), ..ModeRequest::mode(RobotMode::Impedance) })
            .unwrap();
        b.on_command(&RobotCommand::impedance(1, &near(0.5), &[50.0; DOF], &[0.7; DOF], &[3.0; DOF]))
            .unwrap();
        b.on_link_lost();
        assert_eq!((b.mode(), b.hold_reason()), (RobotMode::Hold, HoldReason::Link));
        b.on_msr(&msr(7, InterfaceState::Command, Quality::Perfect, 0.4), 9);
        let mut c = CmdData::default();
        b.fill_cmd(&mut c);
        assert_eq!((c.cmd.jnt_pos[0], c.cmd.add_jnt_trq[0]), (0.4, 0.0), "no stale command replayed");
    }

    #[test]
    fn reset_is_forwarded_only_to_a_simulated_krc() {
        let mut b = Bridge::new(settings()).unwrap();
        let mut m = msr(1, InterfaceState::Command, Quality::Perfect, 0.5);
        m.krl.int[krl::SIMULATOR] = 0;
        b.on_msr(&m, 1);
        let req = ModeRequest::reset(&[0.1; DOF]);
        assert_eq!(b.on_mode(&req).unwrap_err().kind, "unsupported");
        assert!(!b.info().simulated);
        let m = msr(2, InterfaceState::Command, Quality::Perfect, 0.5);
        b.on_msr(&m, 2);
        assert_eq!(b.on_mode(&req).unwrap(), ModeOutcome::Reset(1));
        let mut c = CmdData::default();
        b.fill_cmd(&mut c);
        assert_eq!((c.krl.int[krl::RESET_TOKEN], c.krl.real[0]), (1, 0.1));
        assert_eq!(b.reset_done(), None, "not before the KRC echoes the token");
        let mut done = msr(2, InterfaceState::Command, Quality::Perfect, 0.1);
        done.krl.int[krl::RESET_TOKEN] = 1;
        b.on_msr(&done, 2);
        assert_eq!(b.reset_done(), Some(1));
        assert_eq!((b.mode(), b.hold_reason()), (RobotMode::Hold, HoldReason::Requested));
        b.fill_cmd(&mut c);
        assert_eq!(c.krl.int[krl::RESET_TOKEN], 0, "done: not asked again");
    }
}
