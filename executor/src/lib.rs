//! # executor — the only process that commands the robot
//!
//! Runs a CMP (or a kinematic DMP alone) at a time scale κ with one of the paper's controllers and
//! measures how well the arm tracked it:
//! - [`controller`]: C_high, C_low = C_high / 20 and C_low + τ_ff (eqs. 9 and 14) as joint-impedance
//!   settings of the robot's own controller;
//! - [`reference`]: the desired trajectory, stepped allocation-free once per control period;
//! - [`tracking`]: e(t) of eq. 20 and Table I's statistics.
//!
//! Model-free: nothing here knows the robot's dynamics.

pub mod controller;
pub mod reference;
pub mod run;
pub mod tracking;
