//! The simulated KUKA robot controller (KRC 2lr) side of FRI 1.x: `plant-sim run --fri REMOTE` serves
//! the same [`Plant`] to a remote PC over UDP, as a real LWR 4+ does, instead of on reach's robot keys.
//! A robot bridge (`fri-bridge`) on the remote side then speaks the robot keys for it.
//!
//! What a real KRC does, and this one too:
//! - every cycle it sends a measured-data packet (`fri::MsrData`: measured and commanded joint positions,
//!   measured torques, estimated external torques, mass matrix and gravity, interface state and quality,
//!   the KRL program's exchange values) to the remote and takes the newest command packet answering it;
//! - commands act only in FRI's **command state**, which the KRL program enters (`FRISTART`) on the
//!   remote's request at ok quality or better and leaves (`FRISTOP`) on request or when the quality becomes
//!   unacceptable; in the monitor state the KRL program holds the arm where it is;
//! - the quality is the KRC's rating of the answers to its last 100 packets ([`LinkQuality`]).
//!
//! The exchange values are the lab's KRL program's (`docs/real-robot.md`, `fri::krl`). Two simulator-only
//! extras ride on them, which a real KRL program never sets: the marker that this KRC is a simulation
//! (so the bridge offers `reset`), and the reset itself (the remote's token and target configuration).
//! The simulated human's hand stays what it is, physics: its torques arrive on the robot's `disturbance`
//! key straight from zenoh, not through the bridge.
//!
//! Clocks. **Lockstep**: send the packet of state k, wait for the command answering it (resending the
//! packet every `republish_interval`), apply it, integrate one period: deterministic, as the plant's own
//! node. **Real time**: integrate every period on the wall clock with the newest command; an unanswered
//! packet counts against the quality.

use std::net::{SocketAddr, UdpSocket};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use fri::{cmd_flags, control, krl, CmdData, InterfaceState, MsrData, Quality, DOF, MSR_SIZE};
use protocol::codec::{check_cdr_encoding, decode_cdr_into};
use protocol::msg::robot::{ClockMode, CommandKind, Disturbance, RobotCommand, RobotMode};
use protocol::realtime::{precise_timers, LatencyHistogram, RESYNC_AFTER_PERIODS};
use protocol::session::declare_alive;
use protocol::zenoh::bytes::{Encoding, ZBytes};
use protocol::zenoh::Session;
use protocol::Keys;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_model::dynamics::{self, DynamicsData};

use crate::plant::Plant;

/// Packets the quality is rated over (`friComm.h`: "average rating over the last 100 packets").
pub const QUALITY_WINDOW: usize = 100;

/// The KRC's rating of the link: which of its last [`QUALITY_WINDOW`] packets were answered in their cycle.
///
/// KUKA names the four levels but does not publish the thresholds; these are this simulation's: every
/// answer in the window → perfect, ≤ 5 % missing → ok, ≤ 20 % → bad, more → unacceptable (commanding
/// not allowed). Lockstep answers every packet and so stays perfect.
#[derive(Clone, Debug)]
pub struct LinkQuality {
    answered: [bool; QUALITY_WINDOW],
    next: usize,
    filled: usize,
    pub miss_counter: u32,
}

impl Default for LinkQuality {
    fn default() -> Self {
        Self { answered: [false; QUALITY_WINDOW], next: 0, filled: 0, miss_counter: 0 }
    }
}

impl LinkQuality {
    /// The cycle of one packet ended, answered in time or not.
    pub fn record(&mut self, answered: bool) {
        self.answered[self.next] = answered;
        self.next = (self.next + 1) % QUALITY_WINDOW;
        self.filled = (self.filled + 1).min(QUALITY_WINDOW);
        if !answered {
            self.miss_counter = self.miss_counter.saturating_add(1);
        }
    }
    /// The share of the window's packets that went unanswered (0 before any packet).
    pub fn miss_rate(&self) -> f64 {
        if self.filled == 0 {
            return 0.0;
        }
        let missed = self.answered[..self.filled].iter().filter(|a| !**a).count();
        missed as f64 / self.filled as f64
    }
    pub fn quality(&self) -> Quality {
        let r = self.miss_rate();
        if r == 0.0 {
            return Quality::Perfect;
        }
        match r {
            r if r <= 0.05 => Quality::Ok,
            r if r <= 0.20 => Quality::Bad,
            _ => Quality::Unacceptable,
        }
    }
}

