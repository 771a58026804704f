//! The protocol crate's one error type.

/// What can go wrong building keys, encoding, decoding or opening a session.
#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    #[error("invalid key expression part: {0}")]
    InvalidKey(String),
    #[error("malformed {type_name} payload: {reason}")]
    Decode { type_name: &'static str, reason: String },
    #[error("unexpected encoding {found:?} for {type_name}; expected {expected:?}")]
    Encoding { type_name: &'static str, found: String, expected: String },
    #[error("invalid {type_name}: {reason}")]
    Invalid { type_name: &'static str, reason: String },
    #[error("zenoh configuration: {0}")]
    Config(String),
    #[error("zenoh: {0}")]
    Zenoh(String),
}

impl ProtocolError {
    pub(crate) fn decode(type_name: &'static str, reason: impl Into<String>) -> Self {
        Self::Decode { type_name, reason: reason.into() }
    }
    pub fn invalid(type_name: &'static str, reason: impl Into<String>) -> Self {
        Self::Invalid { type_name, reason: reason.into() }
    }
}

impl From<zenoh::Error> for ProtocolError {
    fn from(e: zenoh::Error) -> Self {
        Self::Zenoh(e.to_string())
    }
}
