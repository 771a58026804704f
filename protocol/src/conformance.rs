//! `reach conformance`: exercise any robot endpoint on the bus — the simulated plant or a real robot
//! bridge — through the robot keys only, and report what it honours.
//!
//! Checks: info, state rate and sequence, mode switching, impedance and torque commands, rejection of bad
//! commands, the robot's guard (the lease refuses a second client, setpoints that jump or move too fast are
//! refused, the lease watchdog holds a silent holder's arm), the watchdog (real time), reset (a simulated
//! robot does it, a real one refuses it) and on a simulated robot disturbance. The checker is the
//! commanding client while it runs: in lockstep it drives the robot's clock.

use std::time::{Duration, Instant};

use serde::Serialize;
use zenoh::Session;

use crate::client::RobotClient;
use crate::codec::{encode_cdr, CdrWriter};
use crate::keys::Keys;
use crate::msg::kind::LEASED;
use crate::msg::robot::{
    ClockMode, CommandKind, Disturbance, GuardSettings, HoldReason, ModeStatus, RobotCommand, RobotInfo,
    RobotMode, RobotState,
};
use crate::query::QueryError;

/// One check's outcome.
#[derive(Clone, Debug, Serialize)]
pub struct CheckResult {
    pub name: &'static str,
    pub passed: bool,
    /// What was measured (or why it failed / was not applicable).
    pub detail: String,
}

/// Everything the check found.
#[derive(Clone, Debug, Serialize)]
pub struct ConformanceReport {
    pub robot: String,
    pub clock: ClockMode,
    pub simulated: bool,
    pub checks: Vec<CheckResult>,
}

impl ConformanceReport {
    pub fn passed(&self) -> bool {
        self.checks.iter().all(|c| c.passed)
    }
}

impl std::fmt::Display for ConformanceReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "robot {} ({:?} clock, simulated: {})", self.robot, self.clock, self.simulated)?;
        for c in &self.checks {
            writeln!(f, "  [{}] {:<20} {}", if c.passed { "pass" } else { "FAIL" }, c.name, c.detail)?;
        }
        let n = self.checks.iter().filter(|c| c.passed).count();
        write!(f, "{n} of {} checks passed", self.checks.len())
    }
}

/// Options of a conformance run.
#[derive(Clone, Debug)]
pub struct ConformanceOptions {
    /// How long to wait for the robot to answer at all.
    pub connect_timeout: Duration,
    /// On a simulated robot, reset to this configuration first (None: start where the arm is).
    pub start: Option<Vec<f64>>,
}

impl Default for ConformanceOptions {
    fn default() -> Self {
        Self { connect_timeout: Duration::from_secs(10), start: None }
    }
}

type CheckOutcome = Result<String, String>;

/// Drives the robot one period at a time: in lockstep answers every state, in real time the newest.
struct Driver {
    client: RobotClient,
    cmd: RobotCommand,
    lockstep: bool,
    /// Longest wait for one state.
    state_timeout: Duration,
}

impl Driver {
    fn state(&self) -> &RobotState {
        self.client.state()
    }

    /// A fresh state (the robot's present one).
    fn sync(&mut self) -> Result<(), String> {
        match self.client.fresh_state(self.state_timeout) {
            Ok(Some(_)) => Ok(()),
            Ok(None) => Err(format!("no state within {:?}", self.state_timeout)),
            Err(e) => Err(e.to_string()),
        }
    }

    /// Run `periods` periods, letting `f` fill each command (seq is set here). Returns states seen.
    fn run(
        &mut self,
        periods: usize,
        mut f: impl FnMut(&RobotState, &mut RobotCommand),
    ) -> Result<usize, String> {
        self.sync()?;
        let mut answered = 0;
        while answered < periods {
            let seq = self.state().seq;
            let mut cmd = std::mem::take(&mut self.cmd);
            f(self.client.state(), &mut cmd);
            cmd.seq = seq;
            self.client.send(&cmd).map_err(|e| e.to_string())?;
            self.cmd = cmd;
            answered += 1;
            let got = if self.lockstep {
                self.client.state_at_least(seq + 1, self.state_timeout)
            } else {
                // Answer the newest state: skip any that queued up while we worked.
                self.client.newest_state(self.state_timeout)
            };
            match got {
                Ok(Some(_)) => {}
                Ok(None) => return Err(format!("the robot stopped publishing after state {seq}")),
                Err(e) => return Err(e.to_string()),
            }
        }
        Ok(answered)
    }

