//! # monitor — zenoh → Rerun
//!
//! Watches a reach deployment and shows it in Rerun (a viewer it spawns, one it connects to, or an
//! `.rrd` file): per joint the desired and actual positions, the commanded, external and feed-forward
//! torques, the tracking error e(t) of eq. 20, and the arm in 3D from the URDF the robot serves.
//! The only crate of reach that depends on `rerun` (the control path compiles without it).
//!
//! - [`arm`]: the link poses by forward kinematics of `plant-sim`'s model, and the stick-figure geometry;
//! - [`logger`]: [`logger::Monitor`], the entities, timelines and rates (no zenoh: tests feed it bytes);
//! - [`sink`]: spawn / connect / save;
//! - [`node`]: the zenoh wiring (info query, subscriptions, the logging thread).
//!
//! `docs/monitor.md` is the user's guide.

pub mod arm;
pub mod error;
pub mod layout;
pub mod logger;
pub mod node;
pub mod sink;

pub use error::MonitorError;
pub use logger::{Monitor, MonitorReport, Rates};
pub use sink::Sink;
