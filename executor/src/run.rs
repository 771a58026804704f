//! One run: bring the arm to the movement's start, execute the reference with a controller once per
//! control period, measure tracking (eq. 20) and keep every sample for the recording — all through the
//! robot keys (`protocol::client::RobotClient`), identical in lockstep and real time.
//!
//! The loop allocates nothing per period but the command's payload, which zenoh's `put` takes (it owns the
//! bytes it sends; zenoh allocates a few more a message itself): sample buffers are reserved for the whole
//! run up front, decoding reuses the state, and nothing is written to disk until the run has ended. A
//! recorded run's rows also go to the database while it runs, in whole chunks handed to a writer thread
//! in preallocated buffers ([`Live::stream`]), so the loop never waits on that either.

use std::time::Duration;

use protocol::client::RobotClient;
use protocol::msg::robot::{
    ClockMode, Disturbance, JointLimits, RobotCommand, RobotInfo, RobotMode, RobotState,
};
use serde::{Deserialize, Serialize};

use protocol::msg::executor::{Controller, GainsError, RunOptions, RunOutcome, RunSamples, TrackingSummary};

use crate::live::Live;
use crate::reference::{fill_impedance, MinimumJerk, Reference};
use crate::tracking::TrackingStats;

/// What a run produced.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunResult {
    pub controller: Controller,
    pub time_scale: f64,
    pub outcome: RunOutcome,
    pub tracking: TrackingSummary,
    pub samples: RunSamples,
}

/// Why a run could not even start.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("the robot has {robot} joints, the movement {movement}")]
    Dof { robot: usize, movement: usize },
    #[error("gains: {0}")]
    Gains(#[from] GainsError),
    #[error("robot: {0}")]
    Robot(String),
    #[error("the start configuration {start:?} is outside joint {joint}'s limits [{lower}, {upper}]")]
    StartOutsideLimits { start: Vec<f64>, joint: usize, lower: f64, upper: f64 },
    #[error("bad option: {0}")]
    Options(String),
    #[error(
        "approach_speed = {speed} rad/s is faster than joint {joint}'s velocity limit {limit} rad/s: the robot \
         would refuse the approach's setpoints; ask for at most {limit}"
    )]
    ApproachTooFast { speed: f64, joint: usize, limit: f64 },
}

/// The approach to the start moves a joint at up to `speed` rad/s at its peak ([`MinimumJerk`]): refuse a
/// speed above any joint's velocity limit before the robot is taken, since the robot refuses setpoints
/// moving faster than its joints (`protocol::robot_side::command_check`). Limits that are not positive
/// and finite say nothing and are skipped.
pub fn check_approach_speed(speed: f64, limits: &[JointLimits]) -> Result<(), RunError> {
    let slowest = limits
        .iter()
        .enumerate()
        .filter(|(_, l)| l.velocity.is_finite() && l.velocity > 0.0)
        .min_by(|a, b| a.1.velocity.total_cmp(&b.1.velocity));
    match slowest {
        Some((joint, l)) if speed > l.velocity => {
            Err(RunError::ApproachTooFast { speed, joint, limit: l.velocity })
        }
        _ => Ok(()),
    }
}

/// What a run needs of a robot: its description, its newest state, states by sequence number, commands,
/// modes, pushes and (simulation) resets. `RobotClient` is the robot over zenoh; the errors are messages
/// for the run's outcome.
pub trait Robot {
    fn info(&self) -> &RobotInfo;
    /// The newest state received.
    fn state(&self) -> &RobotState;
    /// Wait up to `timeout` for a state with `seq ≥ seq` (lockstep: the one answering the last command).
    fn state_at_least(&mut self, seq: u64, timeout: Duration) -> Result<Option<&RobotState>, String>;
    /// The newest state, waiting up to `timeout` for one newer than [`Robot::state`] (real time).
    fn newest_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, String>;
    /// A state published after this call (not one queued before it).
    fn fresh_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, String>;
    fn send(&mut self, command: &RobotCommand) -> Result<(), String>;
    fn disturb(&mut self, disturbance: &Disturbance) -> Result<(), String>;
    fn set_mode(&mut self, mode: RobotMode) -> Result<(), String>;
    /// Simulation only: put the arm at `q`, at rest.
    fn reset(&mut self, q: &[f64]) -> Result<(), String>;
}