    fn hold_still(&mut self, periods: usize) -> Result<usize, String> {
        self.run(periods, |_, c| *c = RobotCommand::step(0))
    }
}

fn impedance_to(cmd: &mut RobotCommand, q_d: &[f64], k: f64) {
    let n = q_d.len();
    cmd.kind = CommandKind::Impedance;
    cmd.q_desired.clear();
    cmd.q_desired.extend_from_slice(q_d);
    cmd.stiffness.clear();
    cmd.stiffness.resize(n, k);
    cmd.damping.clear();
    cmd.damping.resize(n, 0.7);
    cmd.tau_ff.clear();
    cmd.tau_ff.resize(n, 0.0);
}

fn periods(seconds: f64, period: f64) -> usize {
    (seconds / period).round().max(1.0) as usize
}

/// Run every check against the robot at `keys`.
pub fn run(
    session: &Session,
    keys: &Keys,
    options: &ConformanceOptions,
) -> Result<ConformanceReport, String> {
    let client = RobotClient::connect(session, keys, options.connect_timeout).map_err(|e| e.to_string())?;
    let info = client.info().clone();
    let lockstep = info.clock == ClockMode::Lockstep;
    let mut d =
        Driver { client, cmd: RobotCommand::default(), lockstep, state_timeout: Duration::from_secs(2) };
    let mut checks = Vec::new();
    let mut check = |name: &'static str, outcome: CheckOutcome| {
        let (passed, detail) = match outcome {
            Ok(s) => (true, s),
            Err(s) => (false, s),
        };
        checks.push(CheckResult { name, passed, detail });
    };
    let dof = info.dof();
    let period = info.period;

    check("info", check_info(&info));
    if info.simulated {
        check("reset", check_reset(&mut d, options.start.clone().unwrap_or_else(|| vec![0.0; dof])));
    } else {
        check("reset", check_reset_refused(&d));
    }
    check("state_stream", check_stream(&mut d, period));
    check("mode_switching", check_modes(&mut d));
    check("impedance_command", check_impedance(&mut d, &info));
    check("torque_command", check_torque(&mut d, &info));
    check("bad_commands", check_bad_commands(&mut d, &info));
    check("lease", check_lease(session, keys, &mut d, &info));
    check("setpoint_limits", check_setpoint_limits(&mut d, &info));
    check("lease_watchdog", check_lease_watchdog(&mut d, &info));
    if info.simulated {
        check("disturbance", check_disturbance(&mut d, &info));
    }
    if lockstep {
        check("watchdog", Ok("not applicable in lockstep (the robot waits for each command)".into()));
    } else {
        check("watchdog", check_watchdog(&mut d, &info));
    }
    let _ = d.client.set_mode(RobotMode::Hold);
    Ok(ConformanceReport { robot: info.robot.clone(), clock: info.clock, simulated: info.simulated, checks })
}

fn check_info(info: &RobotInfo) -> CheckOutcome {
    let n = info.dof();
    if n == 0 || info.limits.len() != n {
        return Err(format!("{} joint names but {} limits", n, info.limits.len()));
    }
    if !(info.period > 0.0 && info.period.is_finite()) {
        return Err(format!("control period {} s", info.period));
    }
    for (j, l) in info.limits.iter().enumerate() {
        if !(l.lower < l.upper && l.velocity > 0.0 && l.effort > 0.0) {
            return Err(format!("joint {j} limits {l:?} are inconsistent"));
        }
    }
    if info.urdf.trim().is_empty() {
        return Err("no URDF".into());
    }
    Ok(format!("{n} joints, period {} ms, clock {:?}", info.period * 1e3, info.clock))
}

