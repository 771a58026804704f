//! The robot keys: state, command, disturbance, info and mode.
//!
//! They map one to one onto KUKA FRI's joint-impedance mode: per joint a position setpoint, a stiffness
//! [N·m/rad], a normalised damping and an additional torque [N·m] go in; measured position, commanded and
//! measured torque and estimated external torque come out, once per control period.

use serde::{Deserialize, Serialize};

use crate::codec::{CdrMessage, CdrReader, CdrWriter};
use crate::error::ProtocolError;

/// The robot's control mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum RobotMode {
    /// Hold the configuration the arm was in when hold began, with the hold gains (a damped hold).
    #[default]
    Hold = 0,
    /// Gravity-compensated, zero stiffness, light damping: a human can guide the arm.
    Teach = 1,
    /// Joint impedance: τ = K(q_d − q) − D q̇ + τ_ff (+ the robot's own gravity compensation).
    Impedance = 2,
    /// Pure torque: τ = τ_cmd (+ the robot's own gravity compensation).
    Torque = 3,
}

impl RobotMode {
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Hold,
            1 => Self::Teach,
            2 => Self::Impedance,
            3 => Self::Torque,
            _ => return None,
        })
    }
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Hold => "hold",
            Self::Teach => "teach",
            Self::Impedance => "impedance",
            Self::Torque => "torque",
        }
    }
}

/// Why the robot is in [`RobotMode::Hold`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum HoldReason {
    /// Not holding, or holding since start-up.
    #[default]
    None = 0,
    /// A client asked for hold.
    Requested = 1,
    /// Real-time clock only: no command arrived within the watchdog timeout.
    Watchdog = 2,
    /// A robot behind a bridge: the link to the robot's own controller lost the quality commanding needs
    /// or went silent, so the controller holds the arm itself (FRI's monitor mode) until a client asks
    /// for a mode again.
    Link = 3,
}

impl HoldReason {
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::None,
            1 => Self::Requested,
            2 => Self::Watchdog,
            3 => Self::Link,
            _ => return None,
        })
    }
}

/// Per-joint limit flags in [`RobotState::limit_flags`].
pub mod limit_flag {
    /// The joint is at (and held by) its position limit.
    pub const POSITION: u8 = 1;
    /// The joint velocity was clamped to its velocity limit.
    pub const VELOCITY: u8 = 2;
    /// The motor torque was saturated at its effort limit.
    pub const TORQUE: u8 = 4;
}

/// `reach/robot/{robot}/state`, published every control period. All vectors have one entry per joint.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotState {
    /// Control step index k (lockstep: the client answers state k with command k).
    pub seq: u64,
    /// Robot time [s]: k × period in lockstep, wall-clock time since start in real time.
    pub time: f64,
    pub mode: RobotMode,
    pub hold_reason: HoldReason,
    /// Measured joint positions [rad].
    pub q: Vec<f64>,
    /// Measured joint velocities [rad/s].
    pub qd: Vec<f64>,
    /// Setpoint in effect [rad] (the command's q_d in impedance mode, the hold configuration in hold).
    pub q_desired: Vec<f64>,
    /// Torque the impedance (or torque) law commanded [N·m]: K(q_d − q) − D q̇ + τ_ff, without the robot's
    /// own gravity compensation. This is what the torque learner learns (eq. 13).
    pub tau_commanded: Vec<f64>,
    /// Measured joint torque [N·m]: everything the motors apply, gravity compensation included.
    pub tau_measured: Vec<f64>,
    /// Estimated external joint torque [N·m] (simulation: the disturbance actually applied).
    pub tau_external: Vec<f64>,
    /// Per joint, a bit set of [`limit_flag`]s hit during the last period.
    pub limit_flags: Vec<u8>,
    /// Commands rejected since start (malformed, wrong size, non-finite, out of limits, wrong mode).
    pub commands_rejected: u32,
    /// Real time: commands that arrived after their period ended.
    pub commands_late: u32,
    /// Real time: periods in which no new command arrived while one was expected.
    pub commands_missed: u32,
}

