//! The recorder's one error type; each variant maps to an error-reply kind (docs/protocol.md).

use protocol::recording::RecordingError;

/// What can go wrong recording, checking, importing or storing a demonstration.
#[derive(Debug, thiserror::Error)]
pub enum TeachError {
    /// The request is wrong (a bad name, stop without start, …): kind `bad_request`.
    #[error("{0}")]
    BadRequest(String),
    /// The recording cannot be a demonstration (too short, no motion, too many lost states): kind
    /// `invalid_recording`. The raw recording has still been written to MCAP.
    #[error("{0}")]
    InvalidRecording(String),
    /// A file to import is unreadable or malformed: kind `bad_request`.
    #[error("{0}")]
    Import(String),
    /// Reading or writing an MCAP file failed: kind `internal`.
    #[error(transparent)]
    Recording(#[from] RecordingError),
    /// Fitting the kinematic DMP failed: kind `invalid_recording`.
    #[error("fitting the kinematic DMP: {0}")]
    Fit(#[from] primitives::PrimitivesError),
}

impl TeachError {
    /// The error-reply kind of this error.
    pub fn kind(&self) -> &'static str {
        match self {
            Self::BadRequest(_) | Self::Import(_) => "bad_request",
            Self::InvalidRecording(_) | Self::Fit(_) => "invalid_recording",
            Self::Recording(_) => "internal",
        }
    }
}
