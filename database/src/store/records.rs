//! The records the store holds, as the API sees them. JSON columns are `serde_json::Value`; timestamps are
//! milliseconds since the Unix epoch (UTC).

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::error::{Error, RecordKind, Result};

/// What a put does when a record with the same name exists.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum WriteMode {
    /// Fail with `Error::AlreadyExists` (the default).
    #[default]
    Create,
    /// Replace it (its creation time is kept; `updated_unix_ms` changes).
    Overwrite,
}

/// A demonstration to store.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewDemonstration {
    pub name: String,
    /// Free JSON: duration, samples, fit error, source, …
    pub metadata: Value,
    /// Path of its MCAP recording relative to the data directory (e.g. `recordings/reach-1.mcap`).
    pub recording: Option<String>,
    /// The kinematic DMP in the `primitives` crate's serde form (stored as opaque JSON text).
    pub kinematic_dmp: Value,
}

/// A stored demonstration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DemonstrationRecord {
    pub name: String,
    pub created_unix_ms: i64,
    pub updated_unix_ms: i64,
    pub metadata: Value,
    pub recording: Option<String>,
    pub kinematic_dmp: Value,
}

/// Where a CMP came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Provenance {
    /// Learned from a demonstration (eq. 13 torque DMPs on its kinematic DMP).
    Demonstrated { demonstration: String },
    /// Synthesized by the planner from a path in a level's transition graph (eq. 19).
    Synthesized {
        /// The node path (as the planner records it, e.g. node ids).
        path: Vec<Value>,
        level: u32,
        from: Value,
        to: Value,
    },
}

/// The two kinds of [`Provenance`], for filters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ProvenanceKind {
    Demonstrated,
    Synthesized,
}

impl ProvenanceKind {
    pub fn as_str(self) -> &'static str {
        match self {
            ProvenanceKind::Demonstrated => "demonstrated",
            ProvenanceKind::Synthesized => "synthesized",
        }
    }
}

impl Provenance {
    pub fn kind(&self) -> ProvenanceKind {
        match self {
            Provenance::Demonstrated { .. } => ProvenanceKind::Demonstrated,
            Provenance::Synthesized { .. } => ProvenanceKind::Synthesized,
        }
    }
}

/// A CMP to store.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewCmp {
    pub name: String,
    pub provenance: Provenance,
    /// The CMP in the `primitives` crate's serde form (opaque JSON).
    pub body: Value,
    /// The κ its torque DMPs were learned for (finite, > 0, each once).
    pub time_scales: Vec<f64>,
    /// Fit report (reproduction errors, …) as JSON.
    pub fit_report: Value,
}

/// A stored CMP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CmpRecord {
    pub name: String,
    /// Store-wide increasing number, new on every write of this CMP.
    pub revision: i64,
    pub created_unix_ms: i64,
    pub updated_unix_ms: i64,
    pub provenance: Provenance,
    pub body: Value,
    pub time_scales: Vec<f64>,
    pub fit_report: Value,
}

/// A CMP name and the revision a motion database was built from.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct CmpRevision {
    pub name: String,
    pub revision: i64,
}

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

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "status", content = "reason", rename_all = "snake_case")]
pub enum RunOutcome {
    Completed,
    /// Aborted, with the reason (watchdog, limit, user, …).
    Aborted(String),
}

/// A run to record.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NewRun {
    pub cmp: String,
    pub controller: Controller,
    pub time_scale: f64,
    pub outcome: RunOutcome,
    /// Tracking statistics (eq. 20 errors, …) as JSON.
    pub tracking: Value,
    /// MCAP recording, relative to the data directory.
    pub recording: Option<String>,
    pub started_unix_ms: i64,
    pub finished_unix_ms: i64,
}

/// A stored run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    pub id: i64,
    pub cmp: String,
    pub controller: Controller,
    pub time_scale: f64,
    pub outcome: RunOutcome,
    pub tracking: Value,
    pub recording: Option<String>,
    pub started_unix_ms: i64,
    pub finished_unix_ms: i64,
}

/// Lifecycle of a motion-database build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BuildStatus {
    Building,
    Ready,
    Failed,
}

impl BuildStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            BuildStatus::Building => "building",
            BuildStatus::Ready => "ready",
            BuildStatus::Failed => "failed",
        }
    }

    pub(crate) fn parse(s: &str) -> Option<Self> {
        [BuildStatus::Building, BuildStatus::Ready, BuildStatus::Failed].into_iter().find(|b| b.as_str() == s)
    }
}

