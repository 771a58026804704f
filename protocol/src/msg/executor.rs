//! The executor's contract, under `reach/executor/{robot}/`: the paper's controllers and their gains, the
//! options, requests and jobs of a run, every period of a run ([`RunSamples`]), Table I's statistics of a
//! run ([`TrackingSummary`]) and the live stream ([`TrackingSample`], CDR).
//!
//! | leaf | kind | body / parameters | reply |
//! |---|---|---|---|
//! | `run` | queryable | [`RunRequest`] | [`RunJob`] (status `running`), or an error |
//! | `status` | queryable | `?job=N` (default: the newest), `;samples=true` to include every period | [`RunJob`] |
//! | `cancel` | queryable | `?job=N` | [`RunJob`] |
//! | `tracking` | publication, CDR | — | `reach_msgs/msg/TrackingSample`, ≤ 100 Hz while a run moves |
//!
//! Errors are [`crate::msg::ErrorReply`] with kinds `bad_request` (malformed body, bad option),
//! `unknown_id` (unknown CMP or job), `not_learned` (κ has no torque DMP for C_low + τ_ff; the error lists
//! the learned κ), `busy` (a run is in progress: one process commands the robot at a time) and
//! `unavailable` (robot or database not answering).

use serde::{Deserialize, Serialize};

use crate::codec::{CdrMessage, CdrReader, CdrWriter};
use crate::error::ProtocolError;
use crate::msg::JobStatus;

/// The controller a run used (section II-C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Controller {
    /// High-gain feedback only.
    #[serde(rename = "C_high")]
    High,
    /// Low-gain feedback only.
    #[serde(rename = "C_low")]
    Low,
    /// Low-gain feedback plus the learned feed-forward torque (eq. 14).
    #[serde(rename = "C_low+tau_ff")]
    LowWithFeedForward,
}

impl Controller {
    pub const ALL: [Controller; 3] = [Controller::High, Controller::Low, Controller::LowWithFeedForward];

    /// Table I's label.
    pub fn as_str(self) -> &'static str {
        match self {
            Controller::High => "C_high",
            Controller::Low => "C_low",
            Controller::LowWithFeedForward => "C_low+tau_ff",
        }
    }

    /// Parse a Table I label.
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|c| c.as_str() == s)
    }

    /// Whether the learned τ_ff is fed forward (eq. 14).
    pub fn uses_feedforward(self) -> bool {
        self == Self::LowWithFeedForward
    }
}

/// Gains of the three controllers. Defaults: C_high K = 1000 N·m/rad per joint (a common LWR setting,
/// KRL's default axis stiffness), C_low = C_high / 20 as in the paper, normalised damping 0.7 (FRI's usual).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Gains {
    /// C_high stiffness per joint [N·m/rad]; one value is used for every joint.
    pub high_stiffness: Vec<f64>,
    /// C_low = C_high / `low_ratio`.
    pub low_ratio: f64,
    /// Normalised damping ζ for every controller.
    pub damping: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self { high_stiffness: vec![1000.0], low_ratio: 20.0, damping: 0.7 }
    }
}

/// Why a gain setting is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainsError {
    #[error("high_stiffness has {0} entries; give one (for every joint) or one per joint ({1})")]
    Length(usize, usize),
    #[error("{what} = {value} must be a finite number {expected}")]
    Value { what: &'static str, value: f64, expected: &'static str },
}

impl Gains {
    /// Check the gains for a `dof`-joint robot.
    pub fn validate(&self, dof: usize) -> Result<(), GainsError> {
        let n = self.high_stiffness.len();
        if n != 1 && n != dof {
            return Err(GainsError::Length(n, dof));
        }
        for &k in &self.high_stiffness {
            if !(k.is_finite() && k > 0.0) {
                return Err(GainsError::Value { what: "high_stiffness", value: k, expected: "> 0 N·m/rad" });
            }
        }
        if !(self.low_ratio.is_finite() && self.low_ratio >= 1.0) {
            return Err(GainsError::Value { what: "low_ratio", value: self.low_ratio, expected: "≥ 1" });
        }
        if !(self.damping.is_finite() && (0.0..=1.0).contains(&self.damping)) {
            return Err(GainsError::Value { what: "damping", value: self.damping, expected: "in [0, 1]" });
        }
        Ok(())
    }

