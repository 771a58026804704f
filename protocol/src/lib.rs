//! # protocol — the contracts of reach
//!
//! Everything the stages of reach say to each other goes through this crate:
//! - [`keys`]: the key expressions (prefix and robot id configurable);
//! - [`msg`]: the message types of every stage, one module per family (robot, executor, database, planner,
//!   learner, teach recorder, simulated human), and the error convention;
//! - [`codec`]: the one codec (CDR for high-rate streams, JSON for queries), with the zenoh `Encoding` of
//!   every payload;
//! - [`session`] and [`cli`]: the session setup and flag set every binary shares, liveliness tokens, and a
//!   loopback-only session for tests;
//! - [`access`]: the identities of a deployment, who may do what on which keys, and the zenoh
//!   configuration (user/password authentication, access control) that enforces it;
//! - [`query`]: request/reply with JSON bodies and the shared error convention;
//! - [`client`]: the client of every stage (the robot's synchronous one for control threads, the others
//!   asynchronous);
//! - [`conformance`]: a check of any robot on the bus (the simulator or a real robot's bridge) against the
//!   robot contract, for bridge authors (`reach conformance`);
//! - [`realtime`]: the pieces of a real-time loop (`--rt-priority`, timers, latency histogram);
//! - [`robot_side`]: what every robot implementation shares (the simulator, a robot bridge): the clock's
//!   bookkeeping and the check of commands.
//!
//! `docs/protocol.md` documents every key, payload and schema.

pub mod access;
pub mod cli;
pub mod client;
pub mod codec;
pub mod conformance;
pub mod error;
#[doc(hidden)]
pub mod fuzzing;
pub mod keys;
pub mod msg;
pub mod query;
pub mod realtime;
pub mod recording;
pub mod robot_side;
pub mod session;

pub use cli::CommonArgs;
pub use error::ProtocolError;
pub use keys::Keys;
pub use zenoh;