impl Robot for RobotClient {
    fn info(&self) -> &RobotInfo {
        RobotClient::info(self)
    }
    fn state(&self) -> &RobotState {
        RobotClient::state(self)
    }
    fn state_at_least(&mut self, seq: u64, timeout: Duration) -> Result<Option<&RobotState>, String> {
        RobotClient::state_at_least(self, seq, timeout).map_err(|e| e.to_string())
    }
    fn newest_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, String> {
        RobotClient::newest_state(self, timeout).map_err(|e| e.to_string())
    }
    fn fresh_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, String> {
        RobotClient::fresh_state(self, timeout).map_err(|e| e.to_string())
    }
    fn send(&mut self, command: &RobotCommand) -> Result<(), String> {
        RobotClient::send(self, command).map_err(|e| e.to_string())
    }
    fn disturb(&mut self, disturbance: &Disturbance) -> Result<(), String> {
        RobotClient::disturb(self, disturbance).map_err(|e| e.to_string())
    }
    fn set_mode(&mut self, mode: RobotMode) -> Result<(), String> {
        RobotClient::set_mode(self, mode).map(|_| ()).map_err(|e| e.to_string())
    }
    fn reset(&mut self, q: &[f64]) -> Result<(), String> {
        RobotClient::reset(self, q).map(|_| ()).map_err(|e| e.to_string())
    }
}

/// Drives the robot one period at a time (lockstep: answers every state; real time: the newest).
struct Driver<'c, R: Robot + ?Sized> {
    client: &'c mut R,
    lockstep: bool,
    timeout: Duration,
}

impl<R: Robot + ?Sized> Driver<'_, R> {
    /// The next state to answer, and how many periods passed since `prev_seq`.
    fn next(&mut self, prev_seq: u64) -> Result<u64, String> {
        let got = if self.lockstep {
            self.client.state_at_least(prev_seq + 1, self.timeout)
        } else {
            self.client.newest_state(self.timeout)
        };
        match got {
            Ok(Some(s)) => Ok(s.seq.saturating_sub(prev_seq).max(1)),
            Ok(None) => Err(format!("the robot sent no state for {:?} (gone?)", self.timeout)),
            Err(e) => Err(format!("robot state: {e}")),
        }
    }

    fn send(&mut self, cmd: &RobotCommand) -> Result<(), String> {
        self.client.send(cmd).map_err(|e| format!("sending a command: {e}"))
    }
}

fn robot_err(e: impl std::fmt::Display) -> RunError {
    RunError::Robot(e.to_string())
}

/// Execute `reference` with `controller`; the arm is left in hold at the end (or where it aborted).
pub fn execute(
    client: &mut (impl Robot + ?Sized),
    reference: &mut Reference,
    controller: Controller,
    options: &RunOptions,
) -> Result<RunResult, RunError> {
    execute_live(client, reference, controller, options, None)
}

