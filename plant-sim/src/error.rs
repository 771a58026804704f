//! The errors of plant-sim, one enum per area: building the robot model ([`ModelError`]), configuring or
//! creating the plant ([`PlantError`]) and what clients send to a running plant ([`CommandError`]).
//! Every message says what was wrong, with the offending value, and what would be right.

use std::path::PathBuf;

use protocol::msg::robot::{CommandKind, RobotMode};

/// The URDF could not be turned into a robot model.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("cannot read URDF {}: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Not well-formed XML (roxmltree's message carries the position).
    #[error("malformed URDF XML at line {line}, column {column}: {message}")]
    Xml { line: u32, column: u32, message: String },
    /// An element is missing something or has a bad value. `element` names it, e.g. `joint "joint_3"`.
    #[error("{element}: {message} (line {line})")]
    Element { element: String, message: String, line: u32 },
    #[error(
        "joint \"{joint}\" of type \"{kind}\" is not supported (reach models serial chains of revolute joints) \
         (line {line})"
    )]
    UnsupportedJoint { joint: String, kind: String, line: u32 },
    #[error("link \"{link}\" has two child joints (\"{first}\", \"{second}\"); reach needs a serial chain")]
    Branch { link: String, first: String, second: String },
    #[error("link \"{link}\" is the child of two joints (\"{first}\", \"{second}\"); a URDF is a tree")]
    TwoParents { link: String, first: String, second: String },
    #[error("link \"{link}\" referenced by joint \"{joint}\" is not defined")]
    UndefinedLink { link: String, joint: String },
    #[error("{kind} \"{name}\" is defined twice; names must be unique")]
    Duplicate { kind: &'static str, name: String },
    #[error(
        "the URDF has {} root links ({}); reach needs exactly one (every other link the child of a joint)",
        roots.len(),
        roots.join(", ")
    )]
    Roots { roots: Vec<String> },
    #[error(
        "link \"{link}\" is not connected to the chain from the root link \"{root}\" (a cycle of joints?)"
    )]
    Unconnected { link: String, root: String },
    #[error(
        "the URDF has no revolute or continuous joint: reach needs a serial chain of at least one movable joint"
    )]
    EmptyChain,
    /// A change to a built model (armature, tool mass, gravity) with a bad value.
    #[error("{what}: {message}")]
    Parameter { what: String, message: String },
}

/// The plant could not be configured or created.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    #[error(transparent)]
    Model(#[from] ModelError),
    /// A setting is invalid for this robot. `setting` names it with its flag, e.g. `viscous (--viscous)`.
    #[error("{setting}: {message}")]
    Setting { setting: String, message: String },
}

impl PlantError {
    pub(crate) fn setting(setting: &str, message: impl Into<String>) -> Self {
        Self::Setting { setting: setting.to_string(), message: message.into() }
    }
}

/// A command, disturbance or reset the plant refused. The plant keeps running with what was in effect.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CommandError {
    #[error("`{field}` has {len} entries; expected {expected} (one per joint)")]
    Length { field: &'static str, len: usize, expected: usize },
    #[error("`{field}` must be empty in a {kind} command (it has {len} entries)")]
    NotEmpty { field: &'static str, kind: &'static str, len: usize },
    #[error("`{field}`[{joint}] is {value}; expected a finite number")]
    NotFinite { field: &'static str, joint: usize, value: f64 },
    #[error("`{field}`[{joint}] = {value} is outside [{min}, {max}]{unit}")]
    OutOfRange { field: &'static str, joint: usize, value: f64, min: f64, max: f64, unit: &'static str },
    #[error("`{field}` = {value}: {expected}")]
    BadValue { field: &'static str, value: f64, expected: &'static str },
    #[error(
        "{} command while the robot is in {} mode; {} (switch modes on the mode key)",
        kind_name(*kind),
        mode.as_str(),
        mode_hint(*kind)
    )]
    WrongMode { kind: CommandKind, mode: RobotMode },
}

fn kind_name(kind: CommandKind) -> &'static str {
    match kind {
        CommandKind::Impedance => "an impedance",
        CommandKind::Torque => "a torque",
        CommandKind::Step => "a step",
    }
}

fn mode_hint(kind: CommandKind) -> &'static str {
    match kind {
        CommandKind::Impedance => "impedance commands need impedance mode",
        CommandKind::Torque => "torque commands need torque mode",
        CommandKind::Step => "step commands are accepted in every mode",
    }
}