impl RobotState {
    /// A zeroed state for `dof` joints (buffers sized once, reused afterwards).
    pub fn zeroed(dof: usize) -> Self {
        Self {
            q: vec![0.0; dof],
            qd: vec![0.0; dof],
            q_desired: vec![0.0; dof],
            tau_commanded: vec![0.0; dof],
            tau_measured: vec![0.0; dof],
            tau_external: vec![0.0; dof],
            limit_flags: vec![0; dof],
            ..Self::default()
        }
    }
    pub fn dof(&self) -> usize {
        self.q.len()
    }
}

impl CdrMessage for RobotState {
    const TYPE_NAME: &'static str = "reach_msgs/msg/RobotState";
    const SCHEMA: &'static str = "\
# reach robot state, one per control period. Vectors: one entry per joint.
uint64 seq
float64 time
uint8 mode                # 0 hold, 1 teach, 2 impedance, 3 torque
uint8 hold_reason         # 0 none, 1 requested, 2 watchdog, 3 link
float64[] q               # rad
float64[] qd              # rad/s
float64[] q_desired       # rad
float64[] tau_commanded   # N.m, impedance/torque law without gravity compensation
float64[] tau_measured    # N.m, total motor torque
float64[] tau_external    # N.m
uint8[] limit_flags       # bit 0 position, bit 1 velocity, bit 2 torque
uint32 commands_rejected
uint32 commands_late
uint32 commands_missed
";
    fn write_fields(&self, w: &mut CdrWriter) {
        w.u64(self.seq);
        w.f64(self.time);
        w.u8(self.mode as u8);
        w.u8(self.hold_reason as u8);
        w.f64_seq(&self.q);
        w.f64_seq(&self.qd);
        w.f64_seq(&self.q_desired);
        w.f64_seq(&self.tau_commanded);
        w.f64_seq(&self.tau_measured);
        w.f64_seq(&self.tau_external);
        w.u8_seq(&self.limit_flags);
        w.u32(self.commands_rejected);
        w.u32(self.commands_late);
        w.u32(self.commands_missed);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        self.seq = r.u64("seq")?;
        self.time = r.f64("time")?;
        let m = r.u8("mode")?;
        self.mode = RobotMode::from_u8(m)
            .ok_or_else(|| ProtocolError::invalid(Self::TYPE_NAME, format!("mode {m}")))?;
        let h = r.u8("hold_reason")?;
        self.hold_reason = HoldReason::from_u8(h)
            .ok_or_else(|| ProtocolError::invalid(Self::TYPE_NAME, format!("hold_reason {h}")))?;
        r.f64_seq_into("q", &mut self.q)?;
        r.f64_seq_into("qd", &mut self.qd)?;
        r.f64_seq_into("q_desired", &mut self.q_desired)?;
        r.f64_seq_into("tau_commanded", &mut self.tau_commanded)?;
        r.f64_seq_into("tau_measured", &mut self.tau_measured)?;
        r.f64_seq_into("tau_external", &mut self.tau_external)?;
        r.u8_seq_into("limit_flags", &mut self.limit_flags)?;
        self.commands_rejected = r.u32("commands_rejected")?;
        self.commands_late = r.u32("commands_late")?;
        self.commands_missed = r.u32("commands_missed")?;
        let n = self.q.len();
        for (name, len) in [
            ("qd", self.qd.len()),
            ("q_desired", self.q_desired.len()),
            ("tau_commanded", self.tau_commanded.len()),
            ("tau_measured", self.tau_measured.len()),
            ("tau_external", self.tau_external.len()),
            ("limit_flags", self.limit_flags.len()),
        ] {
            if len != n {
                return Err(ProtocolError::invalid(
                    Self::TYPE_NAME,
                    format!("`{name}` has {len} entries, `q` has {n}"),
                ));
            }
        }
        Ok(())
    }
}

/// What a [`RobotCommand`] asks for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
#[repr(u8)]
pub enum CommandKind {
    /// Joint impedance: q_desired, stiffness, damping and tau_ff all have one entry per joint.
    #[default]
    Impedance = 0,
    /// Pure torque: tau_ff holds the torque, the other vectors are empty.
    Torque = 1,
    /// No new setpoint: in lockstep, advance one period with the command in effect (teach and hold mode).
    Step = 2,
}

