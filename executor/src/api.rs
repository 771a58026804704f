//! The executor's keys and payloads (JSON), under `reach/executor/{robot}/`:
//!
//! | leaf | kind | body / parameters | reply |
//! |---|---|---|---|
//! | `run` | queryable | [`RunRequest`] | [`RunJob`] (status `running`), or an error |
//! | `status` | queryable | `?job=N` (default: the newest), `;samples=true` to include every period | [`RunJob`] |
//! | `cancel` | queryable | `?job=N` | [`RunJob`] |
//! | `tracking` | publication, CDR | — | `reach_msgs/msg/TrackingSample`, ≤ 100 Hz while a run moves |
//!
//! Errors are `protocol::msg::ErrorReply` with kinds `bad_request` (malformed body, bad option),
//! `unknown_id` (unknown CMP or job), `not_learned` (κ has no torque DMP for C_low + τ_ff; the error lists
//! the learned κ), `busy` (a run is in progress: one process commands the robot at a time) and
//! `unavailable` (robot or database not answering).

use serde::{Deserialize, Serialize};

use crate::controller::Controller;
use crate::run::{Outcome, RunOptions, RunSamples};
use crate::tracking::TrackingSummary;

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

/// Where a job is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Moving to the start or executing.
    Running,
    /// The movement ran to its end.
    Completed,
    /// Stopped early by a fault (limit, error bound, robot gone) or on request; `outcome` says why.
    Aborted,
    /// Could not start or not be stored; `error` says why.
    Failed,
}

impl JobStatus {
    pub fn is_done(self) -> bool {
        self != JobStatus::Running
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
    pub outcome: Option<Outcome>,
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
