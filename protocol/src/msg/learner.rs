//! The torque learner's contract, under `reach/learner/{robot}/` (paper section II-B, eq. 13): learn a
//! CMP's feed-forward torques at a set of κ from C_high runs through the executor, as a job.
//!
//! | leaf | kind | body / parameters | reply |
//! |---|---|---|---|
//! | `learn` | queryable | [`LearnRequest`] | [`LearnJob`] (status `running`), or an error |
//! | `status` | queryable | `?job=N` (default: the newest) | [`LearnJob`] |
//! | `cancel` | queryable | `?job=N` | [`LearnJob`] (the κ being run is cancelled at the executor) |
//!
//! Errors are [`crate::msg::ErrorReply`] with kinds `bad_request`, `unknown_id` (unknown CMP or job),
//! `busy` (a job is running: the learner drives the one robot through the executor, one job at a time)
//! and `unavailable`. A job that ran and failed has status `failed` and says why in `error`.

use primitives::FitReport;
use serde::{Deserialize, Serialize};

use crate::msg::executor::{Gains, RunOptions};
use crate::msg::JobStatus;

pub mod leaf {
    pub const LEARN: &str = "learn";
    pub const STATUS: &str = "status";
    pub const CANCEL: &str = "cancel";
}

pub mod schema {
    pub const LEARN_REQUEST: &str = "reach/LearnRequest";
    pub const LEARN_JOB: &str = "reach/LearnJob";
}

/// Which torque eq. 13 learns from a C_high run (`docs/feedforward.md`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Target {
    /// The torque the high-gain law commanded: the paper's method (default).
    #[default]
    Commanded,
    /// The commanded torque plus the damping torque C_low applies along the C_high run's motion: exact
    /// where a robot damps the measured velocity, a small correction where it damps the velocity error.
    LowGainCompensated,
}

impl Target {
    /// The name a report gives the method: `commanded` (the paper's) or `compensated`.
    pub fn label(self) -> &'static str {
        match self {
            Self::Commanded => "commanded",
            Self::LowGainCompensated => "compensated",
        }
    }
}

/// Body of `learn`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnRequest {
    /// The CMP (a demonstration's, or a synthesized one) whose torques to learn.
    pub cmp: String,
    /// Time multipliers κ to learn (default 1, 2, 3 as in the paper).
    #[serde(default = "default_kappas")]
    pub kappas: Vec<f64>,
    #[serde(default)]
    pub target: Target,
    /// Options of the C_high runs (gains: the C_low the torques are for is `high / low_ratio`).
    #[serde(default)]
    pub options: RunOptions,
    /// Basis functions of each torque DMP (default: as many as the kinematic DMP).
    #[serde(default)]
    pub n_basis: Option<usize>,
    /// Wall-time limit of each C_high run [s] (default 300).
    #[serde(default = "default_run_limit")]
    pub run_limit_s: f64,
    /// Learn from the C_high runs this learner already made of the CMP at these κ with the same options
    /// and the same kinematic DMP (it keeps the newest within [`KEPT_RUNS_BYTES`] in memory), instead of running the
    /// robot again: how one set of runs yields the torque of each [`Target`]. A κ without such a run fails
    /// the job with `bad_request`, naming it (default false).
    #[serde(default)]
    pub reuse_runs: bool,
}

/// The memory the C_high runs a learner keeps for [`LearnRequest::reuse_runs`] may take [bytes] (the
/// oldest dropped first). A run holds its samples at 1 kHz, 248 bytes a period for a 7-joint arm: 1.8 MB
/// for κ = 3 of a 2.4 s reach, 3.6 MB for the three κ. 256 MiB keeps a 20-movement library at κ = 1, 2, 3
/// (72 MB) whole, and ~70 movements of it.
pub const KEPT_RUNS_BYTES: usize = 256 << 20;

/// The paper's κ = 1, 2, 3.
pub fn default_kappas() -> Vec<f64> {
    vec![1.0, 2.0, 3.0]
}

fn default_run_limit() -> f64 {
    300.0
}

impl LearnRequest {
    /// A request for `cmp` at `kappas` with every other field at its default.
    pub fn new(cmp: impl Into<String>, kappas: Vec<f64>) -> Self {
        Self {
            cmp: cmp.into(),
            kappas,
            target: Target::default(),
            options: RunOptions::default(),
            n_basis: None,
            run_limit_s: default_run_limit(),
            reuse_runs: false,
        }
    }
}

/// An empty request (no CMP named): what an absent body decodes to, refused by the learner.
impl Default for LearnRequest {
    fn default() -> Self {
        Self::new("", default_kappas())
    }
}

/// What was learned at one κ.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct KappaReport {
    pub kappa: f64,
    /// The executor job and database run of the C_high execution.
    pub job: u64,
    pub run_id: Option<i64>,
    /// The run was one an earlier job made ([`LearnRequest::reuse_runs`]), not run again for this one.
    #[serde(default)]
    pub reused: bool,
    /// Σ of Table I's means of that C_high run [1e-5 rad²].
    pub high_sum_mean: f64,
    /// Samples the torque DMP was fitted on.
    pub samples: usize,
    /// Reproduction of the torque signal by the torque DMP [N·m].
    pub fit: FitReport,
}

/// The learner's result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnReport {
    pub cmp: String,
    /// The CMP's revision in the database after storing.
    pub revision: i64,
    /// Every κ the CMP now has a torque DMP for.
    pub learned_kappas: Vec<f64>,
    pub target: Target,
    pub gains: Gains,
    pub kappas: Vec<KappaReport>,
}

/// A learning job: reply of `learn`, `status` and `cancel`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LearnJob {
    pub job: u64,
    pub status: JobStatus,
    pub cmp: String,
    /// The κ asked for, in order.
    pub kappas: Vec<f64>,
    /// κ learned so far (each a C_high run and a torque fit); `kappas.len()` once completed.
    pub progress: usize,
    /// The κ whose C_high run is under way.
    pub current_kappa: Option<f64>,
    /// Each κ's report as it finishes.
    pub learned: Vec<KappaReport>,
    /// The whole report once completed (the CMP stored with its torques).
    pub report: Option<LearnReport>,
    pub error: Option<String>,
}