    /// Stiffness of joint `j` under `kind` [N·m/rad].
    pub fn stiffness(&self, kind: Controller, j: usize) -> f64 {
        let k = if self.high_stiffness.len() == 1 { self.high_stiffness[0] } else { self.high_stiffness[j] };
        match kind {
            Controller::High => k,
            Controller::Low | Controller::LowWithFeedForward => k / self.low_ratio,
        }
    }
}

/// How a run is carried out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunOptions {
    pub gains: Gains,
    /// Simulation: teleport to the start instead of moving there (deterministic starts).
    pub reset_to_start: bool,
    /// Peak joint speed of the move to the start [rad/s].
    pub approach_speed: f64,
    /// Time to hold still at the start before the movement begins [s].
    pub settle: f64,
    /// Keep commanding the goal this long after the movement's duration [s] (not in the statistics).
    pub hold_after: f64,
    /// Abort when any joint is further than this from its setpoint [rad].
    pub error_bound: f64,
    /// Abort when no state arrives for this long [s].
    pub state_timeout: f64,
    /// A push during the movement (simulation: a disturbance torque pulse), to show compliance.
    pub push: Option<Push>,
}

impl RunOptions {
    /// Every option within its documented range (`crate::msg::bounds`); with `dof`, the push sized for
    /// that many joints. The gains are checked by [`Gains::validate`].
    pub fn check(&self, dof: Option<usize>) -> Result<(), crate::msg::FieldError> {
        use crate::msg::bounds::{self, check};
        check("approach_speed", self.approach_speed, &bounds::APPROACH_SPEED, "rad/s")?;
        check("error_bound", self.error_bound, &bounds::ERROR_BOUND, "rad")?;
        check("state_timeout", self.state_timeout, &bounds::STATE_TIMEOUT, "s")?;
        check("settle", self.settle, &bounds::SETTLE, "s")?;
        check("hold_after", self.hold_after, &bounds::SETTLE, "s")?;
        if let Some(p) = &self.push {
            if let Some(dof) = dof {
                crate::msg::FieldError::check(
                    "push.torque",
                    format!("{} entries", p.torque.len()),
                    p.torque.len() == dof,
                    &format!("one torque per joint ({dof})"),
                )?;
            }
            check("push.at", p.at, &bounds::PUSH_AT, "s")?;
            check("push.duration", p.duration, &bounds::PUSH_DURATION, "s")?;
            for &t in &p.torque {
                check("push.torque", t, &bounds::PUSH_TORQUE, "N·m")?;
            }
        }
        Ok(())
    }
}

/// A disturbance torque pulse applied `at` seconds into the movement for `duration` seconds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Push {
    /// Seconds after the movement starts.
    pub at: f64,
    /// External joint torques [N·m], one per joint.
    pub torque: Vec<f64>,
    /// Seconds of robot time.
    pub duration: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        Self {
            gains: Gains::default(),
            reset_to_start: false,
            approach_speed: 0.5,
            settle: 0.3,
            hold_after: 0.0,
            // 0.5 rad: C_low alone lags up to 0.30 rad on A1 in the default teaching scenario (measured,
            // reach-b at κ = 1, 1.6 rad in 2.4 s), so only a real fault (a collision, a runaway) trips it.
            error_bound: 0.5,
            state_timeout: 1.0,
            push: None,
        }
    }
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", content = "reason", rename_all = "snake_case")]
pub enum RunOutcome {
    Completed,
    /// Aborted, with the reason (watchdog, limit, error bound, cancel, …).
    Aborted(String),
}