/// The lab's KRL program as a state machine: `FRIOPEN` (monitor), then `FRISTART` when the remote asks
/// for joint impedance at ok quality or better, `FRISTOP` when it asks to stop or the quality becomes
/// unacceptable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KrlProgram {
    pub state: InterfaceState,
}

impl Default for KrlProgram {
    fn default() -> Self {
        Self { state: InterfaceState::Monitor }
    }
}

impl KrlProgram {
    /// One cycle of the program with the remote's latest exchange values and the link's quality. Returns
    /// whether the interface state changed.
    pub fn cycle(&mut self, from_remote: &fri::KrlData, quality: Quality) -> bool {
        let before = self.state;
        let request = from_remote.int[krl::REQUEST];
        self.state = match self.state {
            InterfaceState::Command if request == krl::REQUEST_STOP || quality == Quality::Unacceptable => {
                InterfaceState::Monitor
            }
            InterfaceState::Monitor | InterfaceState::Off
                if request == krl::REQUEST_START
                    && from_remote.int[krl::STRATEGY] == krl::STRATEGY_JOINT_IMPEDANCE
                    && quality >= Quality::Ok =>
            {
                InterfaceState::Command
            }
            s => s,
        };
        self.state != before
    }
}

/// How the simulated KRC runs.
#[derive(Clone, Debug)]
pub struct KrcOptions {
    pub clock: ClockMode,
    /// Where the remote PC listens (the bridge's FRI endpoint).
    pub remote: SocketAddr,
    /// This KRC's own UDP endpoint.
    pub bind: SocketAddr,
    /// Lockstep: resend the current packet this often while no answer comes.
    pub republish_interval: Duration,
    /// Probability that a packet is lost, in each direction.
    pub loss: f64,
    /// Real time: each packet leaves up to this much after its cycle starts (uniform).
    pub jitter: Duration,
    /// Seed of the loss and jitter.
    pub seed: u64,
    /// Instance name in the liveliness token `reach/alive/plant-sim/{instance}`.
    pub instance: String,
    /// Mark the packets as a simulator's (`$FRI_TO_INT[SIMULATOR]`), so that the bridge offers reset.
    /// Without the mark this KRC stands in for a real one: the bridge refuses reset, as in the lab.
    pub simulator_mark: bool,
}

impl KrcOptions {
    pub fn check(&self) -> anyhow::Result<()> {
        anyhow::ensure!(
            (0.0..1.0).contains(&self.loss),
            "--fri-loss must be a probability in [0, 1), got {}",
            self.loss
        );
        anyhow::ensure!(
            self.jitter < Duration::from_millis(100),
            "--fri-jitter-ms must be below 100 ms, got {:?}",
            self.jitter
        );
        Ok(())
    }
}

