//! The robot model: URDF parsing ([`urdf`]), the serial chain with its inertial data ([`chain`]) and the
//! plant's settings and command-line flags ([`settings`]).

pub mod chain;
pub mod settings;
pub mod urdf;

pub use chain::{Joint, LinkFrame, RobotModel, LWR4PLUS_URDF};
pub use settings::{ModelSettings, PlantArgs, PlantSettings};
pub use urdf::Pose;
