//! The plant's zenoh wiring: the robot keys served around one [`ControlLoop`] that owns the [`Plant`].
//!
//! **Real time**: subscribers and queryables only forward events into the control thread's queue; that
//! thread alone touches the plant (it holds the loop's lock for its whole life), so the loop never waits
//! on the network and keeps the wall-clock schedule.
//!
//! **Lockstep**: the command answering state k *is* the clock, so the command subscriber's callback runs
//! period k itself on zenoh's receiving thread: decode, integrate, publish state k+1. Handing the command
//! to a control thread would cost one more thread wake-up per period (this process's threads scheduled 7
//! times a period instead of 5; on the 2-core development machine ~25 µs, a fifth of a zenoh round trip:
//! docs/BENCHMARKS.md, `lockstep`). Disturbances are applied in their callback too, so that a disturbance
//! and the step command sent after it by the same client (the simulated human) reach the plant in that
//! order. The control thread keeps what has no deadline: mode requests, republishing a state nobody
//! answered, shutdown. Both take the loop's lock for one event or one period; a period's publication
//! waits only when zenoh's queue to a subscriber is full (lockstep's streams block rather than lose a
//! sample).
//!
//! Every command and mode request passes the robot's guard first ([`CommandGuard`]: the lease, the
//! setpoint's jump and velocity, the lease watchdog), the same one the FRI bridge keeps. Lockstep's
//! lease watchdog runs on the control thread, which wakes at least every republish interval anyway; it
//! reads the wall clock only, so a run without a fault steps exactly as before.
//!
//! See `docs/protocol.md` for the keys and payloads.

use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use protocol::codec::{cdr_encoding, check_cdr_encoding, decode_cdr_into, encode_cdr, CdrMessage, CdrWriter};
use protocol::msg::robot::{
    ClockMode, Disturbance, HoldReason, JointLimits, ModeRequest, ModeStatus, RobotCommand, RobotState,
};
use protocol::msg::ErrorReply;
use protocol::realtime::{precise_timers, LatencyHistogram, RESYNC_AFTER_PERIODS};
use protocol::session::{declare_alive, declare_control_publisher, ControlLinkArgs, LOW_LATENCY_MAX_MESSAGE};
use protocol::zenoh::bytes::{Encoding, ZBytes};
use protocol::zenoh::pubsub::Publisher;
use protocol::zenoh::{Session, Wait};
use protocol::Keys;

use crate::plant::Plant;
use protocol::robot_side::{
    mode_is_commanded, seq_verdict, serve_info, serve_mode, CommandGuard, GuardOptions, ModeReply,
    RealtimeMonitor, SeqVerdict,
};

/// How the node runs the plant.
#[derive(Clone, Debug)]
pub struct NodeOptions {
    pub clock: ClockMode,
    /// Real time: silence after which a commanding client is considered gone and the arm holds.
    pub watchdog_timeout: Duration,
    /// Lockstep: while waiting for a command, republish the current state this often, so that a client
    /// that joined late (or lost a sample) can answer it.
    pub republish_interval: Duration,
    /// Instance name in the liveliness token `reach/alive/plant-sim/{instance}`.
    pub instance: String,
    /// The session asks for zenoh's low-latency transport (`--low-latency-link`), whose links carry no
    /// message over [`LOW_LATENCY_MAX_MESSAGE`]: the robot's info must fit.
    pub low_latency_link: bool,
    /// The setpoint limits and the lease watchdog.
    pub guard: GuardOptions,
}

impl Default for NodeOptions {
    fn default() -> Self {
        Self {
            clock: ClockMode::Lockstep,
            watchdog_timeout: Duration::from_millis(20),
            republish_interval: Duration::from_millis(50),
            instance: protocol::keys::DEFAULT_ROBOT.into(),
            low_latency_link: false,
            guard: GuardOptions::default(),
        }
    }
}

/// What reaches the control thread.
enum Event {
    /// A command, with the moment zenoh delivered it to this process (real time measures the command
    /// latency to that moment, not to when the control thread got round to it).
    Command(ZBytes, Encoding, Instant),
    Disturbance(ZBytes, Encoding),
    Mode(ModeRequest, ModeReply),
    Shutdown,
}

