//! # reach — the paper's experiment end to end
//!
//! - [`stages`]: stage binaries as processes (find, start on loopback, wait alive, stop);
//! - [`world`]: every stage of reach running on this machine;
//! - [`experiment`]: teach, learn, run — the steps of the paper, over zenoh.

pub mod experiment;
pub mod figures;
pub mod paper;
pub mod record;
pub mod report;
pub mod scenario;
pub mod stages;
pub mod world;