/// Every control period of the movement: flat row-major arrays, one row per period.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunSamples {
    pub dof: usize,
    /// The robot state seq of each row.
    pub seq: Vec<u64>,
    /// Time since the movement started [s].
    pub time: Vec<f64>,
    pub q_desired: Vec<f64>,
    pub q: Vec<f64>,
    /// The torque the robot's impedance law commanded (what the torque learner learns, eq. 13) [N·m].
    pub tau_commanded: Vec<f64>,
    /// The feed-forward torque sent [N·m].
    pub tau_ff: Vec<f64>,
    /// e(t) of eq. 20 [rad²].
    pub tracking_error: Vec<f64>,
}

impl RunSamples {
    /// Buffers reserved for `rows` periods of a `dof`-joint robot (a run reserves its whole length up front).
    pub fn with_capacity(dof: usize, rows: usize) -> Self {
        Self {
            dof,
            seq: Vec::with_capacity(rows),
            time: Vec::with_capacity(rows),
            q_desired: Vec::with_capacity(rows * dof),
            q: Vec::with_capacity(rows * dof),
            tau_commanded: Vec::with_capacity(rows * dof),
            tau_ff: Vec::with_capacity(rows * dof),
            tracking_error: Vec::with_capacity(rows),
        }
    }
    pub fn len(&self) -> usize {
        self.time.len()
    }
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
    /// Row `k` of a flat per-joint array.
    pub fn row<'a>(&self, field: &'a [f64], k: usize) -> &'a [f64] {
        &field[k * self.dof..(k + 1) * self.dof]
    }

    /// Append rows `rows` of `src` (same dof). Allocation-free while `self` has the capacity for them
    /// (the executor hands rows to its database writer this way from the control loop).
    pub fn extend_from(&mut self, src: &RunSamples, rows: std::ops::Range<usize>) {
        let d = src.dof;
        let flat = rows.start * d..rows.end * d;
        self.seq.extend_from_slice(&src.seq[rows.clone()]);
        self.time.extend_from_slice(&src.time[rows.clone()]);
        self.q_desired.extend_from_slice(&src.q_desired[flat.clone()]);
        self.q.extend_from_slice(&src.q[flat.clone()]);
        self.tau_commanded.extend_from_slice(&src.tau_commanded[flat.clone()]);
        self.tau_ff.extend_from_slice(&src.tau_ff[flat]);
        self.tracking_error.extend_from_slice(&src.tracking_error[rows]);
    }

    /// Remove every row, keeping the buffers' capacity.
    pub fn clear(&mut self) {
        self.seq.clear();
        self.time.clear();
        self.q_desired.clear();
        self.q.clear();
        self.tau_commanded.clear();
        self.tau_ff.clear();
        self.tracking_error.clear();
    }

    /// Whether every array has the rows the others have (`dof` values a row for the per-joint ones), and
    /// the values are finite: what a decoded `RunSamples` from the network must satisfy before it is used.
    pub fn check_shape(&self, dof: usize) -> Result<(), crate::msg::FieldError> {
        use crate::msg::FieldError;
        FieldError::check("dof", self.dof, self.dof == dof, &format!("the run's {dof} joints"))?;
        let n = self.time.len();
        for (field, len) in [("seq", self.seq.len()), ("tracking_error", self.tracking_error.len())] {
            FieldError::check(field, format!("{len} rows"), len == n, &format!("{n} rows, as `time` has"))?;
        }
        for (field, v) in [
            ("q_desired", &self.q_desired),
            ("q", &self.q),
            ("tau_commanded", &self.tau_commanded),
            ("tau_ff", &self.tau_ff),
        ] {
            FieldError::check(
                field,
                format!("{} values", v.len()),
                v.len() == n * dof,
                &format!("{n} rows × {dof} joints = {} values", n * dof),
            )?;
        }
        let finite = self
            .time
            .iter()
            .chain(&self.q_desired)
            .chain(&self.q)
            .chain(&self.tau_commanded)
            .chain(&self.tau_ff)
            .chain(&self.tracking_error)
            .all(|x| x.is_finite());
        FieldError::check("samples", "a non-finite value", finite, "finite numbers only")
    }
}

