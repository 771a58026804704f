//! The durable library (SQLite, [`store`]) and the hierarchical motion database of the paper's section III-A
//! ([`motion_db`], eqs. 15-18); [`sampling`] turns stored CMPs into its input, [`node`] serves it all on
//! `reach/db/**` ([`api`] is the wire contract) and [`client`] is how other stages reach it.

pub mod api;
pub mod client;
pub mod error;
pub mod motion_db;
pub mod node;
pub mod sampling;
pub mod store;

pub use client::DbClient;
pub use error::{Error, RecordKind, Result};
pub use motion_db::{
    BuildParameters, BuildProgress, BuildStatistics, Demonstration, DemonstrationInfo, Level, MotionDatabase,
    MotionLibrary, NearestNode, Node, NodeId, Representative, StopReason, TorqueTrajectory, Transition,
    Visit,
};
pub use store::{Store, StoreOptions, WriteMode};
