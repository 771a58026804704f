//! # reach — the paper's experiment end to end
//!
//! - [`stages`]: stage binaries as processes (find, start on the loopback mesh or behind a router, wait
//!   alive, stop);
//! - [`world`]: every stage of reach running on this machine;
//! - [`experiment`]: teach, learn, run — the steps of the paper, over zenoh;
//! - [`paper`]: the whole experiment and its report ([`report`]: Table I; [`record`]: the traffic;
//!   [`library`]: every pair of the library synthesized, and configurations drawn near it);
//! - [`router`]: a zenoh router for stages on several machines;
//! - [`error`]: the crate's one error type.

pub mod error;
pub mod experiment;
pub mod figures;
pub mod library;
pub mod paper;
pub mod record;
pub mod report;
pub mod router;
pub mod scenario;
pub mod stages;
pub mod world;
