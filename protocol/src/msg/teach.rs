//! The teach recorder's contract, under `reach/teach/{robot}/`: `start` (body [`StartRequest`], reply
//! [`Started`]), `stop` (reply [`DemonstrationStats`], also stored as the demonstration's metadata) and
//! `status` ([`TeachStatus`]).

use serde::{Deserialize, Serialize};

/// Leaves under `reach/teach/{robot}/`.
pub mod leaf {
    pub const START: &str = "start";
    pub const STOP: &str = "stop";
    pub const STATUS: &str = "status";
}

/// JSON schema names of the recorder's queryables.
pub mod schema {
    pub const START_REQUEST: &str = "reach/TeachStart";
    pub const STARTED: &str = "reach/TeachStarted";
    pub const STATS: &str = "reach/DemonstrationStats";
    pub const STATUS: &str = "reach/TeachStatus";
}

/// Body of `start`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartRequest {
    pub name: String,
    /// Replace a demonstration (and CMP, and recording file) of the same name.
    #[serde(default)]
    pub overwrite: bool,
}

/// Reply of `start`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Started {
    pub name: String,
    pub robot: String,
    /// The state the recording starts from.
    pub start_seq: u64,
    pub start_time: f64,
    /// Where the recording will be written (relative to the data directory).
    pub recording: String,
}

/// Reply of `status`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TeachStatus {
    pub recording: bool,
    pub name: Option<String>,
    pub samples: usize,
    pub last_seq: Option<u64>,
    pub warnings: Vec<String>,
    /// The statistics of the last stop that succeeded.
    pub last: Option<DemonstrationStats>,
}

/// Where a recording came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Source {
    /// Recorded live from the robot's state stream.
    Live { robot: String, topic: String },
    /// Imported from a CSV file (time, q1..qn), resampled.
    Csv { file: String, period: f64 },
    /// Imported from a channel of an MCAP file, resampled.
    Mcap { file: String, topic: String, schema: String, period: f64 },
}

/// Per-joint limit flag counts (periods with the flag set).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LimitHits {
    pub joint: usize,
    pub position: u64,
    pub velocity: u64,
    pub torque: u64,
}

/// The checks of a recording.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Checks {
    /// Number of gaps in the sequence numbers, states missing in them, and the largest gap [periods].
    pub seq_gaps: usize,
    pub lost_states: u64,
    pub largest_gap: u64,
    /// Joints that reported a limit flag.
    pub limit_hits: Vec<LimitHits>,
}

/// The kinematic DMP's reproduction of the trimmed recording.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FitSummary {
    /// Per joint [rad].
    pub rmse: Vec<f64>,
    pub max_error: Vec<f64>,
    pub worst_rmse: f64,
    pub worst_max_error: f64,
    pub n_basis: usize,
}

/// What the recorder replies on stop (and stores as the demonstration's metadata).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DemonstrationStats {
    pub name: String,
    pub source: Option<Source>,
    /// The MCAP file, relative to the data directory.
    pub recording: String,
    pub dof: usize,
    /// States recorded, and states kept after trimming.
    pub raw_samples: usize,
    pub samples: usize,
    /// Duration of the trimmed demonstration [s].
    pub duration: f64,
    /// Robot time of the first and last kept sample [s], and the seqs.
    pub start_time: f64,
    pub end_time: f64,
    pub start_seq: u64,
    pub end_seq: u64,
    /// Trimming's rest tolerance [rad] and margin [s] used.
    pub rest_tolerance: f64,
    pub trim_margin: f64,
    pub fit: FitSummary,
    pub checks: Checks,
    pub warnings: Vec<String>,
    /// Whether the database stored it (set by the node).
    #[serde(default)]
    pub stored: bool,
}
