//! The durable library (SQLite, [`store`]) and the hierarchical motion database of the paper's section III-A
//! ([`motion_db`], eqs. 15-18).

pub mod error;
pub mod motion_db;
pub mod store;

pub use error::{Error, RecordKind, Result};
pub use motion_db::{
    BuildParameters, BuildProgress, BuildStatistics, Demonstration, DemonstrationInfo, Level, MotionDatabase,
    MotionLibrary, NearestNode, Node, NodeId, Representative, StopReason, TorqueTrajectory, Transition,
    Visit,
};
pub use store::{Store, StoreOptions, WriteMode};