/// Serve the robot keys for `plant` until `shutdown` resolves; returns the plant as it ended.
pub async fn serve(
    session: Session,
    keys: Keys,
    plant: Plant,
    options: NodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<Plant> {
    let (tx, rx) = mpsc::channel::<Event>();
    let info = plant.robot_info(keys.robot(), options.clock, options.watchdog_timeout.as_secs_f64());
    if options.low_latency_link {
        // The info reply is the one large message the robot sends; past the limit the executor's end
        // of a low-latency link would drop the link, so refuse here, where the cause is known.
        let size = serde_json::to_vec(&info)?.len();
        anyhow::ensure!(
            size <= LOW_LATENCY_MAX_MESSAGE,
            "--low-latency-link: the robot's info ({size} bytes, most of it the URDF) is larger than a low-latency link carries ({LOW_LATENCY_MAX_MESSAGE} bytes); run without --low-latency-link, or strip the URDF (comments, unused elements)"
        );
    }
    let lockstep = options.clock == ClockMode::Lockstep;
    let state_pub = declare_control_publisher(
        &session,
        keys.state(),
        cdr_encoding::<RobotState>(),
        lockstep,
        ControlLinkArgs { low_latency_link: options.low_latency_link },
    )?;
    let limits = info.limits.clone();
    let core = Arc::new(Mutex::new(ControlLoop::new(plant, state_pub, options.clone(), limits)));

    type Sample = protocol::zenoh::sample::Sample;
    let commands = session.declare_subscriber(keys.command());
    let commands = if lockstep {
        let core = core.clone();
        commands
            .callback(move |s: Sample| {
                let mut c = lock(&core);
                if c.handle_command(s.payload(), s.encoding(), Instant::now()) == Next::Step {
                    c.plant.step();
                    c.publish();
                }
            })
            .await
    } else {
        let tx = tx.clone();
        commands
            .callback(move |s: Sample| {
                let _ = tx.send(Event::Command(s.payload().clone(), s.encoding().clone(), Instant::now()));
            })
            .await
    }
    .map_err(|e| anyhow::anyhow!("declare command subscriber: {e}"))?;
    let disturbances = session.declare_subscriber(keys.disturbance());
    let disturbances = if lockstep {
        let core = core.clone();
        disturbances
            .callback(move |s: Sample| lock(&core).handle_disturbance(s.payload(), s.encoding()))
            .await
    } else {
        let tx = tx.clone();
        disturbances
            .callback(move |s: Sample| {
                let _ = tx.send(Event::Disturbance(s.payload().clone(), s.encoding().clone()));
            })
            .await
    }
    .map_err(|e| anyhow::anyhow!("declare disturbance subscriber: {e}"))?;

    let info_task = tokio::spawn(serve_info(session.clone(), keys.info(), info));
    let mode_task = tokio::spawn({
        let tx = tx.clone();
        serve_mode(session.clone(), keys.mode(), "plant", move |req, reply| {
            tx.send(Event::Mode(req, reply)).is_ok()
        })
    });
    let _alive = declare_alive(&session, &keys, "plant-sim", &options.instance).await?;

    let control = std::thread::Builder::new().name("plant-control".into()).spawn({
        let core = core.clone();
        move || match options.clock {
            ClockMode::Lockstep => run_lockstep(&core, &rx, options.republish_interval),
            ClockMode::Realtime => {
                precise_timers();
                lock(&core).run_realtime(&rx)
            }
        }
    })?;
    tracing::info!(robot = keys.robot(), "plant serving {}", keys.state());

    shutdown.await;
    let _ = tx.send(Event::Shutdown);
    info_task.abort();
    mode_task.abort();
    tokio::task::spawn_blocking(move || control.join())
        .await?
        .map_err(|_| anyhow::anyhow!("the plant control thread panicked"))?;
    drop((commands, disturbances));
    let plant = lock(&core).plant.clone();
    Ok(plant)
}

/// The loop's lock. A panic while it was held (a bug) leaves the plant as the panic found it; serving on
/// is better than taking the robot keys down with it.
fn lock(core: &Mutex<ControlLoop>) -> MutexGuard<'_, ControlLoop> {
    core.lock().unwrap_or_else(|p| p.into_inner())
}

