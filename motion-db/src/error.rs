//! The crate's one error type.
//!
//! Every message names the offending value and says what would have been right, so that an error that
//! travels over zenoh to a user (or a Python client) is actionable on its own.

/// Everything that can go wrong building, querying or decoding a motion database.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    // ----- motion database: input -----
    #[error("the motion library is empty: give at least one demonstration with at least one sample")]
    EmptyLibrary,

    #[error(
        "no CMP has learned torques yet ({names}): a motion database associates torques with its nodes; \
         learn them first (torque-learner learn --cmp <name>)"
    )]
    NothingLearned { names: String },

    #[error(
        "the learned CMPs share no time multiplier κ ({learned}): learn them at a common κ (e.g. 1, 2, 3)"
    )]
    NoCommonTimeScale { learned: String },

    #[error("demonstration {demonstration:?} has no samples: every demonstration needs at least one state")]
    EmptyDemonstration { demonstration: String },

    #[error("demonstration {demonstration:?}: {what} has {found} values, expected {expected} ({rule})")]
    DimensionMismatch { demonstration: String, what: String, expected: usize, found: usize, rule: String },

    #[error(
        "demonstration {demonstration:?}: {what}[{index}] is {value}, expected a finite number \
         (NaN and infinities are not allowed)"
    )]
    NonFinite { demonstration: String, what: String, index: usize, value: f64 },

    #[error("two demonstrations are named {name:?}: demonstration names in a motion library must be unique")]
    DuplicateDemonstration { name: String },

    #[error("demonstration {demonstration:?}: time scale κ = {kappa} is invalid, expected a finite κ > 0")]
    InvalidTimeScale { demonstration: String, kappa: f64 },

    #[error(
        "demonstration {demonstration:?} has time scales {found:?} but the library has {expected:?}: \
         every demonstration needs feed-forward torques for exactly the same set of κ, each once"
    )]
    TimeScaleSetMismatch { demonstration: String, expected: Vec<f64>, found: Vec<f64> },

    #[error("time scale κ = {kappa} is not in this motion database; it knows κ ∈ {known:?}")]
    UnknownTimeScale { kappa: f64, known: Vec<f64> },

    #[error("build parameter {name} = {value} is invalid: expected {expected}")]
    InvalidParameter { name: &'static str, value: String, expected: &'static str },

    // ----- motion database: queries -----
    #[error("level {level} does not exist: this motion database has levels 1..={levels} (1 = the root)")]
    LevelOutOfRange { level: usize, levels: usize },

    #[error("node {node} does not exist: this motion database has nodes 0..{nodes}")]
    NodeOutOfRange { node: u32, nodes: usize },

    #[error("demonstration {name:?} is not in this motion database")]
    UnknownDemonstration { name: String },

    #[error("demonstration index {index} does not exist: this motion database has {count} demonstrations")]
    DemonstrationOutOfRange { index: usize, count: usize },

    #[error("query state has {found} values, expected {expected} (= 2 × {dof} joints, [q1, q̇1, …, qd, q̇d])")]
    StateDimension { expected: usize, found: usize, dof: usize },

    #[error("query state[{index}] is {value}, expected a finite number of magnitude ≤ 1e6 (rad, rad/s)")]
    NonFiniteQuery { index: usize, value: f64 },

    // ----- motion database: persistence -----
    #[error(
        "motion database format version {found} is not supported: this code reads version {supported} \
         (rebuild the motion database from the library)"
    )]
    UnsupportedFormatVersion { found: u32, supported: u32 },

    #[error("the serialized motion database is corrupt: {detail}")]
    CorruptMotionDatabase { detail: String },

    // ----- sampling CMPs -----
    #[error("{field} = {value} is invalid: expected {expected}")]
    InvalidValue { field: &'static str, value: String, expected: String },
}

/// `Result` with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
