//! The database's contract, under `reach/db/`: the leaves of its queryables, the JSON schema names, the
//! records it keeps (demonstrations, CMPs, runs, motion-database builds) and the bodies and replies of its
//! queries. `docs/protocol.md` documents each; the database process maps these types to its SQLite rows.

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::msg::executor::{Controller, RunOutcome, RunSamples};
use crate::msg::FieldError;

/// Leaves under `reach/db/` (each a queryable).
pub mod leaf {
    pub const DEMONSTRATION_PUT: &str = "demonstration/put";
    pub const DEMONSTRATION_GET: &str = "demonstration/get";
    pub const DEMONSTRATION_LIST: &str = "demonstration/list";
    pub const DEMONSTRATION_DELETE: &str = "demonstration/delete";
    pub const CMP_PUT: &str = "cmp/put";
    pub const CMP_GET: &str = "cmp/get";
    pub const CMP_LIST: &str = "cmp/list";
    pub const CMP_DELETE: &str = "cmp/delete";
    pub const RUN_ADD: &str = "run/add";
    pub const RUN_GET: &str = "run/get";
    pub const RUN_LIST: &str = "run/list";
    pub const RUN_DELETE: &str = "run/delete";
    /// A run starting: the executor streams its samples while it runs ([`super::RunBegin`]).
    pub const RUN_BEGIN: &str = "run/begin";
    /// The next samples of a streamed run ([`super::RunChunk`]); an empty one is a heartbeat.
    pub const RUN_CHUNK: &str = "run/chunk";
    /// A streamed run ended: store it ([`super::FinishRun`]), as `run/add` would.
    pub const RUN_FINISH: &str = "run/finish";
    /// The samples of a run the database stored from its stream (its executor was lost).
    pub const RUN_SAMPLES: &str = "run/samples";
    pub const BUILD_START: &str = "build/start";
    pub const BUILD_STATUS: &str = "build/status";
    pub const BUILD_LIST: &str = "build/list";
    /// Publication: [`super::BuildProgressMessage`] after every level of a running build.
    pub const BUILD_PROGRESS: &str = "build/progress";
    pub const MOTION_INFO: &str = "motion/info";
    pub const MOTION_DATA: &str = "motion/data";
    pub const MOTION_LEVEL: &str = "motion/level";
    pub const MOTION_ENDPOINT: &str = "motion/endpoint";
    pub const MOTION_NEAREST: &str = "motion/nearest";
}

/// JSON schema names (the zenoh encoding's schema part).
pub mod schema {
    pub const DEMONSTRATION: &str = "reach/Demonstration";
    pub const DEMONSTRATIONS: &str = "reach/Demonstrations";
    pub const CMP: &str = "reach/Cmp";
    pub const CMPS: &str = "reach/Cmps";
    pub const RUN: &str = "reach/Run";
    pub const RUNS: &str = "reach/Runs";
    pub const RUN_BEGIN: &str = "reach/RunBegin";
    pub const RUN_STREAM: &str = "reach/RunStream";
    pub const RUN_CHUNK: &str = "reach/RunChunk";
    pub const RUN_CHUNK_ACK: &str = "reach/RunChunkAck";
    pub const RUN_FINISH: &str = "reach/FinishRun";
    pub const RUN_SAMPLES: &str = "reach/RunSamples";
    pub const DELETED: &str = "reach/Deleted";
    pub const BUILD_REQUEST: &str = "reach/BuildRequest";
    pub const BUILD_JOB: &str = "reach/BuildJob";
    pub const BUILD_JOBS: &str = "reach/BuildJobs";
    pub const BUILD_PROGRESS: &str = "reach/BuildProgress";
    pub const MOTION_INFO: &str = "reach/MotionInfo";
    /// Binary: `application/octet-stream;reach/MotionDatabase` (`MotionDatabase::to_bytes`).
    pub const MOTION_DATA: &str = "reach/MotionDatabase";
    pub const LEVEL: &str = "reach/Level";
    pub const NODE: &str = "reach/Node";
    pub const NEAREST_REQUEST: &str = "reach/NearestRequest";
}

/// Body of `demonstration/put`: the record, and whether to replace one of the same name.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PutDemonstration {
    #[serde(flatten)]
    pub record: NewDemonstration,
    #[serde(default)]
    pub overwrite: bool,
}

/// Body of `cmp/put`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PutCmp {
    #[serde(flatten)]
    pub record: NewCmp,
    #[serde(default)]
    pub overwrite: bool,
}

/// Reply of every `*/delete`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Deleted {
    pub kind: String,
    pub name: String,
}

/// Reply of `demonstration/list`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Demonstrations {
    pub demonstrations: Vec<DemonstrationRecord>,
}

