//! # plant-sim — the simulated KUKA LWR 4+
//!
//! The physics half of the simulated robot, with no zenoh in it:
//! - [`model`]: the robot model from URDF (a serial chain of revolute joints), the plant's settings and
//!   flags;
//! - [`dynamics`]: rigid-body dynamics (eq. 1 of the paper) — RNEA, CRBA, ABA, kinematics, energy,
//!   friction — with the model kept apart from the per-call scratch, allocation-free;
//! - [`controller`]: the robot's own joint-impedance controller, as inside a KUKA controller (eq. 14);
//! - [`plant`]: the [`Plant`]: state, modes, commands, limits, disturbances, one control period per
//!   [`Plant::step`];
//! - [`dynamics_cli`]: `plant-sim dynamics`, the model's dynamics over JSON lines;
//! - [`clock`] and [`node`]: the zenoh wiring — lockstep and real-time clocks, watchdog, the robot keys;
//! - [`conformance`]: `plant-sim conformance`, a check of any robot endpoint on the bus;
//! - [`human`]: the simulated human demonstrator (`plant-sim human`) and the teaching scenarios;
//! - [`host_floor`]: `plant-sim host-floor`, what this machine allows a real-time loop between two
//!   processes (a bare loopback echo, no zenoh), to read the real-time figures against.

pub mod clock;
pub mod conformance;
pub mod controller;
pub mod dynamics;
pub mod dynamics_cli;
pub mod error;
pub mod host_floor;
pub mod human;
pub mod model;
pub mod node;
pub mod plant;
pub mod spatial;

pub use error::{CommandError, ModelError, PlantError};
pub use model::{PlantArgs, PlantSettings, RobotModel};
pub use plant::{Counters, Plant};
