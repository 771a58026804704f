//! What every robot implementation shares — the simulated plant and a bridge to a real robot alike — so
//! that both keep the robot contract the same way: the clock's bookkeeping (lockstep and real time, late
//! and missed commands, the watchdog), the check of what the command key accepts, the guard the robot
//! keeps against other clients and wild setpoints (the lease, the setpoint's jump and velocity, the
//! lease watchdog), and the info and mode queryables.

pub mod clock;
pub mod command_check;
pub mod guard;
pub mod lease;
pub mod queryables;

pub use clock::{mode_is_commanded, seq_verdict, PeriodOutcome, RealtimeMonitor, SeqVerdict};
pub use command_check::{
    check_command, check_finite, check_length, check_motion, check_range, CommandError, MotionLimits,
};
pub use guard::{CommandGuard, GuardArgs, GuardOptions};
pub use lease::{Holder, Lease};
pub use queryables::{serve_info, serve_mode, ModeReply};