/// A motion database (or a build job for one) to store.
#[derive(Debug, Clone, PartialEq)]
pub struct NewMotionDatabase {
    /// Build parameters as JSON (`BuildParameters` serialized).
    pub parameters: Value,
    pub status: BuildStatus,
    /// The CMPs (with revisions) it is built from; see `Store::cmp_set`.
    pub cmp_set: Vec<CmpRevision>,
    /// `MotionDatabase::to_bytes()` once built.
    pub data: Option<Vec<u8>>,
    pub error: Option<String>,
}

/// A stored motion database without its data (for lists).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionDatabaseSummary {
    pub id: i64,
    pub created_unix_ms: i64,
    pub updated_unix_ms: i64,
    pub status: BuildStatus,
    pub error: Option<String>,
    pub parameters: Value,
    pub cmp_set: Vec<CmpRevision>,
    /// Format version of `data` (`motion_db::codec::FORMAT_VERSION`), if present.
    pub format_version: Option<u32>,
    pub data_bytes: Option<u64>,
}

/// A stored motion database with its serialized data.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionDatabaseRecord {
    pub summary: MotionDatabaseSummary,
    pub data: Option<Vec<u8>>,
}

/// How the CMP library has changed since a motion database was built.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Staleness {
    pub added: Vec<String>,
    pub removed: Vec<String>,
    /// Same name, newer revision.
    pub changed: Vec<String>,
}

impl Staleness {
    pub fn is_stale(&self) -> bool {
        !(self.added.is_empty() && self.removed.is_empty() && self.changed.is_empty())
    }
}

/// Filter for `list_demonstrations`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct DemonstrationFilter {
    pub name_prefix: Option<String>,
}

/// Filter for `list_cmps`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct CmpFilter {
    pub kind: Option<ProvenanceKind>,
    /// Only CMPs demonstrated from this demonstration.
    pub demonstration: Option<String>,
    pub name_prefix: Option<String>,
}

/// Filter for `list_runs`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RunFilter {
    pub cmp: Option<String>,
    pub controller: Option<Controller>,
    /// `Some(true)`: completed only; `Some(false)`: aborted only.
    pub completed: Option<bool>,
    pub time_scale: Option<f64>,
}

/// Filter for `list_motion_databases`.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct MotionDatabaseFilter {
    pub status: Option<BuildStatus>,
}

const NAME_RULE: &str =
    "1 to 128 characters: ASCII letters, digits, '_', '-' and '.', starting with a letter, \
                         digit or '_' (names are used in zenoh keys and file names)";

/// Checks a demonstration or CMP name.
pub fn validate_name(kind: RecordKind, name: &str) -> Result<()> {
    let bad = |reason: String| Err(Error::InvalidName { kind, name: name.to_owned(), reason });
    if name.is_empty() || name.len() > 128 {
        return bad(format!("it has {} bytes; expected {NAME_RULE}", name.len()));
    }
    let first = name.as_bytes()[0];
    if !(first.is_ascii_alphanumeric() || first == b'_') {
        return bad(format!("it starts with {:?}; expected {NAME_RULE}", first as char));
    }
    if let Some(c) = name.chars().find(|c| !(c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))) {
        return bad(format!("it contains {c:?}; expected {NAME_RULE}"));
    }
    Ok(())
}

/// Checks a recording reference: a relative path inside the data directory.
pub fn validate_recording(field: &'static str, recording: &Option<String>) -> Result<()> {
    let Some(r) = recording else { return Ok(()) };
    let path = std::path::Path::new(r);
    let escapes = path.components().any(|c| !matches!(c, std::path::Component::Normal(_)));
    if r.is_empty() || path.is_absolute() || escapes {
        return Err(Error::InvalidValue {
            field,
            value: format!("{r:?}"),
            expected: "a relative path inside the data directory without '..' (e.g. \"recordings/x.mcap\")"
                .into(),
        });
    }
    Ok(())
}

/// Checks a list of κ.
pub fn validate_time_scales(time_scales: &[f64]) -> Result<()> {
    let mut sorted = time_scales.to_vec();
    sorted.sort_by(f64::total_cmp);
    if sorted.iter().any(|k| !(k.is_finite() && *k > 0.0)) || sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(Error::InvalidValue {
            field: "time_scales",
            value: format!("{time_scales:?}"),
            expected: "distinct finite κ > 0, e.g. [1.0, 2.0, 3.0]".into(),
        });
    }
    Ok(())
}
