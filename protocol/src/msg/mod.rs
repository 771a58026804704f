//! Message types, one file per family. High-rate stream types implement [`crate::codec::CdrMessage`];
//! query payloads and replies are plain serde types carried as JSON.

pub mod executor;
pub mod robot;

use serde::{Deserialize, Serialize};

/// The JSON body of every error reply (`reply_err`) on every queryable of reach.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ErrorReply {
    /// A stable, machine-readable kind, e.g. `bad_request`, `unknown_id`, `unsupported`, `busy`.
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

/// Schema name of [`ErrorReply`] in its zenoh encoding.
pub const ERROR_SCHEMA: &str = "reach/Error";