impl CommandKind {
    pub fn from_u8(v: u8) -> Option<Self> {
        Some(match v {
            0 => Self::Impedance,
            1 => Self::Torque,
            2 => Self::Step,
            _ => return None,
        })
    }
}

/// `reach/robot/{robot}/command`: one per control period from the one client commanding the robot.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotCommand {
    /// The state seq this command answers (lockstep: the plant integrates period `seq` with it).
    pub seq: u64,
    /// The lease the sender holds (the id the mode reply gave it when it took a commanding mode), 0 for
    /// none. While a lease is held the robot refuses every command not carrying it; unleased, it takes
    /// step commands from anyone (lockstep teach and hold) and refuses a lease that is no longer held.
    pub lease: u64,
    pub kind: CommandKind,
    /// Joint setpoint q_d [rad] (impedance).
    pub q_desired: Vec<f64>,
    /// Joint stiffness K [N·m/rad] (impedance), ≥ 0.
    pub stiffness: Vec<f64>,
    /// Normalised damping ζ in [0, 1] (impedance); the plant maps it to N·m·s/rad.
    pub damping: Vec<f64>,
    /// Additional (feed-forward) torque τ_ff [N·m] in impedance mode; the torque itself in torque mode.
    pub tau_ff: Vec<f64>,
}

impl RobotCommand {
    /// A joint-impedance command.
    pub fn impedance(
        seq: u64,
        q_desired: &[f64],
        stiffness: &[f64],
        damping: &[f64],
        tau_ff: &[f64],
    ) -> Self {
        Self {
            seq,
            lease: 0,
            kind: CommandKind::Impedance,
            q_desired: q_desired.to_vec(),
            stiffness: stiffness.to_vec(),
            damping: damping.to_vec(),
            tau_ff: tau_ff.to_vec(),
        }
    }
    /// A pure-torque command.
    pub fn torque(seq: u64, tau: &[f64]) -> Self {
        Self { seq, kind: CommandKind::Torque, tau_ff: tau.to_vec(), ..Self::default() }
    }
    /// A lockstep step that changes nothing.
    pub fn step(seq: u64) -> Self {
        Self { seq, kind: CommandKind::Step, ..Self::default() }
    }

    /// Encode as [`crate::codec::encode_cdr`] does, with `lease` in place of [`RobotCommand::lease`]
    /// (a client stamps the lease it holds without copying the command). Allocation-free once `w` is warm.
    pub fn encode_with_lease<'w>(&self, lease: u64, w: &'w mut CdrWriter) -> &'w [u8] {
        w.begin();
        self.write_with_lease(lease, w);
        w.bytes()
    }

    fn write_with_lease(&self, lease: u64, w: &mut CdrWriter) {
        w.u64(self.seq);
        w.u64(lease);
        w.u8(self.kind as u8);
        w.f64_seq(&self.q_desired);
        w.f64_seq(&self.stiffness);
        w.f64_seq(&self.damping);
        w.f64_seq(&self.tau_ff);
    }
}

impl CdrMessage for RobotCommand {
    const TYPE_NAME: &'static str = "reach_msgs/msg/RobotCommand";
    const SCHEMA: &'static str = "\
# reach robot command, answering state `seq`.
uint64 seq
uint64 lease              # the sender's lease (the mode reply's `lease`), 0 for none
uint8 kind                # 0 impedance, 1 torque, 2 step (lockstep advance, no new setpoint)
float64[] q_desired       # rad (impedance)
float64[] stiffness       # N.m/rad (impedance)
float64[] damping         # normalised, 0..1 (impedance)
float64[] tau_ff          # N.m: additional torque (impedance) or the torque (torque)
";
    fn write_fields(&self, w: &mut CdrWriter) {
        self.write_with_lease(self.lease, w);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        self.seq = r.u64("seq")?;
        self.lease = r.u64("lease")?;
        let k = r.u8("kind")?;
        self.kind = CommandKind::from_u8(k).ok_or_else(|| {
            ProtocolError::invalid(Self::TYPE_NAME, format!("kind {k}; expected 0, 1 or 2"))
        })?;
        r.f64_seq_into("q_desired", &mut self.q_desired)?;
        r.f64_seq_into("stiffness", &mut self.stiffness)?;
        r.f64_seq_into("damping", &mut self.damping)?;
        r.f64_seq_into("tau_ff", &mut self.tau_ff)
    }
}