/// Serve `plant` as a KRC to the remote until `shutdown` resolves; returns the plant as it ended.
/// The zenoh session carries only what is physics, not robot interface: the simulated human's hand on
/// the `disturbance` key, and this process's liveliness token.
pub async fn serve(
    session: Session,
    keys: Keys,
    plant: Plant,
    options: KrcOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<Plant> {
    options.check()?;
    anyhow::ensure!(
        plant.dof() == DOF,
        "FRI 1.x carries {DOF} joints; this robot has {} (--urdf)",
        plant.dof()
    );
    let socket = UdpSocket::bind(options.bind)
        .map_err(|e| anyhow::anyhow!("bind the KRC's FRI endpoint {}: {e}", options.bind))?;
    // A bounded channel is an array allocated once: nothing is allocated per datagram.
    let (tx, rx) = mpsc::sync_channel::<Event>(EVENT_QUEUE);
    // The datagrams reach the control thread through the channel it waits on, whose timeout is precise
    // (a futex): a socket's own receive timeout counts in the kernel's ticks (10 ms here), far coarser
    // than the 1 ms cycle.
    let receiver = socket.try_clone()?;
    std::thread::Builder::new().name("krc-udp".into()).spawn({
        let tx = tx.clone();
        move || {
            let mut buf = [0u8; DATAGRAM_MAX];
            loop {
                match receiver.recv_from(&mut buf) {
                    Ok((len, from)) => {
                        if tx.send(Event::Datagram(Datagram { len, from, bytes: buf })).is_err() {
                            return;
                        }
                    }
                    // A previous send to a closed port reports here on Linux; the remote may come back.
                    Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
                    Err(e) => {
                        tracing::error!("the KRC's FRI socket failed: {e}");
                        return;
                    }
                }
            }
        }
    })?;
    let _disturbances = session
        .declare_subscriber(keys.disturbance())
        .callback({
            let tx = tx.clone();
            move |s: protocol::zenoh::sample::Sample| {
                let _ = tx.send(Event::Disturbance(s.payload().clone(), s.encoding().clone()));
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("declare disturbance subscriber: {e}"))?;
    let _alive = declare_alive(&session, &keys, "plant-sim", &options.instance).await?;
    tracing::info!(
        "simulated KRC on udp {} sending FRI to {} ({:?})",
        socket.local_addr()?,
        options.remote,
        options.clock
    );
    let control = std::thread::Builder::new().name("krc-control".into()).spawn(move || {
        if options.clock == ClockMode::Realtime {
            precise_timers();
        }
        Krc::new(plant, socket, rx, options).run()
    })?;
    shutdown.await;
    let _ = tx.send(Event::Shutdown);
    let plant = tokio::task::spawn_blocking(move || control.join())
        .await?
        .map_err(|_| anyhow::anyhow!("the KRC control thread panicked"))?;
    Ok(plant)
}

/// Events queued for the control thread at most (datagrams and the human's pushes; it drains them every
/// cycle).
const EVENT_QUEUE: usize = 1024;
/// The largest datagram taken whole; a longer one arrives cut to this and is refused for its size.
const DATAGRAM_MAX: usize = 1024;

struct Datagram {
    len: usize,
    from: SocketAddr,
    bytes: [u8; DATAGRAM_MAX],
}

// The datagram travels by value: the bounded channel's slots are allocated once, where a boxed one would
// allocate per datagram.
#[allow(clippy::large_enum_variant)]
enum Event {
    Datagram(Datagram),
    Disturbance(ZBytes, Encoding),
    Shutdown,
}

/// The KRC's control thread: the plant, the socket, the KRL program, the link's bookkeeping, and the
/// buffers, all reused (nothing allocates per cycle beyond zenoh's own samples).
struct Krc {
    plant: Plant,
    socket: UdpSocket,
    rx: Receiver<Event>,
    options: KrcOptions,
    rng: ChaCha8Rng,
    program: KrlProgram,
    quality: LinkQuality,
    msr: MsrData,
    cmd: CmdData,
    /// The remote's exchange values of the newest command packet (what the KRL program reads).
    from_remote: fri::KrlData,
    /// The KRL program's own setpoint: where the arm was when command mode began (`$AXIS_ACT_CMD`).
    krl_setpoint: [f32; DOF],
    last_reset_token: i32,
    /// The latest accepted command answered the packet now current.
    answered: bool,
    /// Real time: when the current packet left, and how long after it its answer came (the whole
    /// command path as the KRC sees it: to the remote, its client, and back).
    sent_at: Instant,
    round_trip: LatencyHistogram,
    command: RobotCommand,
    disturbance: Disturbance,
    dynamics: DynamicsData,
    msr_buf: [u8; MSR_SIZE],
    rejected_datagrams: u64,
}

impl Krc {
    fn new(plant: Plant, socket: UdpSocket, rx: Receiver<Event>, options: KrcOptions) -> Self {
        let dynamics = DynamicsData::new(plant.controller_model());
        let rng = ChaCha8Rng::seed_from_u64(options.seed);
        let mut krc = Self {
            plant,
            socket,
            rx,
            options,
            rng,
            program: KrlProgram::default(),
            quality: LinkQuality::default(),
            msr: MsrData::default(),
            cmd: CmdData::default(),
            from_remote: fri::KrlData::default(),
            krl_setpoint: [0.0; DOF],
            last_reset_token: 0,
            answered: false,
            sent_at: Instant::now(),
            round_trip: LatencyHistogram::default(),
            command: RobotCommand::default(),
            disturbance: Disturbance::default(),
            dynamics,
            msr_buf: [0; MSR_SIZE],
            rejected_datagrams: 0,
        };
        krc.latch_krl_setpoint();
        krc
    }

    fn run(mut self) -> Plant {
        let result = match self.options.clock {
            ClockMode::Lockstep => self.run_lockstep(),
            ClockMode::Realtime => self.run_realtime(),
        };
        if let Err(e) = result {
            tracing::error!("the simulated KRC stopped: {e}");
        }
        if let Some(l) = self.round_trip.summary() {
            tracing::info!(
                "FRI round trip (packet out → its answer in): {} answers, p50 {} µs, p99 {} µs, max {} µs; \
                 {} packets unanswered in their cycle",
                l.count,
                l.p50_us,
                l.p99_us,
                l.max_us,
                self.quality.miss_counter
            );
        }
        self.plant
    }

    fn latch_krl_setpoint(&mut self) {
        for (s, q) in self.krl_setpoint.iter_mut().zip(self.plant.q_measured()) {
            *s = *q as f32;
        }
    }

    fn apply_disturbance(&mut self, bytes: &ZBytes, enc: &Encoding) {
        let mut d = std::mem::take(&mut self.disturbance);
        let r = check_cdr_encoding::<Disturbance>(enc)
            .map_err(|e| e.to_string())
            .and_then(|()| decode_cdr_into(&bytes.to_bytes(), &mut d).map_err(|e| e.to_string()))
            .and_then(|()| self.plant.apply_disturbance(&d).map_err(|e| e.to_string()));
        self.disturbance = d;
        if let Err(e) = r {
            tracing::warn!("disturbance rejected: {e}");
        }
    }

    /// The next event within `timeout`, the human's pushes applied on the way. `Ok(None)`: the timeout
    /// passed; `Ok(Some(true))`: `self.cmd` holds a new command packet; `Err(())`: shut down.
    fn next_event(&mut self, timeout: Duration) -> Result<Option<bool>, ()> {
        match self.rx.recv_timeout(timeout) {
            Err(RecvTimeoutError::Timeout) => Ok(None),
            Err(RecvTimeoutError::Disconnected) | Ok(Event::Shutdown) => Err(()),
            Ok(Event::Disturbance(bytes, enc)) => {
                self.apply_disturbance(&bytes, &enc);
                Ok(Some(false))
            }
            Ok(Event::Datagram(d)) => Ok(Some(self.datagram(&d))),
        }
    }

    /// Apply every push that is queued (the human sends the push of a period before its command).
    /// Datagrams queued behind them wait for the loop. Returns false on shutdown.
    fn drain_disturbances(&mut self) -> Result<(), ()> {
        loop {
            match self.rx.try_recv() {
                Ok(Event::Shutdown) | Err(TryRecvError::Disconnected) => return Err(()),
                Err(TryRecvError::Empty) => return Ok(()),
                Ok(Event::Disturbance(bytes, enc)) => self.apply_disturbance(&bytes, &enc),
                Ok(Event::Datagram(d)) => {
                    // Only the current command is applied in lockstep; a second one for the same packet
                    // is a resend.
                    let _ = self.datagram(&d);
                }
            }
        }
    }

    /// Fill and send the packet of the current state (unless the simulated link loses it).
    fn send_msr(&mut self) -> std::io::Result<()> {
        self.fill_msr();
        if self.options.loss > 0.0 && self.rng.random::<f64>() < self.options.loss {
            return Ok(());
        }
        let bytes = self.msr.encode(&mut self.msr_buf);
        self.sent_at = Instant::now();
        self.socket.send_to(bytes, self.options.remote).map(|_| ())
    }

    fn fill_msr(&mut self) {
        let p = &self.plant;
        let m = &mut self.msr;
        m.head.send_seq = p.seq() as u16;
        m.head.refl_seq = self.cmd.head.send_seq;
        m.krl = fri::KrlData::default();
        m.krl.int[krl::PROGRAM_STATE] = match self.program.state {
            InterfaceState::Command => 2,
            _ => 1,
        };
        m.krl.int[krl::RESET_TOKEN] = self.last_reset_token;
        if self.options.simulator_mark {
            m.krl.int[krl::SIMULATOR] = krl::SIMULATOR_MARK;
        }
        m.intf.timestamp = p.time() as f32;
        m.intf.state = self.program.state.as_u16();
        m.intf.quality = self.quality.quality().as_u16();
        m.intf.desired_msr_sample_time = p.period() as f32;
        m.intf.desired_cmd_sample_time = p.period() as f32;
        m.intf.stat.miss_rate = self.quality.miss_rate() as f32;
        m.intf.stat.answer_rate = 1.0 - m.intf.stat.miss_rate;
        m.intf.stat.miss_counter = self.quality.miss_counter;
        m.robot.power = (1 << DOF) - 1;
        m.robot.control = control::JOINT_IMPEDANCE;
        let out = p.controller_output();
        let q_d = &p.target().q_desired;
        let mass = dynamics::crba(p.controller_model(), &mut self.dynamics, p.q_measured());
        for j in 0..DOF {
            m.data.msr_jnt_pos[j] = p.q_measured()[j] as f32;
            m.data.cmd_jnt_pos[j] = self.krl_setpoint[j];
            // The setpoint in effect is the KRL program's plus FRI's offset.
            m.data.cmd_jnt_pos_fri_offset[j] = (q_d[j] - f64::from(self.krl_setpoint[j])) as f32;
            m.data.msr_jnt_trq[j] = p.tau_measured()[j] as f32;
            m.data.est_ext_jnt_trq[j] = p.tau_external()[j] as f32;
            m.data.gravity[j] = out.gravity_model[j] as f32;
            for i in 0..DOF {
                m.data.mass_matrix[j * DOF + i] = mass[(j, i)] as f32;
            }
        }
    }

    /// Take a datagram if it is a command packet of the remote (else it is counted and dropped).
    /// Returns whether `self.cmd` holds a new packet.
    fn datagram(&mut self, d: &Datagram) -> bool {
        if d.from != self.options.remote {
            self.count_rejected(&format!(
                "a datagram from {}, not the remote {}",
                d.from, self.options.remote
            ));
            return false;
        }
        if self.options.loss > 0.0 && self.rng.random::<f64>() < self.options.loss {
            return false;
        }
        match self.cmd.decode_into(&d.bytes[..d.len]) {
            Ok(()) => true,
            Err(e) => {
                self.count_rejected(&e.to_string());
                false
            }
        }
    }

    fn count_rejected(&mut self, why: &str) {
        self.rejected_datagrams += 1;
        if self.rejected_datagrams.is_power_of_two() {
            tracing::warn!("{} datagrams ignored; the latest: {why}", self.rejected_datagrams);
        }
    }

    /// Whether the packet in `self.cmd` answers the current state's packet.
    fn answers_current(&self) -> bool {
        self.cmd.head.refl_seq == self.plant.seq() as u16
    }

    /// The command packet in `self.cmd` reached the KRC: the KRL program reads its exchange values, a
    /// simulator reset is done, and in command mode the command takes effect. Returns whether it was a
    /// reset, or a duplicate of the answer that asked for one (no cycle passes: a reset moves the arm
    /// without one).
    fn take_command(&mut self) -> bool {
        self.from_remote = self.cmd.krl;
        let token = self.cmd.krl.int[krl::RESET_TOKEN];
        // An answer carrying the reset it already did is a duplicate of the one that asked for it (the
        // remote answered a resent packet before it saw the reset): its setpoint is the arm's before the
        // reset, so it must not command the arm, and no cycle passes.
        if token != 0 && token == self.last_reset_token {
            return true;
        }
        if token != 0 {
            self.last_reset_token = token;
            let mut q = [0.0; DOF];
            for (q, r) in q.iter_mut().zip(&self.cmd.krl.real) {
                *q = f64::from(*r);
            }
            match self.plant.reset(&q, None) {
                Ok(()) => tracing::info!("reset to {q:?}"),
                Err(e) => tracing::warn!("reset refused: {e}"),
            }
            self.latch_krl_setpoint();
            return true;
        }
        if self.program.state == InterfaceState::Command {
            self.apply_joint_impedance();
        }
        false
    }

    /// FRI's joint impedance on the plant: τ = K (q_d − q) − D q̇ + τ_add with the KRC's gravity
    /// compensation. With zero stiffness, damping and torque on every joint it is the LWR's gravity
    /// compensation for hand guiding, which the plant models as its teach mode (light damping); with zero
    /// stiffness and damping but a torque, pure torque.
    fn apply_joint_impedance(&mut self) {
        let c = &self.cmd.cmd;
        if c.flags & cmd_flags::JOINT_IMPEDANCE != cmd_flags::JOINT_IMPEDANCE {
            self.count_rejected(&format!(
                "command flags {:#06x} lack joint impedance's {:#06x}",
                c.flags,
                cmd_flags::JOINT_IMPEDANCE
            ));
            return;
        }
        let zero = |v: &[f32]| v.iter().all(|x| *x == 0.0);
        let free = zero(&c.jnt_stiffness) && zero(&c.jnt_damping);
        let mode = match (free, zero(&c.add_jnt_trq)) {
            (true, true) => RobotMode::Teach,
            (true, false) => RobotMode::Torque,
            (false, _) => RobotMode::Impedance,
        };
        if self.plant.mode() != mode {
            self.plant.set_mode(mode);
        }
        let cmd = &mut self.command;
        let widen = |out: &mut Vec<f64>, from: &[f32]| {
            out.clear();
            out.extend(from.iter().map(|x| f64::from(*x)));
        };
        cmd.seq = self.plant.seq();
        match mode {
            RobotMode::Teach => {
                cmd.kind = CommandKind::Step;
            }
            RobotMode::Torque => {
                cmd.kind = CommandKind::Torque;
                cmd.q_desired.clear();
                cmd.stiffness.clear();
                cmd.damping.clear();
                widen(&mut cmd.tau_ff, &c.add_jnt_trq);
            }
            _ => {
                cmd.kind = CommandKind::Impedance;
                widen(&mut cmd.q_desired, &c.jnt_pos);
                widen(&mut cmd.stiffness, &c.jnt_stiffness);
                widen(&mut cmd.damping, &c.jnt_damping);
                widen(&mut cmd.tau_ff, &c.add_jnt_trq);
            }
        }
        if let Err(e) = self.plant.apply_command(&self.command) {
            // A real KRC stops the arm on a command outside its limits; the plant keeps the last one.
            tracing::warn!("FRI command refused: {e}");
        }
    }

    /// The KRL program's cycle at the end of a period; entering or leaving command mode.
    fn program_cycle(&mut self) {
        if self.program.cycle(&self.from_remote, self.quality.quality()) {
            let (state, quality) = (self.program.state.as_str(), self.quality.quality().as_str());
            if self.program.state == InterfaceState::Monitor
                && self.quality.quality() == Quality::Unacceptable
            {
                tracing::warn!(
                    "FRISTOP: the link's quality is {quality} ({:.0} % of the last {QUALITY_WINDOW} packets unanswered in their cycle)",
                    100.0 * self.quality.miss_rate()
                );
            } else {
                tracing::info!("FRI {state} (quality {quality})");
            }
            if self.program.state == InterfaceState::Monitor {
                // FRISTOP: the KRL program holds the arm where it is.
                self.plant.set_mode(RobotMode::Hold);
            }
            self.latch_krl_setpoint();
        }
    }

    fn run_lockstep(&mut self) -> std::io::Result<()> {
        self.send_msr()?;
        let mut sent_at = Instant::now();
        loop {
            let wait = self.options.republish_interval.saturating_sub(sent_at.elapsed());
            let got = match self.next_event(wait) {
                Err(()) => return Ok(()),
                Ok(got) => got,
            };
            if got.is_none() {
                self.send_msr()?;
                sent_at = Instant::now();
                continue;
            }
            if got != Some(true) || !self.answers_current() {
                continue;
            }
            // Every push the human sent before this command has reached us over zenoh by now.
            let cmd = self.cmd;
            if self.drain_disturbances().is_err() {
                return Ok(());
            }
            self.cmd = cmd;
            if !self.take_command() {
                self.quality.record(true);
                self.program_cycle();
                self.plant.step();
            }
            self.send_msr()?;
            sent_at = Instant::now();
        }
    }

    fn run_realtime(&mut self) -> std::io::Result<()> {
        let period = Duration::from_secs_f64(self.plant.period());
        let mut next = Instant::now() + period;
        self.send_msr()?;
        loop {
            loop {
                let now = Instant::now();
                if now >= next {
                    break;
                }
                match self.next_event(next - now) {
                    Err(()) => return Ok(()),
                    Ok(Some(true)) => {
                        if self.answers_current() && !self.answered {
                            self.answered = true;
                            self.round_trip.record(self.sent_at.elapsed());
                        }
                        // The newest command counts, as on the real KRC, even one answering an older
                        // packet.
                        let _ = self.take_command();
                    }
                    Ok(_) => {}
                }
            }
            self.quality.record(self.answered);
            self.answered = false;
            self.program_cycle();
            self.plant.step();
            if !self.options.jitter.is_zero() {
                let delay = self.options.jitter.mul_f64(self.rng.random::<f64>());
                std::thread::sleep(delay);
            }
            self.send_msr()?;
            next += period;
            let now = Instant::now();
            if now > next + RESYNC_AFTER_PERIODS * period {
                tracing::warn!("KRC cycle fell {:?} behind; resynchronising", now - next);
                next = now + period;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quality_follows_the_share_of_answered_packets() {
        let mut l = LinkQuality::default();
        assert_eq!(l.quality(), Quality::Perfect);
        for _ in 0..100 {
            l.record(true);
        }
        assert_eq!(l.quality(), Quality::Perfect);
        l.record(false);
        assert_eq!(l.quality(), Quality::Ok, "1 of 100 missing");
        for _ in 0..9 {
            l.record(false);
        }
        assert_eq!(l.quality(), Quality::Bad, "10 of 100");
        for _ in 0..20 {
            l.record(false);
        }
        assert_eq!(l.quality(), Quality::Unacceptable, "30 of 100");
        assert_eq!(l.miss_counter, 30);
        for _ in 0..100 {
            l.record(true);
        }
        assert_eq!(l.quality(), Quality::Perfect, "the window forgets");
    }

    #[test]
    fn the_krl_program_starts_on_request_at_ok_quality_and_stops_on_request_or_bad_link() {
        let mut p = KrlProgram::default();
        let mut k = fri::KrlData::default();
        assert!(!p.cycle(&k, Quality::Perfect), "no request: stays in monitor");
        k.int[krl::REQUEST] = krl::REQUEST_START;
        assert!(!p.cycle(&k, Quality::Perfect), "no joint-impedance strategy asked");
        k.int[krl::STRATEGY] = krl::STRATEGY_JOINT_IMPEDANCE;
        assert!(!p.cycle(&k, Quality::Bad), "FRISTART waits for ok quality or better");
        assert!(p.cycle(&k, Quality::Ok));
        assert_eq!(p.state, InterfaceState::Command);
        assert!(!p.cycle(&k, Quality::Bad), "bad quality still allows commanding");
        assert!(p.cycle(&k, Quality::Unacceptable));
        assert_eq!(p.state, InterfaceState::Monitor);
        assert!(p.cycle(&k, Quality::Perfect));
        k.int[krl::REQUEST] = krl::REQUEST_STOP;
        assert!(p.cycle(&k, Quality::Perfect));
        assert_eq!(p.state, InterfaceState::Monitor);
    }
}