/// Lockstep's control thread: mode requests in order, and state k republished every `interval` while no
/// command has answered it (so a client that joined late, or lost a sample, can). The periods themselves
/// run in the command callback (module documentation).
fn run_lockstep(core: &Mutex<ControlLoop>, rx: &Receiver<Event>, interval: Duration) {
    lock(core).publish();
    loop {
        let wait = (lock(core).last_published + interval).saturating_duration_since(Instant::now());
        match rx.recv_timeout(wait) {
            Ok(event) => {
                let mut c = lock(core);
                match c.handle(event) {
                    Next::Stop => return,
                    Next::Republish => c.publish(),
                    Next::Step | Next::Continue => {}
                }
            }
            Err(RecvTimeoutError::Timeout) => {
                let mut c = lock(core);
                if c.last_published.elapsed() >= interval {
                    c.publish();
                }
            }
            Err(RecvTimeoutError::Disconnected) => return,
        }
        let mut c = lock(core);
        if c.lease_watchdog(Instant::now()) {
            c.publish();
        }
    }
}

/// Logs a repeated warning at most once a second, with the count of those suppressed.
struct RateLimited {
    last: Option<Instant>,
    suppressed: u64,
}

impl RateLimited {
    fn warn(&mut self, what: &str, reason: &dyn std::fmt::Display) {
        let now = Instant::now();
        if self.last.is_none_or(|t| now.duration_since(t) >= Duration::from_secs(1)) {
            if self.suppressed > 0 {
                tracing::warn!("{what}: {reason} (and {} more since the last report)", self.suppressed);
            } else {
                tracing::warn!("{what}: {reason}");
            }
            self.last = Some(now);
            self.suppressed = 0;
        } else {
            self.suppressed += 1;
        }
    }
}

/// The plant, the reusable buffers and the clock's bookkeeping: what a period touches.
struct ControlLoop {
    plant: Plant,
    state_pub: Publisher<'static>,
    options: NodeOptions,
    /// The robot's joint limits as its info states them (what the guard checks setpoints against).
    limits: Vec<JointLimits>,
    guard: CommandGuard,
    state: RobotState,
    command: RobotCommand,
    disturbance: Disturbance,
    writer: CdrWriter,
    rejections: RateLimited,
    monitor: RealtimeMonitor,
    /// Real time: when the newest state was published (until a command answers it), and the latencies.
    published_at: Option<Instant>,
    /// When a state was last published (lockstep republishes after `republish_interval` of silence).
    last_published: Instant,
    latency: LatencyHistogram,
    /// Real time: how late the loop woke at the end of each period (its own scheduling jitter).
    wake_lateness: LatencyHistogram,
}

/// What handling one event asks of the loop.
#[derive(PartialEq, Eq)]
enum Next {
    Continue,
    /// Lockstep: the command answering the current state was accepted: integrate.
    Step,
    /// A mode request changed what the state shows: publish it again now.
    Republish,
    Stop,
}

impl ControlLoop {
    fn new(
        plant: Plant,
        state_pub: Publisher<'static>,
        options: NodeOptions,
        limits: Vec<JointLimits>,
    ) -> Self {
        let dof = plant.dof();
        let monitor = RealtimeMonitor::new(options.watchdog_timeout);
        Self {
            plant,
            state_pub,
            guard: CommandGuard::new(options.guard),
            limits,
            options,
            state: RobotState::zeroed(dof),
            command: RobotCommand::default(),
            disturbance: Disturbance::default(),
            writer: CdrWriter::new(),
            rejections: RateLimited { last: None, suppressed: 0 },
            monitor,
            published_at: None,
            last_published: Instant::now(),
            latency: LatencyHistogram::default(),
            wake_lateness: LatencyHistogram::default(),
        }
    }