/// `reach/robot/{robot}/disturbance` (simulation only): external joint torques applied for a duration.
/// A new disturbance replaces the one in effect.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Disturbance {
    /// External joint torques [N·m], one per joint.
    pub tau: Vec<f64>,
    /// How long to apply them [s] of robot time; 0 clears the disturbance.
    pub duration: f64,
}

impl CdrMessage for Disturbance {
    const TYPE_NAME: &'static str = "reach_msgs/msg/Disturbance";
    const SCHEMA: &'static str = "\
# external joint torques applied to the simulated arm (a push, a collision, a human hand)
float64[] tau             # N.m
float64 duration          # s of robot time; 0 clears
";
    fn write_fields(&self, w: &mut CdrWriter) {
        w.f64_seq(&self.tau);
        w.f64(self.duration);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        r.f64_seq_into("tau", &mut self.tau)?;
        self.duration = r.f64("duration")?;
        Ok(())
    }
}

/// `reach/robot/{robot}/dynamics`: the robot's own model terms at the measured configuration, as a robot
/// whose controller has a model reports them (KUKA FRI sends both every period), so that nothing outside
/// the robot needs a model of it. Published at most every period; a robot may publish it less often.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RobotDynamics {
    /// The state seq these terms belong to.
    pub seq: u64,
    /// The torque the robot's gravity compensation applies, g(q) [N·m], one per joint.
    pub gravity: Vec<f64>,
    /// The joint-space mass matrix M(q) [kg·m²], row major, dof × dof.
    pub mass_matrix: Vec<f64>,
}

impl CdrMessage for RobotDynamics {
    const TYPE_NAME: &'static str = "reach_msgs/msg/RobotDynamics";
    const SCHEMA: &'static str = "\
# the robot's own model terms at the measured configuration of state `seq`
uint64 seq
float64[] gravity         # N.m, one per joint
float64[] mass_matrix     # kg.m^2, row major, dof x dof
";
    fn write_fields(&self, w: &mut CdrWriter) {
        w.u64(self.seq);
        w.f64_seq(&self.gravity);
        w.f64_seq(&self.mass_matrix);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        self.seq = r.u64("seq")?;
        r.f64_seq_into("gravity", &mut self.gravity)?;
        r.f64_seq_into("mass_matrix", &mut self.mass_matrix)?;
        let n = self.gravity.len();
        if self.mass_matrix.len() != n * n {
            return Err(ProtocolError::invalid(
                Self::TYPE_NAME,
                format!("`mass_matrix` has {} entries for {n} joints", self.mass_matrix.len()),
            ));
        }
        Ok(())
    }
}

/// The robot's clock.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClockMode {
    /// The plant publishes state k, waits for command k, integrates one period: deterministic.
    #[default]
    Lockstep,
    /// The plant integrates on the wall clock and holds the last command.
    Realtime,
}

/// Per-joint limits.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit [rad].
    pub lower: f64,
    /// Upper position limit [rad].
    pub upper: f64,
    /// Velocity limit [rad/s].
    pub velocity: f64,
    /// Torque limit [N·m].
    pub effort: f64,
}

/// What a robot's joint-impedance law `τ = K (q_d − q) − D (q̇ − α q̇_d) + τ_ff` damps.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingReference {
    /// α = 0: the measured velocity.
    #[default]
    MeasuredVelocity,
    /// α = 1: the error against the velocity of the commanded setpoints (their finite difference).
    SetpointVelocity,
}