fn check_reset(d: &mut Driver, q0: Vec<f64>) -> CheckOutcome {
    d.client.reset(&q0).map_err(|e| e.to_string())?;
    d.sync()?;
    let err = d.state().q.iter().zip(&q0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    // A robot reports q through sensors of finite resolution (0.01° ≈ 1.7e-4 rad on the LWR's).
    if err > 1e-3 {
        return Err(format!("after reset q differs from the request by {err:.2e} rad"));
    }
    // A reset outside the limits must be refused.
    let mut bad = q0.clone();
    bad[0] = 1e3;
    if d.client.reset(&bad).is_ok() {
        return Err("a reset to q[0] = 1000 rad was accepted".into());
    }
    Ok(format!("reset to {q0:?} exact to {err:.1e} rad; out-of-limit reset refused"))
}

fn check_stream(d: &mut Driver, period: f64) -> CheckOutcome {
    d.client.set_mode(RobotMode::Hold).map_err(|e| e.to_string())?;
    d.sync()?;
    let n = periods(0.5, period);
    let first = d.state().seq;
    let started = Instant::now();
    let mut prev;
    let mut gaps = 0u64;
    let mut bad_time = 0;
    let mut bad_values = 0;
    let dof = d.state().dof();
    d.run(n, |s, c| {
        *c = RobotCommand::step(0);
        let _ = s;
    })?;
    // Inspect the stream itself (lockstep: every state; real time: we sampled the newest).
    let mut seen = 0;
    let deadline = Instant::now() + Duration::from_millis(300);
    d.sync()?;
    prev = d.state().seq;
    while seen < 50 && Instant::now() < deadline {
        if d.lockstep {
            let seq = d.state().seq;
            d.client.send(&RobotCommand::step(seq)).map_err(|e| e.to_string())?;
        }
        match d.client.next_state(Duration::from_secs(2)) {
            Ok(Some(s)) => {
                if s.seq != prev + 1 && s.seq != prev {
                    gaps += s.seq.saturating_sub(prev + 1);
                }
                if (s.time - s.seq as f64 * period).abs() > 1e-6 * (1.0 + s.time) && d.lockstep {
                    bad_time += 1;
                }
                if s.dof() != dof || s.q.iter().chain(&s.qd).chain(&s.tau_measured).any(|x| !x.is_finite()) {
                    bad_values += 1;
                }
                prev = s.seq;
                seen += 1;
            }
            Ok(None) => return Err("stream stopped".into()),
            Err(e) => return Err(e.to_string()),
        }
    }
    let elapsed = started.elapsed().as_secs_f64();
    let advanced = prev - first;
    if bad_values > 0 {
        return Err(format!("{bad_values} states with wrong sizes or non-finite values"));
    }
    if d.lockstep {
        if gaps > 0 || bad_time > 0 {
            return Err(format!("{gaps} sequence gaps, {bad_time} states whose time is not seq × period"));
        }
        Ok(format!(
            "{advanced} states in {elapsed:.2} s ({:.0} Hz lockstep), no gaps",
            advanced as f64 / elapsed
        ))
    } else {
        let rate = advanced as f64 / elapsed;
        let nominal = 1.0 / period;
        if (rate - nominal).abs() > 0.1 * nominal {
            return Err(format!("{rate:.0} Hz, nominal {nominal:.0} Hz"));
        }
        Ok(format!("{rate:.0} Hz (nominal {nominal:.0}), {gaps} states skipped by this reader"))
    }
}

fn check_modes(d: &mut Driver) -> CheckOutcome {
    for mode in [RobotMode::Teach, RobotMode::Impedance, RobotMode::Torque, RobotMode::Hold] {
        let status = d.client.set_mode(mode).map_err(|e| e.to_string())?;
        if status.mode != mode {
            return Err(format!("asked for {}, reply says {}", mode.as_str(), status.mode.as_str()));
        }
        d.hold_still(3)?;
        if d.state().mode != mode {
            return Err(format!("asked for {}, state says {}", mode.as_str(), d.state().mode.as_str()));
        }
    }
    Ok("teach, impedance, torque, hold: each acknowledged and shown in the state".into())
}

/// A joint and step direction that keep the setpoint inside the limits.
fn probe(q: &[f64], info: &RobotInfo, step: f64) -> (usize, f64) {
    let j = q.len() - 1;
    let l = &info.limits[j];
    let dir = if q[j] + step < l.upper { 1.0 } else { -1.0 };
    (j, dir * step)
}

fn check_impedance(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    d.sync()?;
    let q0 = d.state().q.clone();
    let seq0 = d.state().seq;
    let (j, step) = probe(&q0, info, 0.1);
    let mut target = q0.clone();
    target[j] += step;
    // The setpoint ramps there at half the joint's velocity limit (or the guard's bound, if lower), by the
    // states' seq, so that it moves as fast in real time, where this client may miss a period, as in
    // lockstep: a step in one period would be refused as a jump.
    let guard = d.client.status().map_err(|e| e.to_string())?.guard;
    let speed = 0.5 * info.limits[j].velocity * guard.map_or(1.0, |g| g.setpoint_velocity_scale.min(1.0));
    let ramp = step.abs() / speed;
    let mut q_d = q0.clone();
    d.run(periods(1.0 + ramp, info.period), |s, c| {
        let t = s.seq.saturating_sub(seq0) as f64 * info.period;
        q_d[j] = q0[j] + step * (t / ramp).min(1.0);
        impedance_to(c, &q_d, 1000.0)
    })?;
    let s = d.state();
    let err = (s.q[j] - target[j]).abs();
    if err > 0.2 * step.abs() {
        return Err(format!(
            "joint {j} ramped {step:+.3} rad: still {err:.4} rad away 1 s later at K = 1000"
        ));
    }
    // A real bridge may carry setpoints as float32 (FRI does): 1e-6 rad is ~10 float32 ulps at π.
    if (s.q_desired[j] - target[j]).abs() > 1e-6 {
        return Err(format!("state q_desired[{j}] = {} but the command sent {}", s.q_desired[j], target[j]));
    }
    Ok(format!(
        "joint {j} ramped {step:+.3} rad in {:.0} ms, within {err:.2e} rad 1 s later at K = 1000 N·m/rad",
        ramp * 1e3
    ))
}

fn check_torque(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    d.client.set_mode(RobotMode::Torque).map_err(|e| e.to_string())?;
    d.sync()?;
    let q0 = d.state().q.clone();
    let dof = q0.len();
    let (j, dir) = probe(&q0, info, 0.05);
    let mut tau = vec![0.0; dof];
    tau[j] = dir.signum() * 0.5_f64.min(0.05 * info.limits[j].effort);
    // The torque each state reports, once the command governs the period before it.
    let mut reported = Vec::new();
    let settle = 10;
    let mut seen = 0;
    d.run(periods(0.2, info.period), |s, c| {
        if seen > settle {
            reported.push(s.tau_commanded[j]);
        }
        seen += 1;
        *c = RobotCommand::torque(0, &tau);
    })?;
    let moved = d.state().q[j] - q0[j];
    let _ = d.run(periods(0.05, info.period), |_, c| {
        *c = RobotCommand::torque(0, &vec![0.0; c.tau_ff.len().max(dof)])
    });
    d.client.set_mode(RobotMode::Hold).map_err(|e| e.to_string())?;
    if moved * tau[j] <= 0.0 {
        return Err(format!("{:+.2} N·m on joint {j} for 0.2 s moved it {moved:+.2e} rad", tau[j]));
    }
    // A robot behind a bridge may report the torque as its sensors measured it (less its gravity
    // compensation), with their noise: its mean must match within 4 standard errors (exact when noiseless),
    // and float32 rounding.
    let n = reported.len().max(1) as f64;
    let mean = reported.iter().sum::<f64>() / n;
    let var = reported.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
    let tolerance = 4.0 * (var / n).sqrt() + 1e-6 * (1.0 + tau[j].abs());
    if (mean - tau[j]).abs() > tolerance {
        return Err(format!(
            "state tau_commanded[{j}] averaged {mean} over {} states (± {tolerance:.1e}), command was {}",
            reported.len(),
            tau[j]
        ));
    }
    Ok(format!(
        "{:+.2} N·m on joint {j} for 0.2 s moved it {moved:+.2e} rad; tau_commanded {mean:+.4} (σ {:.1e})",
        tau[j],
        var.sqrt()
    ))
}

fn check_bad_commands(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    d.sync()?;
    let q0 = d.state().q.clone();
    let n = q0.len();
    let base = RobotCommand::impedance(0, &q0, &vec![1000.0; n], &vec![0.7; n], &vec![0.0; n]);
    let with = |f: &dyn Fn(&mut RobotCommand)| {
        let mut c = base.clone();
        f(&mut c);
        c
    };
    let over = info.limits[0].upper + 0.5;
    let cases: Vec<(&str, RobotCommand)> = vec![
        ("wrong joint count", with(&|c| c.q_desired.push(0.0))),
        ("NaN setpoint", with(&|c| c.q_desired[0] = f64::NAN)),
        ("infinite torque", with(&|c| c.tau_ff[n - 1] = f64::INFINITY)),
        ("negative stiffness", with(&|c| c.stiffness[1] = -10.0)),
        ("damping above 1", with(&|c| c.damping[2] = 2.0)),
        ("setpoint beyond the limit", with(&|c| c.q_desired[0] = over)),
        ("torque command in impedance mode", RobotCommand::torque(0, &vec![0.0; n])),
    ];
    let before = d.client.status().map_err(|e| e.to_string())?.commands_rejected;
    let mut sent = 0u32;
    // A garbled payload (valid CDR header, nonsense body).
    let mut w = CdrWriter::new();
    let mut garbled = encode_cdr(&base, &mut w).to_vec();
    garbled.truncate(garbled.len() / 2);
    d.client.send_raw(garbled).map_err(|e| e.to_string())?;
    sent += 1;
    d.client.send_raw(b"not cdr at all".to_vec()).map_err(|e| e.to_string())?;
    sent += 1;
    for (_, cmd) in &cases {
        let mut first = true;
        let cmd = cmd.clone();
        // Send the bad command as the answer to one state, then good ones.
        d.run(2, |_, c| {
            if first {
                *c = cmd.clone();
                first = false;
            } else {
                *c = base.clone();
            }
        })?;
        sent += 1;
    }
    // Let the robot run on; then read the counters.
    d.run(periods(0.05, info.period), |_, c| *c = base.clone())?;
    let status = d.client.status().map_err(|e| e.to_string())?;
    let rejected = status.commands_rejected - before;
    let drift = d.state().q.iter().zip(&q0).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    if rejected != sent {
        return Err(format!(
            "sent {sent} bad commands, {rejected} rejected (last: {:?})",
            status.last_rejection
        ));
    }
    if d.state().mode != RobotMode::Impedance || drift > 1e-2 {
        return Err(format!("after bad commands: mode {}, drift {drift:.2e} rad", d.state().mode.as_str()));
    }
    Ok(format!(
        "{sent} bad commands (garbled, not CDR, {}) all rejected; arm held within {drift:.1e} rad; last reason: {}",
        cases.iter().map(|c| c.0).collect::<Vec<_>>().join(", "),
        status.last_rejection.unwrap_or_default()
    ))
}

fn check_disturbance(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    d.sync()?;
    let q0 = d.state().q.clone();
    let n = q0.len();
    let j = n - 1;
    let k = 1000.0;
    let push = 5.0_f64.min(0.2 * info.limits[j].effort);
    let mut tau = vec![0.0; n];
    tau[j] = push;
    d.client.disturb(&Disturbance { tau, duration: 0.3 }).map_err(|e| e.to_string())?;
    let mut peak = 0.0_f64;
    let mut ext = 0.0_f64;
    d.run(periods(0.25, info.period), |s, c| {
        peak = peak.max(s.q[j] - q0[j]);
        ext = ext.max(s.tau_external[j]);
        impedance_to(c, &q0, k)
    })?;
    d.run(periods(0.5, info.period), |_, c| impedance_to(c, &q0, k))?;
    let back = (d.state().q[j] - q0[j]).abs();
    let expected = push / k;
    if !(peak > 0.5 * expected && peak < 1.5 * expected) {
        return Err(format!(
            "{push} N·m against K = {k}: deflection {peak:.2e} rad, expected ≈ {expected:.2e}"
        ));
    }
    if back > 0.1 * expected || (ext - push).abs() > 1e-9 {
        return Err(format!("after the push: {back:.2e} rad off the setpoint, tau_external seen {ext}"));
    }
    Ok(format!("{push} N·m push on joint {j}: deflection {peak:.2e} rad (static {expected:.2e}), returned to {back:.1e}"))
}

fn check_watchdog(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    d.sync()?;
    let q0 = d.state().q.clone();
    d.run(periods(0.1, info.period), |_, c| impedance_to(c, &q0, 1000.0))?;
    let before = d.client.status().map_err(|e| e.to_string())?;
    // Go silent.
    let wait = Duration::from_secs_f64(info.watchdog_timeout) + Duration::from_millis(200);
    std::thread::sleep(wait);
    let _ = d.client.fresh_state(Duration::from_secs(1)).map_err(|e| e.to_string())?;
    let s = d.state();
    let after = d.client.status().map_err(|e| e.to_string())?;
    if s.mode != RobotMode::Hold || s.hold_reason != HoldReason::Watchdog {
        return Err(format!(
            "silent for {wait:?} (watchdog {} s): mode {}, hold reason {:?}",
            info.watchdog_timeout,
            s.mode.as_str(),
            s.hold_reason
        ));
    }
    if let Some(owner) = after.lease_owner {
        return Err(format!("the watchdog held the arm but `{owner}` still holds the lease"));
    }
    Ok(format!(
        "silent {wait:?} → damped hold (watchdog {} ms), lease freed; {} periods counted missed",
        info.watchdog_timeout * 1e3,
        after.commands_missed - before.commands_missed
    ))
}

/// A real robot refuses reset (it cannot teleport), as `unsupported`.
fn check_reset_refused(d: &Driver) -> CheckOutcome {
    let q = d.state().q.clone();
    let q = if q.is_empty() { vec![0.0; d.client.dof()] } else { q };
    match d.client.reset(&q) {
        Ok(s) => Err(format!("a real robot accepted reset (mode now {})", s.mode.as_str())),
        Err(e) if e.remote().is_some_and(|r| r.kind == crate::msg::kind::UNSUPPORTED) => {
            Ok(format!("reset refused on a real robot: {e}"))
        }
        Err(e) => Err(format!("reset refused, but not as unsupported: {e}")),
    }
}

/// The robot's guard settings, which a robot must report in its status.
fn guard_of(status: &ModeStatus) -> Result<GuardSettings, String> {
    status.guard.clone().ok_or_else(|| "the robot reports no guard settings (ModeStatus.guard)".into())
}

/// Poll the status until `done` holds (commands and queries travel separately: a count read at once may
/// not include the last command sent yet), for at most a second; the last status either way.
fn settled_status(d: &Driver, done: impl Fn(&ModeStatus) -> bool) -> Result<ModeStatus, String> {
    let deadline = Instant::now() + Duration::from_secs(1);
    loop {
        let s = d.client.status().map_err(|e| e.to_string())?;
        if done(&s) || Instant::now() >= deadline {
            return Ok(s);
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Whether `r` is the refusal of a leased robot naming `holder`.
fn refused_as_leased<T>(r: &Result<T, QueryError>, holder: &str) -> bool {
    matches!(r, Err(e) if e.remote().is_some_and(|r| r.kind == LEASED && r.error.contains(holder)))
}

/// One owner at a time: while this checker holds the lease, a second client may neither change the mode
/// nor reset (refused naming the holder), and its commands — without a lease or with a forged one — are
/// refused, counted, and change nothing (in lockstep not even the clock). Back in hold the lease is free:
/// the old id is refused, and the second client may take the lease.
fn check_lease(session: &Session, keys: &Keys, d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    let taken = d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    let id = taken.lease.ok_or("impedance was granted with no lease in the reply")?;
    let holder = d.client.owner().to_string();
    if taken.lease_owner.as_deref() != Some(holder.as_str()) {
        return Err(format!(
            "the lease was granted, but the status names {:?} as its owner",
            taken.lease_owner
        ));
    }
    let guard = guard_of(&taken)?;
    let mut other = RobotClient::connect(session, keys, Duration::from_secs(5)).map_err(|e| e.to_string())?;
    other.set_owner("conformance second client");
    d.sync()?;
    let q0 = d.state().q.clone();
    let refusals = [
        ("impedance", other.set_mode(RobotMode::Impedance).map(|_| ())),
        ("hold", other.set_mode(RobotMode::Hold).map(|_| ())),
        ("reset", other.reset(&q0).map(|_| ())),
    ];
    for (what, r) in &refusals {
        if !refused_as_leased(r, &holder) {
            return Err(format!(
                "the second client's {what} while leased: {r:?}, not a refusal naming `{holder}`"
            ));
        }
    }
    // Its setpoints would be legal ones (half a period's motion at the velocity limit), so that only the
    // lease refuses them.
    let (j, step) = probe(
        &q0,
        info,
        0.5 * info.limits[q0.len() - 1].velocity * guard.setpoint_velocity_scale * info.period,
    );
    let mut foreign_q = q0.clone();
    foreign_q[j] += step;
    let mut foreign = RobotCommand::default();
    impedance_to(&mut foreign, &foreign_q, 1000.0);
    let forged = ((id ^ 0x2545_f491_4f6c_dd1d) & ((1 << 53) - 1)) | 1;
    let before = d.client.status().map_err(|e| e.to_string())?;
    let seq0 = d.state().seq;
    let n = periods(0.1, info.period);
    let (mut sent, mut moved) = (0u32, 0.0_f64);
    let mut send_error = None;
    d.run(n, |s, c| {
        if s.seq > seq0 + 2 {
            moved = moved.max((s.q_desired[j] - q0[j]).abs());
        }
        if s.seq % 4 == 0 {
            foreign.seq = s.seq;
            foreign.lease = if sent % 2 == 0 { 0 } else { forged };
            match other.send(&foreign) {
                Ok(()) => sent += 1,
                Err(e) => send_error = Some(e.to_string()),
            }
        }
        impedance_to(c, &q0, 1000.0)
    })?;
    if let Some(e) = send_error {
        return Err(format!("the second client could not send: {e}"));
    }
    let end_seq = d.state().seq;
    let after = settled_status(d, |s| s.commands_rejected_lease >= before.commands_rejected_lease + sent)?;
    let refused = after.commands_rejected_lease - before.commands_rejected_lease;
    if refused != sent || after.commands_rejected - before.commands_rejected != sent {
        return Err(format!(
            "the second client sent {sent} commands; {refused} refused for the lease, {} rejected in all (last: {:?})",
            after.commands_rejected - before.commands_rejected,
            after.last_rejection
        ));
    }
    if moved > 0.5 * step.abs() {
        return Err(format!(
            "the second client's setpoint took effect: q_desired[{j}] moved {moved:.2e} rad"
        ));
    }
    if d.lockstep && end_seq != seq0 + n as u64 {
        return Err(format!(
            "{n} commands from the holder moved the lockstep clock from {seq0} to {end_seq}: the second client's stepped it"
        ));
    }
    // Released: the old id is refused, the other client may take the lease.
    let released = d.client.set_mode(RobotMode::Hold).map_err(|e| e.to_string())?;
    if released.lease_owner.is_some() || d.client.lease().is_some() {
        return Err(format!("back in hold, the lease is still held by {:?}", released.lease_owner));
    }
    d.sync()?;
    let stale = RobotCommand { seq: d.state().seq, lease: id, ..RobotCommand::step(0) };
    d.client.send(&stale).map_err(|e| e.to_string())?;
    let after_stale = settled_status(d, |s| s.commands_rejected_lease > after.commands_rejected_lease)?;
    if after_stale.commands_rejected_lease != after.commands_rejected_lease + 1 {
        return Err("a command carrying the released lease was not refused".into());
    }
    let next =
        other.set_mode(RobotMode::Impedance).map_err(|e| format!("the second client, after release: {e}"))?;
    if next.lease.is_none_or(|l| l == id) {
        return Err(format!(
            "after release the second client got lease {:?} (the first was {id:#x})",
            next.lease
        ));
    }
    other.set_mode(RobotMode::Hold).map_err(|e| e.to_string())?;
    Ok(format!(
        "second client's impedance, hold and reset refused naming the holder; its {sent} commands (no lease, \
         forged lease) refused and counted, setpoint unmoved ({moved:.1e} rad){}; released lease refused; \
         the second client took a new lease after release",
        if d.lockstep { ", clock unstepped" } else { "" }
    ))
}

/// Setpoints that jump further than the guard's bound, or move faster than the joint's velocity limit
/// (scaled), are refused, counted apart, and change nothing.
fn check_setpoint_limits(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    let status = d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    let guard = guard_of(&status)?;
    d.sync()?;
    let q0 = d.state().q.clone();
    let n = q0.len();
    let j = n - 1;
    let base = RobotCommand::impedance(0, &q0, &vec![1000.0; n], &vec![0.7; n], &vec![0.0; n]);
    let (_, jump) = probe(&q0, info, 1.5 * guard.max_setpoint_jump);
    // Within the jump bound, but as fast as it must be refused even when this client missed periods up to
    // the watchdog (real time): how far the joint may move in that time.
    let (_, fast) = probe(&q0, info, 0.9 * guard.max_setpoint_jump);
    let limit = info.limits[j].velocity * guard.setpoint_velocity_scale;
    let slack = (fast.abs() / limit / info.period).floor();
    let window = if d.lockstep { 1.0 } else { (info.watchdog_timeout / info.period).ceil() };
    if slack <= window {
        return Err(format!(
            "the guard's bounds cannot be told apart: a {:.3} rad step (0.9 × the jump bound) is within the \
             velocity limit {limit:.3} rad/s after {slack} periods",
            fast.abs()
        ));
    }
    let mut cases = Vec::new();
    for step in [jump, fast] {
        let mut c = base.clone();
        c.q_desired[j] += step;
        cases.push(c);
    }
    let before = d.client.status().map_err(|e| e.to_string())?;
    let mut moved = 0.0_f64;
    for bad in &cases {
        let mut first = true;
        d.run(2, |s, c| {
            moved = moved.max((s.q_desired[j] - q0[j]).abs());
            *c = if std::mem::take(&mut first) { bad.clone() } else { base.clone() };
        })?;
    }
    d.run(periods(0.02, info.period), |s, c| {
        moved = moved.max((s.q_desired[j] - q0[j]).abs());
        *c = base.clone()
    })?;
    let after = settled_status(d, |s| s.commands_rejected_motion >= before.commands_rejected_motion + 2)?;
    let refused = after.commands_rejected_motion - before.commands_rejected_motion;
    if refused != 2 || after.commands_rejected - before.commands_rejected != 2 {
        return Err(format!(
            "a {jump:+.3} rad jump and a {fast:+.3} rad step in one period: {refused} refused for motion, {} \
             rejected in all (last: {:?})",
            after.commands_rejected - before.commands_rejected,
            after.last_rejection
        ));
    }
    if moved > 1e-3 * guard.max_setpoint_jump {
        return Err(format!("a refused setpoint took effect: q_desired[{j}] moved {moved:.2e} rad"));
    }
    Ok(format!(
        "a {jump:+.3} rad jump (bound {} rad) and a {fast:+.3} rad step in one period ({:.0} rad/s, limit \
         {limit:.2}) refused and counted; setpoint unmoved",
        guard.max_setpoint_jump,
        fast.abs() / info.period
    ))
}

/// A lease holder gone silent (lockstep: it stops answering; real time: it never streamed) loses the
/// lease after the lease watchdog's wall time, and the arm holds (reason watchdog).
fn check_lease_watchdog(d: &mut Driver, info: &RobotInfo) -> CheckOutcome {
    let status = d.client.set_mode(RobotMode::Impedance).map_err(|e| e.to_string())?;
    let guard = guard_of(&status)?;
    let id = status.lease.ok_or("impedance was granted with no lease in the reply")?;
    let timeout = Duration::from_secs_f64(guard.lease_watchdog_timeout);
    d.sync()?;
    let q0 = d.state().q.clone();
    if d.lockstep {
        d.run(periods(0.02, info.period), |_, c| impedance_to(c, &q0, 1000.0))?;
    }
    let silent_since = Instant::now();
    let deadline = silent_since + timeout + Duration::from_secs(2);
    let held_after = loop {
        match d.client.next_state(Duration::from_millis(200)) {
            Ok(Some(s)) if s.mode == RobotMode::Hold => break silent_since.elapsed(),
            Ok(_) if Instant::now() < deadline => {}
            Ok(_) => {
                return Err(format!(
                    "silent for {:?} (lease watchdog {timeout:?}): mode {}",
                    silent_since.elapsed(),
                    d.state().mode.as_str()
                ))
            }
            Err(e) => return Err(e.to_string()),
        }
    };
    let s = d.state();
    if s.hold_reason != HoldReason::Watchdog {
        return Err(format!("held after {held_after:?}, reason {:?} (expected watchdog)", s.hold_reason));
    }
    if held_after < timeout.mul_f64(0.9) {
        return Err(format!("held after {held_after:?}, before the lease watchdog's {timeout:?}"));
    }
    let before = d.client.status().map_err(|e| e.to_string())?;
    if let Some(owner) = before.lease_owner {
        return Err(format!("the lease watchdog held the arm but `{owner}` still holds the lease"));
    }
    d.client
        .send(&RobotCommand { seq: s.seq, lease: id, ..RobotCommand::step(0) })
        .map_err(|e| e.to_string())?;
    let after = settled_status(d, |s| s.commands_rejected_lease > before.commands_rejected_lease)?;
    if after.commands_rejected_lease != before.commands_rejected_lease + 1 {
        return Err("a command carrying the lease the watchdog freed was not refused".into());
    }
    Ok(format!(
        "holder silent → damped hold after {:.0} ms (lease watchdog {:.0} ms), lease freed, its id refused",
        held_after.as_secs_f64() * 1e3,
        timeout.as_secs_f64() * 1e3
    ))
}