/// [`execute`], showing every period on `live` (and stopping when it is cancelled).
pub fn execute_live(
    client: &mut (impl Robot + ?Sized),
    reference: &mut Reference,
    controller: Controller,
    options: &RunOptions,
    live: Option<&Live>,
) -> Result<RunResult, RunError> {
    let info = client.info().clone();
    let dof = info.dof();
    if reference.dof() != dof {
        return Err(RunError::Dof { robot: dof, movement: reference.dof() });
    }
    options.gains.validate(dof)?;
    options.check(Some(dof)).map_err(|e| RunError::Options(e.to_string()))?;
    let push = options.push.as_ref().map(|p| Disturbance { tau: p.torque.clone(), duration: p.duration });
    let mut pushed = false;
    let start = reference.start().to_vec();
    for (j, (q, l)) in start.iter().zip(&info.limits).enumerate() {
        if !(l.lower..=l.upper).contains(q) {
            return Err(RunError::StartOutsideLimits {
                start: start.clone(),
                joint: j,
                lower: l.lower,
                upper: l.upper,
            });
        }
    }
    check_approach_speed(options.approach_speed, &info.limits)?;
    let period = info.period;
    let mut d = Driver {
        client,
        lockstep: info.clock == ClockMode::Lockstep,
        timeout: Duration::from_secs_f64(options.state_timeout),
    };
    let mut cmd = RobotCommand::default();
    let zeros = vec![0.0; dof];

    // 1. To the start: teleport (simulation, on request) or a smooth minimum-jerk move at C_high gains.
    if options.reset_to_start && info.simulated {
        d.client.reset(&start).map_err(robot_err)?;
    }
    d.client.set_mode(RobotMode::Impedance).map_err(robot_err)?;
    let here =
        d.client.fresh_state(d.timeout).map_err(robot_err)?.ok_or_else(|| robot_err("no state"))?.clone();
    let approach = MinimumJerk::new(&here.q, &start, options.approach_speed, 0.5);
    let mut q_d = vec![0.0; dof];
    let mut seq = here.seq;
    let mut t = 0.0;
    while t < approach.duration() + options.settle {
        if live.is_some_and(Live::cancelled) {
            let _ = d.client.set_mode(RobotMode::Hold);
            return Ok(RunResult {
                controller,
                time_scale: reference.time_scale(),
                outcome: RunOutcome::Aborted("cancelled on request during the approach to the start".into()),
                tracking: TrackingStats::new(dof).summary(),
                samples: RunSamples::with_capacity(dof, 0),
            });
        }
        approach.position_into(t, &mut q_d);
        fill_impedance(seq, &q_d, &zeros, &options.gains, Controller::High, &mut cmd);
        d.send(&cmd).map_err(RunError::Robot)?;
        let steps = d.next(seq).map_err(RunError::Robot)?;
        seq = d.client.state().seq;
        t += steps as f64 * period;
    }

    // 2. The movement.
    let duration = reference.duration();
    let rows = ((duration + options.hold_after) / period).ceil() as usize + 2;
    let mut samples = RunSamples::with_capacity(dof, rows);
    let mut stats = TrackingStats::new(dof);
    let mut outcome = RunOutcome::Completed;
    let mut steps = 0u64;
    loop {
        let s = d.client.state();
        let t = reference.time();
        if t > duration + options.hold_after + 1e-9 {
            break;
        }
        if t <= duration + 1e-9 {
            let e = stats.push(&s.q, reference.q_desired());
            samples.seq.push(s.seq);
            samples.time.push(t);
            samples.q_desired.extend_from_slice(reference.q_desired());
            samples.q.extend_from_slice(&s.q);
            samples.tau_commanded.extend_from_slice(&s.tau_commanded);
            samples.tau_ff.extend_from_slice(if controller.uses_feedforward() {
                reference.feedforward_torque()
            } else {
                &zeros
            });
            samples.tracking_error.push(e);
            if let Some(l) = live {
                l.update(
                    s.seq,
                    t,
                    duration,
                    reference.q_desired(),
                    &s.q,
                    &s.tau_commanded,
                    samples.row(&samples.tau_ff, samples.len() - 1),
                    e,
                );
                l.stream(&samples);
            }
        }
        if live.is_some_and(Live::cancelled) {
            outcome = RunOutcome::Aborted("cancelled on request".into());
            break;
        }
        if let Some(reason) = fault(s, reference.q_desired(), options.error_bound, steps) {
            outcome = RunOutcome::Aborted(reason);
            break;
        }
        reference.fill_command(s.seq, &options.gains, controller, &mut cmd);
        let prev = s.seq;
        if let (Some(p), Some(dist), false) = (&options.push, &push, pushed) {
            if t >= p.at {
                // Once per run: one more payload for zenoh, the disturbance's.
                if let Err(e) = d.client.disturb(dist) {
                    outcome = RunOutcome::Aborted(format!("could not push: {e}"));
                    break;
                }
                pushed = true;
            }
        }
        if let Err(e) = d.send(&cmd) {
            outcome = RunOutcome::Aborted(e);
            break;
        }
        match d.next(prev) {
            Ok(n) => {
                steps += n;
                if let Err(e) = reference.advance(n as f64 * period) {
                    outcome = RunOutcome::Aborted(format!("reference: {e}"));
                    break;
                }
            }
            Err(e) => {
                outcome = RunOutcome::Aborted(e);
                break;
            }
        }
    }
    let _ = d.client.set_mode(RobotMode::Hold);
    Ok(RunResult {
        controller,
        time_scale: reference.time_scale(),
        outcome,
        tracking: stats.summary(),
        samples,
    })
}

/// A reason to stop the run now, if any: a limit hit, the arm left the robot's modes we command, or the
/// tracking error passed the bound.
fn fault(s: &RobotState, q_desired: &[f64], bound: f64, steps: u64) -> Option<String> {
    if let Some(j) = s.limit_flags.iter().position(|&f| f != 0) {
        return Some(format!("joint {j} hit a limit (flags {:#x}) at state {}", s.limit_flags[j], s.seq));
    }
    if steps > 0 && s.mode != RobotMode::Impedance {
        return Some(format!(
            "the robot left impedance mode ({}, hold reason {:?})",
            s.mode.as_str(),
            s.hold_reason
        ));
    }
    for (j, (q, d)) in s.q.iter().zip(q_desired).enumerate() {
        if (q - d).abs() > bound {
            return Some(format!(
                "joint {j} is {:.3} rad from its setpoint (bound {bound} rad)",
                (q - d).abs()
            ));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(velocities: &[f64]) -> Vec<JointLimits> {
        velocities
            .iter()
            .map(|&velocity| JointLimits { lower: -3.0, upper: 3.0, velocity, effort: 100.0 })
            .collect()
    }

    #[test]
    fn an_approach_faster_than_the_slowest_joint_is_refused_naming_it() {
        // The LWR 4+'s velocity limits (110/110/128/128/204/184/184 °/s).
        let lwr = limits(&[1.92, 1.92, 2.23, 2.23, 3.56, 3.21, 3.21]);
        assert!(check_approach_speed(0.5, &lwr).is_ok());
        assert!(check_approach_speed(1.92, &lwr).is_ok());
        match check_approach_speed(2.0, &lwr) {
            Err(RunError::ApproachTooFast { joint: 0, limit, .. }) => assert_eq!(limit, 1.92),
            other => panic!("{other:?}"),
        }
        // Unknown limits (0 or not finite) do not refuse.
        assert!(check_approach_speed(10.0, &limits(&[0.0, f64::INFINITY])).is_ok());
    }
}
