//! The crate's one error type.
//!
//! Every message names the offending value and says what would have been accepted.

/// Result alias used throughout the crate.
pub type Result<T, E = PrimitivesError> = std::result::Result<T, E>;

/// Everything that can go wrong when fitting, evaluating or loading movement primitives.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PrimitivesError {
    /// Too few samples to estimate derivatives or fit anything.
    #[error("trajectory too short: {got} samples, need at least {min}")]
    TooFewSamples { got: usize, min: usize },

    /// Number of time stamps and number of samples differ.
    #[error("{times} time stamps but {samples} samples; give one time stamp per sample")]
    LengthMismatch { times: usize, samples: usize },

    /// Time stamps must be strictly increasing (duplicates are rejected too).
    #[error(
        "time stamps must be strictly increasing: t[{index}] = {value} does not exceed t[{}] = {previous}",
        index - 1
    )]
    NonMonotonicTime { index: usize, previous: f64, value: f64 },

    /// A NaN or infinity where a finite number is required.
    #[error("{what} must be finite, got {value} at sample {index}, degree of freedom {dof}")]
    NonFinite { what: &'static str, index: usize, dof: usize, value: f64 },

    /// Number of degrees of freedom does not match.
    #[error("{what}: expected {expected} degrees of freedom, got {got}")]
    DofMismatch { what: String, expected: usize, got: usize },

    /// A trajectory needs at least one degree of freedom.
    #[error("samples have no degrees of freedom (empty rows); give at least one value per sample")]
    ZeroDof,

    /// A DMP needs at least one basis function.
    #[error("n_basis = 0: a DMP needs at least one basis function (the default is 50)")]
    ZeroBasis,

    /// A constant or parameter is outside its admissible range.
    #[error("invalid {name} = {value}: must be {expected}")]
    InvalidParameter { name: &'static str, value: f64, expected: &'static str },

    /// The ridge normal equations could not be factored.
    #[error(
        "ridge normal equations are not positive definite (lambda = {lambda}); use lambda > 0 \
         (e.g. 1e-8) or more samples per basis function"
    )]
    NotPositiveDefinite { lambda: f64 },

    /// The requested time multiplier κ has no torque DMP.
    #[error("no torque DMP for time_scale (kappa) = {kappa}; learned kappas: {learned:?}")]
    KappaNotLearned { kappa: f64, learned: Vec<f64> },

    /// A torque DMP whose phase cannot be shared with the kinematic DMP.
    #[error("torque DMP for kappa = {kappa} cannot share the kinematic phase: {reason}")]
    PhaseMismatch { kappa: f64, reason: String },

    /// Wall-clock torque data whose span does not fit κ·τ_dmp.
    #[error(
        "torque samples for kappa = {kappa} span {span} s, but kappa * duration = {expected} s \
         (accepted: within {tolerance_percent}%)"
    )]
    DurationMismatch { kappa: f64, span: f64, expected: f64, tolerance_percent: f64 },

    /// A serialized primitive written by a newer version of this crate.
    #[error(
        "{what} has format_version {found}, this build reads versions up to {supported}; \
         upgrade the primitives crate"
    )]
    UnsupportedFormatVersion { what: &'static str, found: u32, supported: u32 },

    /// A deserialized primitive is internally inconsistent.
    #[error("invalid serialized {what}: {reason}")]
    InvalidData { what: &'static str, reason: String },

    /// JSON (de)serialization failed.
    #[error("JSON: {0}")]
    Json(String),
}

impl From<serde_json::Error> for PrimitivesError {
    fn from(e: serde_json::Error) -> Self {
        Self::Json(e.to_string())
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(name: &'static str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(PrimitivesError::InvalidParameter { name, value, expected: "finite and > 0" })
    }
}

/// Checks a time multiplier κ (`time_scale`).
pub(crate) fn time_scale(value: f64) -> Result<f64> {
    positive("time_scale (kappa)", value)
}
