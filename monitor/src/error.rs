//! The monitor's one error type; every message says what was wrong and what would be right.

/// Why the monitor could not start or finish.
#[derive(Debug, thiserror::Error)]
pub enum MonitorError {
    /// The Rerun sink could not be opened (file not writable, no `rerun` binary on PATH, bad address).
    #[error("rerun {sink}: {reason}")]
    Sink { sink: String, reason: String },
    #[error("bad flag: {0}")]
    Flag(String),
    #[error("zenoh: {0}")]
    Zenoh(String),
    #[error("the logging thread: {0}")]
    Thread(String),
}
