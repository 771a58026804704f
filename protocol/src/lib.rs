//! # protocol — the contracts of reach
//!
//! Everything the stages of reach say to each other goes through this crate:
//! - [`keys`]: the key expressions (prefix and robot id configurable);
//! - [`msg`]: the message types, one module per family;
//! - [`codec`]: the one codec (CDR for high-rate streams, JSON for queries), with the zenoh `Encoding` of
//!   every payload;
//! - [`session`] and [`cli`]: the session setup and flag set every binary shares, liveliness tokens, and a
//!   loopback-only session for tests;
//! - [`query`]: request/reply with JSON bodies and the shared error convention;
//! - [`robot_client`]: the synchronous client of the robot keys every stage uses;
//! - [`realtime`]: `--rt-priority`, real-time scheduling for the processes on the control path.
//!
//! `docs/protocol.md` documents every key, payload and schema.

pub mod cli;
pub mod codec;
pub mod error;
pub mod keys;
pub mod msg;
pub mod query;
pub mod realtime;
pub mod recording;
pub mod robot_client;
pub mod session;

pub use cli::CommonArgs;
pub use error::ProtocolError;
pub use keys::Keys;
pub use zenoh;
