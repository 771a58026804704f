//! Message types, one file per family. High-rate stream types implement [`crate::codec::CdrMessage`];
//! query payloads and replies are plain serde types carried as JSON.

pub mod bounds;
pub mod db;
pub mod executor;
pub mod human;
pub mod learner;
pub mod planner;
pub mod robot;
pub mod teach;

use serde::{Deserialize, Serialize};

/// The JSON body of every error reply (`reply_err`) on every queryable of reach.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorReply {
    /// A stable, machine-readable kind: one of [`kind`].
    pub kind: String,
    /// What was wrong, with the offending value, and what would be right.
    pub error: String,
}

impl ErrorReply {
    pub fn new(kind: &str, error: impl Into<String>) -> Self {
        Self { kind: kind.into(), error: error.into() }
    }
}

impl std::fmt::Display for ErrorReply {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}: {}", self.kind, self.error)
    }
}

/// Where a job (an executor run, a learning job) is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JobStatus {
    /// Under way (a run moving to its start or executing; a learning job running its C_high runs).
    Running,
    /// Ran to its end.
    Completed,
    /// Stopped early by a fault (limit, error bound, robot gone) or on request; the job says why.
    Aborted,
    /// Could not start, failed on the way or could not be stored; `error` says why.
    Failed,
}

impl JobStatus {
    pub fn is_done(self) -> bool {
        self != JobStatus::Running
    }
}

/// Schema name of [`ErrorReply`] in its zenoh encoding.
pub const ERROR_SCHEMA: &str = "reach/Error";

/// Every [`ErrorReply::kind`] a reach stage answers with (`docs/protocol.md`, "Errors").
pub mod kind {
    /// The body or a parameter is malformed or out of its range; the message names the field.
    pub const BAD_REQUEST: &str = "bad_request";
    /// No record, job, demonstration or level of that name or id.
    pub const UNKNOWN_ID: &str = "unknown_id";
    /// A record of that name exists (and overwriting was not asked), or it is still in use.
    pub const CONFLICT: &str = "conflict";
    /// The stage is doing something that excludes the request (a run in progress, a locked store).
    pub const BUSY: &str = "busy";
    /// The CMP has no torque DMP for the κ asked (the message lists the learned κ).
    pub const NOT_LEARNED: &str = "not_learned";
    /// The planner found no acceptable path between the endpoints.
    pub const NO_PATH: &str = "no_path";
    /// A stage this request needs (robot, database, executor, motion database) does not answer or is not
    /// built.
    pub const UNAVAILABLE: &str = "unavailable";
    /// A stage took the request but did not answer within the timeout the caller asked for (it is there —
    /// its liveliness token may still be — but stopped, overloaded or stuck). Clients report it for the
    /// query itself ([`crate::query::QueryError::Timeout`]), and for a job that did not end within its limit.
    pub const TIMEOUT: &str = "timeout";
    /// The job ran and failed (a run that did not complete, a fit that did not converge).
    pub const FAILED: &str = "failed";
    /// The robot does not offer this (e.g. `reset` on a real robot).
    pub const UNSUPPORTED: &str = "unsupported";
    /// Another client holds the robot's commanding lease (the message names it).
    pub const LEASED: &str = "leased";
    /// A recording that does not read as a demonstration (teach recorder).
    pub const INVALID_RECORDING: &str = "invalid_recording";
    /// A bug or a corrupt store: the stage could not do what it should have.
    pub const INTERNAL: &str = "internal";
}

/// A field outside its documented range: the field, the value given and what would be right.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{field} = {value} is invalid: expected {expected}")]
pub struct FieldError {
    pub field: String,
    pub value: String,
    pub expected: String,
}

impl FieldError {
    pub fn new(field: &str, value: impl std::fmt::Display, expected: &str) -> Self {
        Self { field: field.into(), value: value.to_string(), expected: expected.into() }
    }

    /// `Ok` when `ok`, else the error for `field` = `value`.
    pub fn check(field: &str, value: impl std::fmt::Display, ok: bool, expected: &str) -> Result<(), Self> {
        if ok {
            Ok(())
        } else {
            Err(Self::new(field, value, expected))
        }
    }
}

impl From<FieldError> for ErrorReply {
    fn from(e: FieldError) -> Self {
        ErrorReply::new(kind::BAD_REQUEST, e.to_string())
    }
}