/// Body of `build/start` (every field optional; defaults as documented on [`BuildParameters`]).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct BuildRequest {
    #[serde(flatten)]
    pub parameters: BuildParameters,
    /// Also put synthesized CMPs into the database (default: demonstrated CMPs only, as in the paper).
    pub include_synthesized: bool,
}

/// A build job's state: reply of `build/start` and `build/status?job=ID`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildJob {
    pub job: i64,
    pub status: BuildStatus,
    /// Levels done so far (running), or all levels (ready).
    pub levels_done: usize,
    pub error: Option<String>,
    /// CMPs the build used and the κ of the torques it associated.
    pub cmps: Vec<String>,
    pub time_scales: Vec<f64>,
    /// CMPs of the library the build did not use, each with why (e.g. no torques learned yet).
    #[serde(default)]
    pub left_out: Vec<LeftOutCmp>,
    pub statistics: Option<BuildStatistics>,
    /// Wall-clock build time [s] once finished.
    pub build_seconds: Option<f64>,
}

/// A CMP a build left out.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct LeftOutCmp {
    pub name: String,
    pub reason: String,
}

/// Published on `build/progress` after every level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildProgressMessage {
    pub job: i64,
    pub level: usize,
    pub nodes: usize,
    pub tree_nodes: usize,
}

/// Reply of `build/list`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildJobs {
    pub builds: Vec<MotionDatabaseSummary>,
}

/// Reply of `motion/info`: the motion database queries answer from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MotionInfo {
    /// Id of the build (also `build/status?job=`).
    pub id: i64,
    pub dof: usize,
    pub levels: usize,
    pub samples: usize,
    pub time_scales: Vec<f64>,
    pub demonstrations: Vec<String>,
    pub parameters: BuildParameters,
    pub statistics: BuildStatistics,
    /// CMPs added, removed or changed since this build (a rebuild is pending or needed when non-empty).
    pub staleness: Staleness,
}

/// A node as the queries report it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeReply {
    /// Index within its level (what edges refer to).
    pub index: usize,
    /// Id in the binary tree (stable across levels for a stopped node).
    pub id: u32,
    /// n_k.
    pub samples: usize,
    /// d_k (eq. 17).
    pub mean_distance: f64,
    /// The mean state, or the exact start/final state where the node holds exactly one (eq. 16 layout).
    pub state: Vec<f64>,
    /// `mean`, `start`, `final` or `start_and_final`.
    pub representative: String,
    /// Names of the demonstrations that visit the node.
    pub demonstrations: Vec<String>,
    /// Per κ (same order as `time_scales` of `motion/info`): mean feed-forward torque and mean duration t_d.
    pub mean_torque: Vec<Vec<f64>>,
    pub mean_duration_s: Vec<f64>,
}

/// An edge of a level's transition graph (eq. 18).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EdgeReply {
    pub from: usize,
    pub to: usize,
    pub count: u32,
    pub probability: f64,
}

/// Reply of `motion/level?level=L`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LevelReply {
    pub level: usize,
    pub time_scales: Vec<f64>,
    pub nodes: Vec<NodeReply>,
    pub edges: Vec<EdgeReply>,
}

/// Body of `motion/nearest?level=L`: a state vector in the eq. 16 layout [q1, q̇1, …], or joint positions
/// only (then velocities are taken as zero).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NearestRequest {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub q: Option<Vec<f64>>,
}

/// Reply of `motion/endpoint` and `motion/nearest`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeAt {
    pub level: usize,
    pub node: NodeReply,
    /// Euclidean distance from the query state (nearest), 0 for an endpoint.
    pub distance: f64,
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

/// How often an executor streaming a run sends a chunk when it has no new rows (a heartbeat: the
/// database's stall check counts from the last chunk).
pub const STREAM_HEARTBEAT: std::time::Duration = std::time::Duration::from_millis(500);

/// Body of `run/begin`: a run is starting and its samples will follow in chunks, so that the database
/// can store it — as aborted, with the samples it received — if its executor is lost before the end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunBegin {
    /// The liveliness token of the executor process streaming it (`reach/alive/executor/{robot}`): when
    /// it disappears with the stream still open, the executor is lost.
    pub executor: String,
    pub cmp: String,
    pub controller: Controller,
    pub time_scale: f64,
    /// Joints of every sample row.
    pub dof: usize,
    /// What the run's `tracking` starts with (the executor's job, gains, push).
    pub tracking: Value,
    pub started_unix_ms: i64,
}

/// Reply of `run/begin`: the stream's id, for `run/chunk` and `run/finish`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunStream {
    pub stream: i64,
}