    fn publish(&mut self) {
        self.plant.state_into(&mut self.state);
        let bytes = encode_cdr(&self.state, &mut self.writer);
        let now = Instant::now();
        self.published_at = Some(now);
        self.last_published = now;
        // zenoh takes ownership of each payload: this copy is the one allocation per period.
        if let Err(e) = self.state_pub.put(bytes.to_vec()).wait() {
            tracing::warn!("could not publish state {}: {e}", self.state.seq);
        }
    }

    fn reject(&mut self, reason: String) {
        self.rejections.warn("command rejected", &reason);
        let c = self.plant.counters_mut();
        c.rejected += 1;
        c.last_rejection = Some(reason);
    }

    fn decode<M: CdrMessage>(bytes: &ZBytes, enc: &Encoding, into: &mut M) -> Result<(), String> {
        check_cdr_encoding::<M>(enc).map_err(|e| e.to_string())?;
        decode_cdr_into(&bytes.to_bytes(), into).map_err(|e| e.to_string())
    }

    fn handle(&mut self, event: Event) -> Next {
        match event {
            Event::Shutdown => Next::Stop,
            Event::Command(bytes, enc, arrived) => self.handle_command(&bytes, &enc, arrived),
            Event::Disturbance(bytes, enc) => {
                self.handle_disturbance(&bytes, &enc);
                Next::Continue
            }
            Event::Mode(req, reply) => {
                let result = self.handle_mode(&req);
                // A request without mode or reset only reads the status.
                let changed = result.is_ok() && (req.mode.is_some() || req.reset.is_some());
                let _ = reply.send(result);
                if changed {
                    self.monitor.on_mode_change();
                    Next::Republish
                } else {
                    Next::Continue
                }
            }
        }
    }

    fn handle_disturbance(&mut self, bytes: &ZBytes, enc: &Encoding) {
        let mut d = std::mem::take(&mut self.disturbance);
        let r = Self::decode(bytes, enc, &mut d)
            .and_then(|()| self.plant.apply_disturbance(&d).map_err(|e| e.to_string()));
        self.disturbance = d;
        if let Err(e) = r {
            self.rejections.warn("disturbance rejected", &e);
        }
    }

    fn handle_command(&mut self, bytes: &ZBytes, enc: &Encoding, arrived: Instant) -> Next {
        let mut cmd = std::mem::take(&mut self.command);
        let next = match Self::decode(bytes, enc, &mut cmd) {
            Err(e) => {
                self.reject(e);
                Next::Continue
            }
            Ok(()) => {
                let k = self.plant.seq();
                if let Err(e) = self.guard.admit_sender(&cmd, arrived) {
                    // Not the commanding client's: it takes no effect, not even as a lockstep step.
                    self.reject(e.to_string());
                    self.command = cmd;
                    return Next::Continue;
                }
                match seq_verdict(cmd.seq, k) {
                    SeqVerdict::Ahead => {
                        self.reject(format!("command seq {} is ahead of the robot's state seq {k}", cmd.seq));
                        Next::Continue
                    }
                    // Lockstep: a resend of an answered state; nothing to do.
                    SeqVerdict::Stale if self.options.clock == ClockMode::Lockstep => Next::Continue,
                    verdict => {
                        let checked = self.guard.check(
                            &cmd,
                            self.plant.mode(),
                            &self.plant.target().q_desired,
                            &self.limits,
                            self.plant.settings().max_stiffness,
                            self.plant.period(),
                        );
                        match checked.map(|()| self.plant.apply_command(&cmd)) {
                            Ok(Ok(())) => self.guard.accepted(&cmd),
                            // Counted by the plant; the previous command stays in effect.
                            Ok(Err(e)) => self.rejections.warn("command rejected", &e),
                            Err(e) => self.reject(e.to_string()),
                        }
                        if self.options.clock == ClockMode::Realtime {
                            if verdict == SeqVerdict::Current {
                                if let Some(at) = self.published_at.take() {
                                    self.latency.record(arrived.saturating_duration_since(at));
                                }
                            }
                            let now = Duration::from_secs_f64(self.plant.time());
                            if self.monitor.on_command(verdict, now) {
                                self.plant.counters_mut().late += 1;
                            }
                            Next::Continue
                        } else {
                            // Lockstep: even a rejected command answers state k, so the robot keeps
                            // running (with the previous command) and the client stays in step.
                            Next::Step
                        }
                    }
                }
            }
        };
        self.command = cmd;
        next
    }