/// Table I's row for one run: per joint mean and standard deviation of (q_a − q_d)², and their sums,
/// all in 1e-5 rad².
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackingSummary {
    pub samples: u64,
    /// Per joint mean of the squared error [1e-5 rad²].
    pub mean: Vec<f64>,
    /// Per joint standard deviation of the squared error (population, over the run's samples) [1e-5 rad²].
    pub std: Vec<f64>,
    /// Σ of `mean` (= the mean of e(t)) [1e-5 rad²].
    pub sum_mean: f64,
    /// Σ of `std`, as the paper's Σ column reports it [1e-5 rad²].
    pub sum_std: f64,
    /// Largest |q_a − q_d| per joint [rad].
    pub max_abs_error: Vec<f64>,
    /// Largest e(t) [rad²].
    pub max_tracking_error: f64,
}

pub mod leaf {
    pub const RUN: &str = "run";
    pub const STATUS: &str = "status";
    pub const CANCEL: &str = "cancel";
    pub const TRACKING: &str = "tracking";
}

pub mod schema {
    pub const RUN_REQUEST: &str = "reach/RunRequest";
    pub const RUN_JOB: &str = "reach/RunJob";
}

/// Body of `run`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRequest {
    /// Name of a CMP in the database.
    pub cmp: String,
    /// Time multiplier κ (eq. 10): the movement lasts κ τ_dmp. Default 1.
    #[serde(default = "one")]
    pub kappa: f64,
    /// `C_high`, `C_low` or `C_low+tau_ff`.
    pub controller: Controller,
    /// Gains, approach, error bound, push, … (every field optional).
    #[serde(default)]
    pub options: RunOptions,
    /// Write the MCAP recording and store the run in the database (default true).
    #[serde(default = "yes")]
    pub record: bool,
}

fn one() -> f64 {
    1.0
}
fn yes() -> bool {
    true
}

impl Default for RunRequest {
    fn default() -> Self {
        Self {
            cmp: String::new(),
            kappa: 1.0,
            controller: Controller::High,
            options: RunOptions::default(),
            record: true,
        }
    }
}

/// A run job: reply of `run`, `status` and `cancel`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunJob {
    pub job: u64,
    pub status: JobStatus,
    pub cmp: String,
    pub controller: Controller,
    pub kappa: f64,
    /// κ τ_dmp [s].
    pub duration: f64,
    /// Seconds of the movement executed so far.
    pub progress: f64,
    pub outcome: Option<RunOutcome>,
    /// Table I's statistics of the run (once done).
    pub tracking: Option<TrackingSummary>,
    /// The run's id in the database (`reach/db/run/get?id=`), once stored.
    pub run_id: Option<i64>,
    /// The MCAP recording, relative to the executor's data directory.
    pub recording: Option<String>,
    pub error: Option<String>,
    /// Every period of the movement, with `status?samples=true` once done.
    pub samples: Option<RunSamples>,
}

/// One control period of a run: what was asked, what the arm did, the torques, and e(t) of eq. 20.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackingSample {
    /// The executor's job id of the run.
    pub job: u64,
    /// The robot state seq this row belongs to.
    pub seq: u64,
    /// Time since the movement started [s].
    pub time: f64,
    /// Movement duration κ τ_dmp [s] (progress = time / duration).
    pub duration: f64,
    /// q_d [rad].
    pub q_desired: Vec<f64>,
    /// Measured q [rad].
    pub q: Vec<f64>,
    /// The torque the robot's impedance law commanded in the period that ended at this state [N·m].
    pub tau_commanded: Vec<f64>,
    /// The feed-forward torque sent with this period's command [N·m] (zero without feed-forward).
    pub tau_ff: Vec<f64>,
    /// e(t) = Σ_j (q_j − q_d,j)² (eq. 20) [rad²].
    pub tracking_error: f64,
}

impl TrackingSample {
    pub fn zeroed(dof: usize) -> Self {
        Self {
            q_desired: vec![0.0; dof],
            q: vec![0.0; dof],
            tau_commanded: vec![0.0; dof],
            tau_ff: vec![0.0; dof],
            ..Self::default()
        }
    }
}