/// Body of `run/chunk`: rows `first_row..first_row + samples.len()` of the stream. Rows the database
/// already holds are skipped (a chunk sent again after a lost reply is harmless); a gap is refused.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunChunk {
    pub stream: i64,
    pub first_row: u64,
    pub samples: RunSamples,
}

/// Reply of `run/chunk`: the rows the database holds (durably: the reply follows the commit).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunChunkAck {
    pub stream: i64,
    pub rows: u64,
}

/// Body of `run/finish`: the run as `run/add` takes it; the stream's samples are dropped (the run's
/// recording holds them). If the database had already stored the stream as an aborted run (its executor
/// seemed lost), that run is replaced by this one, keeping its id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FinishRun {
    pub stream: i64,
    pub run: NewRun,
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

    pub fn parse(s: &str) -> Option<Self> {
        [BuildStatus::Building, BuildStatus::Ready, BuildStatus::Failed].into_iter().find(|b| b.as_str() == s)
    }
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

/// Parameters of a build. All fields have defaults (`BuildParameters::default()`, and missing JSON fields).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BuildParameters {
    /// Δ, seconds between consecutive state samples at κ = 1; a sample lasts κ·Δ at time scale κ.
    pub sampling_interval_s: f64,
    /// A node stops splitting when its d_k (eq. 17, mean Euclidean distance to its centroid in the
    /// clustering state, see `velocity_scale_s`) is below this. Default 0.05: a deepest-level node then
    /// spans roughly 4·d_k ≈ 0.2 of state-space arc length, and demonstrations passing within a few
    /// hundredths of each other share nodes, which is what connects them.
    pub split_threshold: f64,
    /// s [s], the weight of the velocities in the clustering state `[q1, s q̇1, …]`: a velocity difference
    /// counts as the position difference it makes in s seconds. Default 0.125 (eq. 16 as printed is 1):
    /// movements that cross share nodes, the same stretch passed the other way does not (the figures are
    /// in `docs/protocol.md`, the motion database).
    pub velocity_scale_s: f64,
    /// Cap on Lloyd iterations per 2-means split (the last assignment is kept when it is reached; the
    /// build statistics count such splits). Default 100; typical splits converge in 5-30.
    pub max_kmeans_iterations: u32,
    /// Cap on the number of levels (root = 1). Nodes still above the threshold there stop with
    /// `StopReason::LevelLimit`. Default 64; at most 1000.
    pub max_levels: u32,
}

impl Default for BuildParameters {
    fn default() -> Self {
        BuildParameters {
            sampling_interval_s: 0.01,
            split_threshold: 0.05,
            velocity_scale_s: 0.125,
            max_kmeans_iterations: 100,
            max_levels: 64,
        }
    }
}

impl BuildParameters {
    /// Checks every field, naming the first bad one.
    pub fn validate(&self) -> Result<(), FieldError> {
        FieldError::check(
            "sampling_interval_s",
            self.sampling_interval_s,
            (1e-4..=1.0).contains(&self.sampling_interval_s),
            "an interval in [1e-4, 1] s (e.g. 0.01; the robot's period is 1e-3, and beyond 1 s a reach is a \
             few samples)",
        )?;
        FieldError::check(
            "split_threshold",
            self.split_threshold,
            (0.0..=100.0).contains(&self.split_threshold),
            "a distance in [0, 100] (e.g. 0.05; a whole arm's state space spans ~10)",
        )?;
        FieldError::check(
            "velocity_scale_s",
            self.velocity_scale_s,
            (1e-3..=10.0).contains(&self.velocity_scale_s),
            "a time in [0.001, 10] s (e.g. 0.125; 1 is eq. 16 as printed)",
        )?;
        FieldError::check(
            "max_kmeans_iterations",
            self.max_kmeans_iterations,
            (1..=10_000).contains(&self.max_kmeans_iterations),
            "1..=10000 (e.g. 100)",
        )?;
        FieldError::check(
            "max_levels",
            self.max_levels,
            (1..=1000).contains(&self.max_levels),
            "1..=1000 (e.g. 64)",
        )
    }
}

/// Figures about a finished build.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BuildStatistics {
    pub samples: usize,
    pub levels: usize,
    /// Distinct tree nodes (stopped nodes extended downwards count once).
    pub tree_nodes: usize,
    pub nodes_per_level: Vec<usize>,
    pub edges_per_level: Vec<usize>,
    pub splits: usize,
    /// Splits whose 2-means hit `max_kmeans_iterations` before converging.
    pub unconverged_splits: usize,
    pub max_kmeans_iterations_used: u32,
    pub stopped_below_threshold: usize,
    pub stopped_indivisible: usize,
    pub stopped_at_level_limit: usize,
}
