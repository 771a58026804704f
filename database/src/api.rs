//! The database's wire contract: the leaves under `reach/db/`, and the JSON bodies and replies of its
//! queryables (documented in `docs/protocol.md`). Record types are the store's own ([`crate::store`]).

use serde::{Deserialize, Serialize};

use crate::motion_db::{BuildParameters, BuildStatistics, Representative};
use crate::store::{
    BuildStatus, DemonstrationRecord, MotionDatabaseSummary, NewCmp, NewDemonstration, Staleness,
};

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
    pub statistics: Option<BuildStatistics>,
    /// Wall-clock build time [s] once finished.
    pub build_seconds: Option<f64>,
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

pub(crate) fn representative_name(r: Representative) -> &'static str {
    match r {
        Representative::Mean => "mean",
        Representative::Start { .. } => "start",
        Representative::Final { .. } => "final",
        Representative::StartAndFinal { .. } => "start_and_final",
    }
}