impl CdrMessage for TrackingSample {
    const TYPE_NAME: &'static str = "reach_msgs/msg/TrackingSample";
    const SCHEMA: &'static str = "\
# one control period of an executor run
uint64 job                # executor job id
uint64 seq                # robot state seq
float64 time              # s since the movement started
float64 duration          # s, the movement's duration (kappa * tau_dmp)
float64[] q_desired       # rad
float64[] q               # rad, measured
float64[] tau_commanded   # N.m, the robot's impedance law in the period that ended at this state
float64[] tau_ff          # N.m, feed-forward sent with this period's command
float64 tracking_error    # rad^2, e(t) of eq. 20
";
    fn write_fields(&self, w: &mut CdrWriter) {
        w.u64(self.job);
        w.u64(self.seq);
        w.f64(self.time);
        w.f64(self.duration);
        w.f64_seq(&self.q_desired);
        w.f64_seq(&self.q);
        w.f64_seq(&self.tau_commanded);
        w.f64_seq(&self.tau_ff);
        w.f64(self.tracking_error);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        self.job = r.u64("job")?;
        self.seq = r.u64("seq")?;
        self.time = r.f64("time")?;
        self.duration = r.f64("duration")?;
        r.f64_seq_into("q_desired", &mut self.q_desired)?;
        r.f64_seq_into("q", &mut self.q)?;
        r.f64_seq_into("tau_commanded", &mut self.tau_commanded)?;
        r.f64_seq_into("tau_ff", &mut self.tau_ff)?;
        self.tracking_error = r.f64("tracking_error")?;
        let n = self.q.len();
        for (name, len) in [
            ("q_desired", self.q_desired.len()),
            ("tau_commanded", self.tau_commanded.len()),
            ("tau_ff", self.tau_ff.len()),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode_cdr, encode_cdr};

    #[test]
    fn round_trips_and_refuses_ragged_rows() {
        let mut s = TrackingSample::zeroed(3);
        s.job = 4;
        s.seq = 99;
        s.time = 0.25;
        s.duration = 2.0;
        s.q = vec![0.1, 0.2, 0.3];
        s.tracking_error = 1e-4;
        let mut w = CdrWriter::new();
        let bytes = encode_cdr(&s, &mut w).to_vec();
        assert_eq!(decode_cdr::<TrackingSample>(&bytes).unwrap(), s);
        s.tau_ff.pop();
        let bytes = encode_cdr(&s, &mut w).to_vec();
        let err = decode_cdr::<TrackingSample>(&bytes).unwrap_err().to_string();
        assert!(err.contains("tau_ff"), "{err}");
    }

    #[test]
    fn low_gain_is_twenty_times_softer_by_default() {
        let g = Gains::default();
        g.validate(7).unwrap();
        assert_eq!(g.stiffness(Controller::High, 3), 1000.0);
        assert_eq!(g.stiffness(Controller::Low, 3), 50.0);
        assert_eq!(g.stiffness(Controller::LowWithFeedForward, 6), 50.0);
        assert!(Controller::LowWithFeedForward.uses_feedforward() && !Controller::Low.uses_feedforward());
        for k in Controller::ALL {
            assert_eq!(Controller::parse(k.as_str()), Some(k));
            assert_eq!(serde_json::to_value(k).unwrap(), serde_json::json!(k.as_str()));
        }
    }

    #[test]
    fn bad_gains_are_refused_with_the_value() {
        let g = Gains { high_stiffness: vec![1.0; 3], ..Gains::default() };
        assert!(g.validate(7).unwrap_err().to_string().contains("3 entries"));
        let g = Gains { damping: 1.5, ..Gains::default() };
        assert!(g.validate(7).unwrap_err().to_string().contains("1.5"));
        let g = Gains { high_stiffness: vec![f64::NAN], ..Gains::default() };
        assert!(g.validate(7).is_err());
    }
}
