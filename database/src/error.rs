//! The crate's one error type.
//!
//! Every message names the offending value and says what would have been right, so that an error that
//! travels over zenoh to a user (or a Python client) is actionable on its own.

use std::path::PathBuf;

/// The kind of record a store error is about (used in `NotFound`, `AlreadyExists`, ...).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RecordKind {
    Demonstration,
    Cmp,
    Run,
    RunStream,
    MotionDatabase,
}

impl std::fmt::Display for RecordKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            RecordKind::Demonstration => "demonstration",
            RecordKind::Cmp => "CMP",
            RecordKind::Run => "run",
            RecordKind::RunStream => "run stream",
            RecordKind::MotionDatabase => "motion database",
        })
    }
}

/// Everything that can go wrong in this crate.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Building, decoding or querying the motion database.
    #[error(transparent)]
    Motion(#[from] motion_db::Error),

    // ----- store -----
    #[error("{kind} {name:?} not found")]
    NotFound { kind: RecordKind, name: String },

    #[error(
        "{kind} {name:?} already exists: choose another name, or write with WriteMode::Overwrite to replace it"
    )]
    AlreadyExists { kind: RecordKind, name: String },

    #[error("{kind} {name:?} is still used by {used_by}: delete those first")]
    InUse { kind: RecordKind, name: String, used_by: String },

    #[error(
        "CMP {name:?} is a taught movement's: a synthesized CMP cannot replace it (name the plan otherwise)"
    )]
    TaughtName { name: String },

    #[error(
        "run stream {stream} is closed: the database stored it as run {run} when its executor seemed lost; \
         finish it with run/finish to replace that run with the executor's account"
    )]
    StreamClosed { stream: i64, run: i64 },

    #[error("{kind} name {name:?} is invalid: {reason}")]
    InvalidName { kind: RecordKind, name: String, reason: String },

    #[error("{field} = {value} is invalid: expected {expected}")]
    InvalidValue { field: &'static str, value: String, expected: String },

    #[error(
        "{path}: not a usable reach store ({detail}); the file was left untouched — move it away or \
         restore a backup"
    )]
    CorruptStore { path: PathBuf, detail: String },

    #[error(
        "{path}: schema version {found} is newer than this program supports ({supported}); the file was \
         left untouched — use a newer reach"
    )]
    NewerSchema { path: PathBuf, found: i64, supported: i64 },

    #[error(
        "{path}: the store stayed locked by another writer for longer than the busy timeout of {timeout_ms} ms; \
         retry, or raise StoreOptions::busy_timeout"
    )]
    Busy { path: PathBuf, timeout_ms: u128 },

    #[error("{path}: {source}")]
    Sqlite {
        path: PathBuf,
        #[source]
        source: rusqlite::Error,
    },

    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