    fn handle_mode(&mut self, req: &ModeRequest) -> Result<ModeStatus, ErrorReply> {
        let now = Instant::now();
        self.guard.admit_mode(req, now)?;
        if let Some(reset) = &req.reset {
            self.plant
                .reset(&reset.q, reset.qd.as_deref())
                .map_err(|e| ErrorReply::new("bad_request", format!("reset refused: {e}")))?;
            tracing::info!("reset to {:?}", reset.q);
        }
        if let Some(mode) = req.mode {
            self.plant.set_mode(mode);
            tracing::info!("mode {}", mode.as_str());
        }
        let lease = self.guard.mode_applied(req, self.plant.mode(), self.plant.seq(), now);
        let mut status = self.status();
        self.guard.annotate(&mut status, lease);
        Ok(status)
    }

    /// The lease holder has been silent for the lease watchdog: hold (reason watchdog) and free the
    /// lease. Returns whether it fired.
    fn lease_watchdog(&mut self, now: Instant) -> bool {
        if !self.guard.watchdog_due(now) {
            return false;
        }
        let owner = self.guard.lease.holder().map(|h| h.owner.clone()).unwrap_or_default();
        tracing::warn!(
            "lease watchdog: no command from `{owner}` for {:?}; holding the arm and freeing its lease",
            self.options.guard.lease_watchdog
        );
        self.plant.hold(HoldReason::Watchdog);
        self.guard.follow(self.plant.mode(), self.plant.seq());
        self.monitor.on_mode_change();
        true
    }

    fn status(&self) -> ModeStatus {
        let c = self.plant.counters();
        let mut status = ModeStatus {
            mode: self.plant.mode(),
            hold_reason: self.plant.hold_reason(),
            seq: self.plant.seq(),
            time: self.plant.time(),
            commands_rejected: c.rejected,
            commands_late: c.late,
            commands_missed: c.missed,
            last_rejection: c.last_rejection.clone(),
            command_latency: self.latency.summary(),
            bridge_latency: None,
            wake_lateness: self.wake_lateness.summary(),
            periods_streamed: self.monitor.periods_streamed,
            periods_stale: self.monitor.periods_stale,
            ..ModeStatus::default()
        };
        self.guard.annotate(&mut status, None);
        status
    }

    fn run_realtime(&mut self, rx: &Receiver<Event>) {
        let period = Duration::from_secs_f64(self.plant.period());
        let mut next = Instant::now() + period;
        self.publish();
        loop {
            // Handle events until the period ends.
            loop {
                let now = Instant::now();
                if now >= next {
                    break;
                }
                match rx.recv_timeout(next - now) {
                    Ok(event) => {
                        if self.handle(event) == Next::Stop {
                            return;
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => break,
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            }
            self.wake_lateness.record(Instant::now().saturating_duration_since(next));
            let now = Duration::from_secs_f64(self.plant.time() + self.plant.period());
            let outcome = self.monitor.end_period(self.plant.mode(), now);
            if outcome.missed {
                self.plant.counters_mut().missed += 1;
            }
            if outcome.watchdog && mode_is_commanded(self.plant.mode()) {
                tracing::warn!(
                    "watchdog: no command for {:?}; holding the arm",
                    self.options.watchdog_timeout
                );
                self.plant.hold(HoldReason::Watchdog);
                self.guard.follow(self.plant.mode(), self.plant.seq());
            }
            // A holder that took the lease but never streamed (the watchdog above watches streams).
            self.lease_watchdog(Instant::now());
            self.plant.step();
            self.publish();
            next += period;
            // After a stall (e.g. the machine was suspended) restart the schedule instead of bursting.
            let now = Instant::now();
            if now > next + RESYNC_AFTER_PERIODS * period {
                tracing::warn!("control loop fell {:?} behind; resynchronising", now - next);
                next = now + period;
            }
        }
    }
}
