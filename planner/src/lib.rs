//! # planner — new compliant movements from parts of demonstrated ones (paper section III-B)
//!
//! - [`search`]: the most probable node path in a level's transition graph (cost −log P, eq. 18);
//! - [`plan`]: endpoints, level choice (`auto`: the deepest level connecting start and goal), the sequence
//!   of the plan's synthesis ([`protocol::msg::planner::Synthesis`]: eq. 19's node means, or the
//!   demonstrations' own segments), which demonstrations the path follows and where it switches;
//! - [`segments`]: the synthesis from the demonstrations' own samples, blended across each switch;
//! - [`synthesis`]: the sequence encoded as a CMP (kinematic DMP + torque DMP per κ);
//! - [`node`]: `reach/planner/plan` over zenoh.
//!
//! The request and the plan are `protocol::msg::planner`'s; other processes plan through
//! `protocol::client::PlannerClient`.

#[doc(hidden)]
pub mod fuzzing;
pub mod node;
pub mod plan;
pub mod search;
pub mod segments;
pub mod synthesis;

pub use plan::{PlanError, Planner};