/// Reply of the `reach/robot/{robot}/info` queryable (JSON, schema `reach/RobotInfo`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    pub robot: String,
    /// The URDF the robot was built from.
    pub urdf: String,
    pub joint_names: Vec<String>,
    pub limits: Vec<JointLimits>,
    /// Control period [s].
    pub period: f64,
    pub clock: ClockMode,
    /// Whether this is a simulation (reset and disturbance are available).
    pub simulated: bool,
    /// Whether the robot compensates its own gravity (τ_ff need not learn it).
    pub gravity_compensation: bool,
    /// What its joint-impedance law damps: the measured velocity or the velocity error against the
    /// commanded setpoints' velocity.
    #[serde(default)]
    pub damping_reference: DampingReference,
    /// Largest accepted stiffness [N·m/rad].
    pub max_stiffness: f64,
    /// Real time: watchdog timeout [s] after which a commanding client is considered gone.
    pub watchdog_timeout: f64,
}

impl RobotInfo {
    pub fn dof(&self) -> usize {
        self.joint_names.len()
    }
}

/// Payload of a query on `reach/robot/{robot}/mode` (JSON, schema `reach/ModeRequest`).
/// An empty payload only reads the status.
///
/// The commanding modes (impedance, torque) are leased to one owner at a time: asking for one with an
/// `owner` while no lease is held takes the lease, and the reply's [`ModeStatus::lease`] is the id every
/// command must then carry ([`RobotCommand::lease`]). While it is held, only requests carrying that id
/// change anything (mode, reset); others are refused naming the holder. Leaving the commanding modes
/// (hold, teach; a watchdog; a lost link) frees it.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModeRequest {
    /// Switch to this mode. Entering impedance or hold takes the current configuration as setpoint.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mode: Option<RobotMode>,
    /// Simulation only: teleport the arm to a configuration (at rest unless `qd` is given), mode hold.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reset: Option<ResetRequest>,
    /// Who asks (shown to others refused while it holds the lease); needed to take a commanding mode.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub owner: Option<String>,
    /// The lease the asker holds, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lease: Option<u64>,
}

impl ModeRequest {
    /// Switch to `mode`, with no owner and no lease.
    pub fn mode(mode: RobotMode) -> Self {
        Self { mode: Some(mode), ..Self::default() }
    }
    /// Simulation only: put the arm at `q` at rest.
    pub fn reset(q: &[f64]) -> Self {
        Self { reset: Some(ResetRequest { q: q.to_vec(), qd: None }), ..Self::default() }
    }
}

/// Sim-only reset to a configuration.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResetRequest {
    pub q: Vec<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qd: Option<Vec<f64>>,
}

/// Reply of the mode queryable (JSON, schema `reach/ModeStatus`).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ModeStatus {
    pub mode: RobotMode,
    pub hold_reason: HoldReason,
    /// The seq of the state the robot will publish next.
    pub seq: u64,
    pub time: f64,
    pub commands_rejected: u32,
    pub commands_late: u32,
    pub commands_missed: u32,
    /// Why the last rejected command was rejected.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub last_rejection: Option<String>,
    /// Real time: how long after publishing state k the command answering k arrived (the whole loop
    /// robot → client → robot), over every on-time command since the robot started.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub command_latency: Option<LatencySummary>,
    /// A bridge to a robot (fri-bridge) in real time: what it adds to the command path per answered cycle,
    /// the robot's packet in → state out plus the command in → the robot's packet out (the client's time
    /// and the network legs excluded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bridge_latency: Option<LatencySummary>,
    /// Real time: how late the robot's control loop woke at the end of each period (its scheduling
    /// jitter; its change from one period to the next shortens or lengthens the client's window).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wake_lateness: Option<LatencySummary>,
    /// Real time: periods closed while a client streamed commands, and those without the command
    /// answering their state (it came late or never): FRI's measure of a client keeping up.
    #[serde(default)]
    pub periods_streamed: u64,
    #[serde(default)]
    pub periods_stale: u64,
    /// Who holds the commanding lease, if anyone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lease_owner: Option<String>,
    /// The lease id, in the reply to the request of its holder only (the id the commands must carry).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lease: Option<u64>,
    /// Of `commands_rejected`: commands refused because they did not carry the lease in force.
    #[serde(default)]
    pub commands_rejected_lease: u32,
    /// Of `commands_rejected`: setpoints refused for jumping or moving faster than the limits.
    #[serde(default)]
    pub commands_rejected_motion: u32,
    /// What the robot protects itself with (its settings; absent from robots that do not say).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guard: Option<GuardSettings>,
}

/// What a robot refuses on its own, whoever commands it (see `docs/protocol.md`, "Robot guard").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GuardSettings {
    /// Largest change of the setpoint q_d from one accepted command to the next, or from the measured q
    /// when impedance is entered, per joint [rad].
    pub max_setpoint_jump: f64,
    /// Largest setpoint velocity as a fraction of each joint's velocity limit ([`JointLimits::velocity`]):
    /// |Δq_d| over the periods between the states two commands answer.
    pub setpoint_velocity_scale: f64,
    /// Wall time without a command from the lease holder after which the robot holds and frees the
    /// lease [s] (lockstep's watchdog; in real time the backstop for a holder that never streamed).
    pub lease_watchdog_timeout: f64,
}

/// Percentiles of a latency distribution [µs] (10 µs resolution up to 10 ms, exact maximum).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LatencySummary {
    pub count: u64,
    pub p50_us: f64,
    pub p99_us: f64,
    pub max_us: f64,
}

/// JSON schema names of the robot queryables.
pub mod schema {
    pub const INFO: &str = "reach/RobotInfo";
    pub const MODE_REQUEST: &str = "reach/ModeRequest";
    pub const MODE_STATUS: &str = "reach/ModeStatus";
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode_cdr, decode_cdr_into, encode_cdr, CdrWriter};

    fn sample_state() -> RobotState {
        let mut s = RobotState::zeroed(7);
        s.seq = 42;
        s.time = 0.042;
        s.mode = RobotMode::Impedance;
        s.q = (0..7).map(|i| i as f64 * 0.1).collect();
        s.tau_measured[3] = -12.5;
        s.limit_flags[6] = limit_flag::TORQUE;
        s.commands_rejected = 3;
        s
    }

    #[test]
    fn state_round_trips_through_cdr_reusing_buffers() {
        let s = sample_state();
        let mut w = CdrWriter::new();
        let bytes = encode_cdr(&s, &mut w).to_vec();
        let mut back = RobotState::zeroed(7);
        decode_cdr_into(&bytes, &mut back).unwrap();
        assert_eq!(back, s);
    }

    #[test]
    fn state_with_inconsistent_vector_lengths_is_rejected() {
        let mut s = sample_state();
        s.qd.pop();
        let mut w = CdrWriter::new();
        let bytes = encode_cdr(&s, &mut w).to_vec();
        let err = decode_cdr::<RobotState>(&bytes).unwrap_err();
        assert!(err.to_string().contains("`qd` has 6 entries"), "{err}");
    }

    #[test]
    fn command_round_trips_and_rejects_unknown_kind() {
        let mut c = RobotCommand::impedance(7, &[0.1; 7], &[1000.0; 7], &[0.7; 7], &[0.0; 7]);
        c.lease = 0x1234_5678_9abc_def0;
        let mut w = CdrWriter::new();
        let mut bytes = encode_cdr(&c, &mut w).to_vec();
        assert_eq!(decode_cdr::<RobotCommand>(&bytes).unwrap(), c);
        let stamped = c.encode_with_lease(77, &mut w).to_vec();
        assert_eq!(decode_cdr::<RobotCommand>(&stamped).unwrap(), RobotCommand { lease: 77, ..c.clone() });
        bytes[20] = 9; // kind sits after the 8-byte seq and lease (4-byte header + 16)
        let err = decode_cdr::<RobotCommand>(&bytes).unwrap_err();
        assert!(err.to_string().contains("kind 9"), "{err}");
    }

    #[test]
    fn mode_request_json_is_strict() {
        let r: ModeRequest = serde_json::from_str(r#"{"mode":"teach"}"#).unwrap();
        assert_eq!(r.mode, Some(RobotMode::Teach));
        assert!(serde_json::from_str::<ModeRequest>(r#"{"mode":"fly"}"#).is_err());
        assert!(serde_json::from_str::<ModeRequest>(r#"{"mdoe":"teach"}"#).is_err());
        let r: ModeRequest =
            serde_json::from_str(r#"{"mode":"impedance","owner":"executor","lease":5}"#).unwrap();
        assert_eq!((r.owner.as_deref(), r.lease), (Some("executor"), Some(5)));
    }
}
