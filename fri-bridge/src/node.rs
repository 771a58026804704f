//! The bridge's wiring: a control thread that owns the UDP socket, the [`Bridge`] and the [`Link`], and
//! zenoh's robot keys (state, command, info, mode, dynamics, liveliness) served from it.
//!
//! Each cycle: the KRC's packet k arrives → state k is published → the bridge waits for the client's
//! command answering k (lockstep: as long as it takes; real time: until `answer_within` after the packet)
//! → the command packet answering k goes back. Before the KRC first enters command mode, and whenever it
//! is in monitor mode, the bridge answers at once itself (nothing it sends moves the arm there). The robot
//! keys are served only once the handshake is done; until then nothing on the bus sees a robot.

use std::net::{SocketAddr, UdpSocket};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use fri::{CmdData, InterfaceState, MsrData, Quality, CMD_SIZE};
use protocol::codec::{cdr_encoding, check_cdr_encoding, decode_cdr_into, encode_cdr, CdrWriter};
use protocol::msg::robot::{
    ClockMode, HoldReason, ModeRequest, RobotCommand, RobotDynamics, RobotInfo, RobotState,
};
use protocol::msg::ErrorReply;
use protocol::realtime::precise_timers;
use protocol::robot_side::{seq_verdict, serve_info, serve_mode, ModeReply, RealtimeMonitor, SeqVerdict};
use protocol::session::{declare_alive, declare_control_publisher, ControlLinkArgs};
use protocol::zenoh::bytes::{Encoding, ZBytes};
use protocol::zenoh::pubsub::Publisher;
use protocol::zenoh::{Session, Wait};
use protocol::Keys;

use crate::bridge::{Bridge, ModeOutcome};
use crate::link::{Link, Packet};

/// How the node runs.
#[derive(Clone, Debug)]
pub struct NodeOptions {
    /// Where the bridge receives the KRC's packets (the remote PC's FRI port).
    pub listen: SocketAddr,
    /// The KRC's address, if only it may send (else the first sender is taken).
    pub krc: Option<SocketAddr>,
    /// Silence of the KRC after which the link counts as lost.
    pub krc_timeout: Duration,
    /// Real time: how long after a packet the client's command may come before the bridge answers with
    /// the command in effect.
    pub answer_within: Duration,
    /// Lockstep: republish the state this often while waiting for the client.
    pub republish_interval: Duration,
    /// Real time: the commanding client's silence after which the bridge holds.
    pub watchdog_timeout: Duration,
    pub instance: String,
    /// The flag the session was opened with (its state publishers follow it).
    pub link: ControlLinkArgs,
}

enum Event {
    Command(ZBytes, Encoding, Instant),
    Mode(ModeRequest, ModeReply),
    Shutdown,
}

/// What the link and the bridge report beyond the robot contract (the node's log and tests read it).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct LinkReport {
    pub krc: Option<String>,
    pub packets: u64,
    pub ignored: crate::link::Ignored,
    pub last_ignored: Option<String>,
    pub links_lost: u64,
}

/// Serve the robot keys for the KRC behind `options.listen` until `shutdown` resolves.
pub async fn serve(
    session: Session,
    keys: Keys,
    bridge: Bridge,
    options: NodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<LinkReport> {
    let socket = UdpSocket::bind(options.listen)
        .map_err(|e| anyhow::anyhow!("bind the FRI endpoint {}: {e}", options.listen))?;
    tracing::info!("waiting for the KRC's FRI packets on udp {}", socket.local_addr()?);
    let lockstep = bridge.settings().clock == ClockMode::Lockstep;
    let instance = options.instance.clone();
    let state_pub = declare_control_publisher(
        &session,
        keys.state(),
        cdr_encoding::<RobotState>(),
        lockstep,
        options.link,
    )?;
    let dynamics_pub = declare_control_publisher(
        &session,
        keys.dynamics(),
        cdr_encoding::<RobotDynamics>(),
        false,
        options.link,
    )?;
    let (tx, rx) = mpsc::channel::<Event>();
    let info: Arc<Mutex<Option<RobotInfo>>> = Arc::new(Mutex::new(None));
    let (ready_tx, ready_rx) = tokio::sync::oneshot::channel::<()>();
    let report = Arc::new(Mutex::new(LinkReport::default()));
    let control = std::thread::Builder::new().name("fri-bridge".into()).spawn({
        let info = info.clone();
        let report = report.clone();
        move || {
            if !lockstep {
                precise_timers();
            }
            let mut node =
                ControlLoop::new(bridge, socket, rx, state_pub, dynamics_pub, options, info, report);
            node.ready = Some(ready_tx);
            if let Err(e) = node.run() {
                tracing::error!("the bridge's control loop stopped: {e}");
            }
        }
    })?;
    tokio::pin!(shutdown);
    // The robot keys appear once the KRC has entered command mode (the bridge knows its period then).
    tokio::select! {
        _ = &mut shutdown => {
            let _ = tx.send(Event::Shutdown);
            let _ = tokio::task::spawn_blocking(move || control.join()).await;
            return Ok(report.lock().map(|r| r.clone()).unwrap_or_default());
        }
        r = ready_rx => r.map_err(|_| anyhow::anyhow!("the bridge's control loop ended before the KRC was ready"))?,
    }
    let served = info.lock().map_err(|_| anyhow::anyhow!("info lock poisoned"))?.clone().unwrap_or_default();
    let _commands = session
        .declare_subscriber(keys.command())
        .callback({
            let tx = tx.clone();
            move |s: protocol::zenoh::sample::Sample| {
                let _ = tx.send(Event::Command(s.payload().clone(), s.encoding().clone(), Instant::now()));
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("declare command subscriber: {e}"))?;
    let info_task = tokio::spawn(serve_info(session.clone(), keys.info(), served));
    let mode_task = tokio::spawn({
        let tx = tx.clone();
        serve_mode(session.clone(), keys.mode(), "bridge", move |req, reply| {
            tx.send(Event::Mode(req, reply)).is_ok()
        })
    });
    let _alive = declare_alive(&session, &keys, "fri-bridge", &instance).await?;
    tracing::info!("bridge serving {} for the KRC", keys.state());
    shutdown.await;
    let _ = tx.send(Event::Shutdown);
    info_task.abort();
    mode_task.abort();
    let _ = tokio::task::spawn_blocking(move || control.join()).await;
    let r = report.lock().map(|r| r.clone()).unwrap_or_default();
    tracing::info!("link: {}", serde_json::to_string(&r).unwrap_or_default());
    Ok(r)
}

/// The control thread.
struct ControlLoop {
    bridge: Bridge,
    link: Link,
    socket: UdpSocket,
    rx: Receiver<Event>,
    state_pub: Publisher<'static>,
    dynamics_pub: Publisher<'static>,
    options: NodeOptions,
    info: Arc<Mutex<Option<RobotInfo>>>,
    report: Arc<Mutex<LinkReport>>,
    ready: Option<tokio::sync::oneshot::Sender<()>>,
    monitor: RealtimeMonitor,
    msr: MsrData,
    cmd: CmdData,
    command: RobotCommand,
    state: RobotState,
    dynamics: RobotDynamics,
    writer: CdrWriter,
    recv_buf: [u8; 2048],
    cmd_buf: [u8; CMD_SIZE],
    /// The KRC's address and the counter of the packet our last answer answered (to resend it if the KRC
    /// asks again because it was lost).
    answered: Option<(SocketAddr, u16)>,
    pending_reset: Option<(i32, ModeReply)>,
    last_packet: Instant,
    link_up: bool,
    published_at: Option<Instant>,
    packets: u64,
    links_lost: u64,
    /// The KRC's interface state and quality of the previous packet, to log their changes.
    krc_link: (Option<InterfaceState>, Option<Quality>),
}

/// What the wait for the client ended with.
enum Waited {
    /// Answer the KRC now with the command in effect (real time: the arrival of the command answering
    /// this packet, if it came in time).
    Answered(Option<Instant>),
    /// An answer already went out (a reset).
    Sent,
    /// No answer: the link changed while waiting (see `watch_link_while_waiting`).
    Skipped,
    Stop,
}

impl ControlLoop {
    #[allow(clippy::too_many_arguments)]
    fn new(
        bridge: Bridge,
        socket: UdpSocket,
        rx: Receiver<Event>,
        state_pub: Publisher<'static>,
        dynamics_pub: Publisher<'static>,
        options: NodeOptions,
        info: Arc<Mutex<Option<RobotInfo>>>,
        report: Arc<Mutex<LinkReport>>,
    ) -> Self {
        let monitor = RealtimeMonitor::new(options.watchdog_timeout);
        Self {
            link: Link::new(options.krc),
            bridge,
            socket,
            rx,
            state_pub,
            dynamics_pub,
            options,
            info,
            report,
            ready: None,
            monitor,
            msr: MsrData::default(),
            cmd: CmdData::default(),
            command: RobotCommand::default(),
            state: RobotState::zeroed(fri::DOF),
            dynamics: RobotDynamics::default(),
            writer: CdrWriter::new(),
            recv_buf: [0; 2048],
            cmd_buf: [0; CMD_SIZE],
            answered: None,
            pending_reset: None,
            last_packet: Instant::now(),
            link_up: false,
            published_at: None,
            packets: 0,
            links_lost: 0,
            krc_link: (None, None),
        }
    }

    fn lockstep(&self) -> bool {
        self.bridge.settings().clock == ClockMode::Lockstep
    }

    fn publish(&mut self) {
        if !self.bridge.ready() {
            return;
        }
        self.bridge.state_into(&mut self.state);
        let bytes = encode_cdr(&self.state, &mut self.writer);
        self.published_at = Some(Instant::now());
        // zenoh takes ownership of each payload: this copy is the one allocation per period.
        if let Err(e) = self.state_pub.put(bytes.to_vec()).wait() {
            tracing::warn!("could not publish state {}: {e}", self.state.seq);
        }
    }

    /// The robot's own model terms, at 100 Hz: they change with the configuration, at the pace of the
    /// arm's motion (a few Hz), so a tenth of the 1 kHz packets carries them without loss that matters,
    /// at a tenth of the traffic (≈ 470 bytes each).
    fn publish_dynamics(&mut self) {
        if !self.bridge.ready() || !self.bridge.seq().is_multiple_of(10) {
            return;
        }
        self.bridge.dynamics_into(&mut self.dynamics);
        let bytes = encode_cdr(&self.dynamics, &mut self.writer);
        let _ = self.dynamics_pub.put(bytes.to_vec()).wait();
    }

    fn send_answer(&mut self, to: SocketAddr) -> std::io::Result<()> {
        self.bridge.fill_cmd(&mut self.cmd);
        let bytes = self.cmd.encode(&mut self.cmd_buf);
        self.answered = Some((to, self.msr.head.send_seq));
        match self.socket.send_to(bytes, to) {
            Ok(_) => Ok(()),
            // The KRC went away; its silence is noticed on the receiving side.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(e),
        }
    }

    fn resend_answer(&mut self, to: SocketAddr) -> std::io::Result<()> {
        let _ = self.socket.send_to(&self.cmd_buf, to);
        Ok(())
    }

    fn share_report(&mut self) {
        if let Ok(mut r) = self.report.lock() {
            r.krc = self.link.krc().map(|a| a.to_string());
            r.packets = self.packets;
            r.ignored = self.link.ignored;
            r.last_ignored = self.link.last_ignored.clone();
            r.links_lost = self.links_lost;
        }
    }

    fn run(&mut self) -> std::io::Result<()> {
        let poll = Duration::from_millis(5);
        loop {
            let timeout = if self.link_up {
                self.options
                    .krc_timeout
                    .saturating_sub(self.last_packet.elapsed())
                    .max(Duration::from_micros(100))
            } else {
                poll
            };
            self.socket.set_read_timeout(Some(timeout.min(poll)))?;
            let (n, from) = match self.socket.recv_from(&mut self.recv_buf) {
                Ok(x) => x,
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::ConnectionRefused
                    ) =>
                {
                    if self.link_up && self.last_packet.elapsed() >= self.options.krc_timeout {
                        self.lose_link();
                    }
                    if !self.drain_events_idle() {
                        return Ok(());
                    }
                    continue;
                }
                Err(e) => return Err(e),
            };
            let arrived = Instant::now();
            let packet = self.link.accept(&self.recv_buf[..n], from, &mut self.msr);
            let (seq, again) = match packet {
                Packet::Ignored => {
                    if self.link.ignored.foreign + self.link.ignored.malformed + self.link.ignored.old == 1 {
                        tracing::warn!(
                            "FRI datagram ignored: {}",
                            self.link.last_ignored.as_deref().unwrap_or("")
                        );
                    }
                    self.share_report();
                    continue;
                }
                Packet::New(s) => (s, false),
                Packet::Again(s) => (s, true),
            };
            self.packets += 1;
            self.last_packet = arrived;
            if !self.link_up {
                self.link_up = true;
                tracing::info!("the KRC at {from} answers");
            }
            let was_ready = self.bridge.ready();
            let was_commanding = self.bridge.commanding();
            self.bridge.on_msr(&self.msr, seq);
            self.log_krc_link(was_commanding);
            let reset_done = self.bridge.reset_done();
            if reset_done.is_some() {
                // The reset packet needs the client's answer, not the resend of ours.
                self.answered = None;
            }
            if !was_ready && self.bridge.ready() {
                self.become_ready();
            }
            if !again && !self.lockstep() {
                self.end_realtime_period();
            }
            self.publish();
            if let Some(token) = reset_done {
                // Answered once the reset arm's state is out, so that the client's next state is it.
                if let Some((t, reply)) = self.pending_reset.take() {
                    debug_assert_eq!(t, token);
                    let _ = reply.send(Ok(self.bridge.status()));
                }
            }
            if !again {
                self.publish_dynamics();
            }
            if self.packets.is_power_of_two() {
                self.share_report();
            }
            // Our answer to this packet was lost: send it again (never a newer command for an old packet).
            if again && self.answered == Some((from, self.msr.head.send_seq)) {
                self.resend_answer(from)?;
                continue;
            }
            if !self.bridge.commanding() || self.pending_reset.is_some() {
                // Monitor mode, a bad link, or a reset under way: the bridge answers itself.
                if !self.drain_events_idle() {
                    return Ok(());
                }
                self.send_answer(from)?;
                continue;
            }
            // Taken now: the command's latency takes it when the answer comes.
            let published = self.published_at;
            let waited =
                if self.lockstep() { self.wait_lockstep(from)? } else { self.wait_realtime(arrived)? };
            match waited {
                Waited::Stop => return Ok(()),
                Waited::Sent | Waited::Skipped => {}
                Waited::Answered(command) => {
                    self.send_answer(from)?;
                    if let (Some(command), Some(published)) = (command, published) {
                        // The bridge's own time in this cycle: packet in → state out, command in → packet out.
                        let own = published.saturating_duration_since(arrived) + command.elapsed();
                        self.bridge.own_latency.record(own);
                    }
                }
            }
        }
    }

    /// The KRC's FRI state and quality as they change: a warning when commanding stops (the arm is held,
    /// reason `link`), so that an aborted run names its cause in the bridge's log.
    fn log_krc_link(&mut self, was_commanding: bool) {
        let now = (self.bridge.krc_state(), self.bridge.quality());
        if now == self.krc_link {
            return;
        }
        let name = |x: Option<&'static str>| x.unwrap_or("unknown");
        let (state, quality) = (name(now.0.map(InterfaceState::as_str)), name(now.1.map(Quality::as_str)));
        if was_commanding && !self.bridge.commanding() {
            tracing::warn!(
                "the KRC is at FRI {state}, quality {quality} (commanding needs command at {} or better): \
                 holding the arm (link) after {} packets",
                self.bridge.settings().min_quality.as_str(),
                self.packets
            );
        } else {
            tracing::info!("the KRC is at FRI {state}, quality {quality}");
        }
        self.krc_link = now;
    }

    fn become_ready(&mut self) {
        if let Ok(mut i) = self.info.lock() {
            *i = Some(self.bridge.info());
        }
        if let Some(r) = self.ready.take() {
            let _ = r.send(());
        }
        tracing::info!(
            "the KRC entered command mode (period {} ms); robot keys served",
            self.bridge.period() * 1e3
        );
    }

    fn lose_link(&mut self) {
        self.link_up = false;
        self.links_lost += 1;
        self.link.lost();
        self.bridge.on_link_lost();
        self.answered = None;
        tracing::warn!("the KRC has been silent for {:?}: holding (link lost)", self.options.krc_timeout);
        self.publish();
        self.share_report();
    }

    /// Events while no packet is waiting for an answer: mode requests are served, commands judged (they
    /// answer nothing now). Returns false on shutdown.
    fn drain_events_idle(&mut self) -> bool {
        loop {
            match self.rx.try_recv() {
                Ok(Event::Shutdown) | Err(mpsc::TryRecvError::Disconnected) => return false,
                Err(mpsc::TryRecvError::Empty) => return true,
                Ok(Event::Mode(req, reply)) => self.handle_mode(req, reply),
                Ok(Event::Command(bytes, enc, at)) => {
                    let _ = self.handle_command(&bytes, &enc, at);
                }
            }
        }
    }

    fn handle_mode(&mut self, req: ModeRequest, reply: ModeReply) {
        if self.pending_reset.is_some() && req.reset.is_some() {
            let _ = reply.send(Err(ErrorReply::new("busy", "a reset is under way")));
            return;
        }
        let changed = req.mode.is_some();
        match self.bridge.on_mode(&req) {
            Ok(ModeOutcome::Done(status)) => {
                let _ = reply.send(Ok(status));
                if changed {
                    self.monitor.on_mode_change();
                    self.publish();
                }
            }
            Ok(ModeOutcome::Reset(token)) => self.pending_reset = Some((token, reply)),
            Err(e) => {
                let _ = reply.send(Err(e));
            }
        }
    }

    /// Decode and judge a command; Some(seq verdict) if it was decodable and installed or refused.
    fn handle_command(&mut self, bytes: &ZBytes, enc: &Encoding, arrived: Instant) -> Option<SeqVerdict> {
        let mut cmd = std::mem::take(&mut self.command);
        let decoded = check_cdr_encoding::<RobotCommand>(enc)
            .map_err(|e| e.to_string())
            .and_then(|()| decode_cdr_into(&bytes.to_bytes(), &mut cmd).map_err(|e| e.to_string()));
        let verdict = match decoded {
            Err(e) => {
                self.bridge.reject_undecodable(e);
                None
            }
            Ok(()) => {
                let k = self.bridge.seq();
                if self.bridge.admit_sender(&cmd, arrived).is_err() {
                    // Not the commanding client's: no effect, not even as a lockstep answer.
                    self.command = cmd;
                    return None;
                }
                match seq_verdict(cmd.seq, k) {
                    SeqVerdict::Ahead => {
                        self.bridge.reject_undecodable(format!(
                            "command seq {} is ahead of the robot's state seq {k}",
                            cmd.seq
                        ));
                        None
                    }
                    SeqVerdict::Stale if self.lockstep() => Some(SeqVerdict::Stale),
                    verdict => {
                        if let Err(e) = self.bridge.on_command(&cmd) {
                            tracing::debug!("command rejected: {e}");
                        }
                        if !self.lockstep() {
                            if verdict == SeqVerdict::Current {
                                if let Some(at) = self.published_at.take() {
                                    self.bridge.latency.record(arrived.saturating_duration_since(at));
                                }
                            }
                            let now =
                                Duration::from_secs_f64(self.bridge.seq() as f64 * self.bridge.period());
                            if self.monitor.on_command(verdict, now) {
                                self.bridge.counters.late += 1;
                            }
                        }
                        Some(verdict)
                    }
                }
            }
        };
        self.command = cmd;
        verdict
    }

    /// Lockstep: wait for the client's command answering the current state (any decodable command
    /// answering it, even a refused one, lets the KRC integrate the period with the command in effect).
    /// Meanwhile the KRC resends its packet; if it stops (it died, or restarted and has not been heard
    /// from since) the link is lost and the wait ends without an answer.
    fn wait_lockstep(&mut self, from: SocketAddr) -> std::io::Result<Waited> {
        let tick = self.options.republish_interval.min(Duration::from_millis(10));
        let mut published = Instant::now();
        loop {
            match self.rx.recv_timeout(tick) {
                Ok(Event::Shutdown) | Err(RecvTimeoutError::Disconnected) => return Ok(Waited::Stop),
                Err(RecvTimeoutError::Timeout) => {
                    if self.bridge.lease_watchdog(Instant::now()) {
                        // The KRC keeps waiting for its answer (lockstep), now with the arm held; the
                        // state shows the hold at once.
                        self.monitor.on_mode_change();
                        self.publish();
                        published = Instant::now();
                    }
                    if published.elapsed() >= self.options.republish_interval {
                        self.publish();
                        published = Instant::now();
                    }
                    if let Some(w) = self.watch_link_while_waiting()? {
                        return Ok(w);
                    }
                }
                Ok(Event::Mode(req, reply)) => {
                    self.handle_mode(req, reply);
                    if self.pending_reset.is_some() {
                        // The reset rides on an answer that does not advance the KRC: it sends this
                        // cycle's packet again, reset, and the client answers that one.
                        self.send_answer(from)?;
                        return Ok(Waited::Sent);
                    }
                }
                Ok(Event::Command(bytes, enc, at)) => {
                    if self.handle_command(&bytes, &enc, at) == Some(SeqVerdict::Current) {
                        return Ok(Waited::Answered(None));
                    }
                }
            }
        }
    }

    /// While the bridge waits for its client in lockstep: read what the KRC sent meanwhile. Its resends
    /// of the current packet show it alive; a new packet (it did not wait: not a lockstep KRC, or a new
    /// one) ends the wait unanswered, and its next resend is taken up as usual; silence loses the link.
    fn watch_link_while_waiting(&mut self) -> std::io::Result<Option<Waited>> {
        self.socket.set_nonblocking(true)?;
        let mut outcome = None;
        loop {
            match self.socket.recv_from(&mut self.recv_buf) {
                Ok((n, from)) => match self.link.accept(&self.recv_buf[..n], from, &mut self.msr) {
                    Packet::Again(_) => self.last_packet = Instant::now(),
                    Packet::New(_) => {
                        self.last_packet = Instant::now();
                        outcome = Some(Waited::Skipped);
                        break;
                    }
                    Packet::Ignored => {}
                },
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => break,
                Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => break,
                Err(e) => {
                    self.socket.set_nonblocking(false)?;
                    return Err(e);
                }
            }
        }
        self.socket.set_nonblocking(false)?;
        if outcome.is_none() && self.last_packet.elapsed() >= self.options.krc_timeout {
            self.lose_link();
            outcome = Some(Waited::Skipped);
        }
        Ok(outcome)
    }

    /// Real time: wait for the command answering this packet until `answer_within` after it arrived.
    fn wait_realtime(&mut self, arrived: Instant) -> std::io::Result<Waited> {
        let deadline = arrived + self.options.answer_within;
        loop {
            let now = Instant::now();
            if now >= deadline {
                return Ok(Waited::Answered(None));
            }
            match self.rx.recv_timeout(deadline - now) {
                Ok(Event::Shutdown) | Err(RecvTimeoutError::Disconnected) => return Ok(Waited::Stop),
                Err(RecvTimeoutError::Timeout) => return Ok(Waited::Answered(None)),
                Ok(Event::Mode(req, reply)) => self.handle_mode(req, reply),
                Ok(Event::Command(bytes, enc, at)) => {
                    if self.handle_command(&bytes, &enc, at) == Some(SeqVerdict::Current) {
                        return Ok(Waited::Answered(Some(at)));
                    }
                }
            }
        }
    }

    /// Real time: a new packet closes the previous period (missed commands, the watchdog).
    fn end_realtime_period(&mut self) {
        let now = Duration::from_secs_f64(self.bridge.seq() as f64 * self.bridge.period());
        let outcome = self.monitor.end_period(self.bridge.mode(), now);
        if outcome.missed {
            self.bridge.counters.missed += 1;
        }
        if outcome.watchdog && protocol::robot_side::mode_is_commanded(self.bridge.mode()) {
            tracing::warn!("watchdog: no command for {:?}; holding the arm", self.options.watchdog_timeout);
            self.bridge.hold(HoldReason::Watchdog);
        }
        // A holder that took the lease but never streamed (the watchdog above watches streams).
        if self.bridge.lease_watchdog(Instant::now()) {
            self.monitor.on_mode_change();
        }
        self.bridge.periods_streamed = self.monitor.periods_streamed;
        self.bridge.periods_stale = self.monitor.periods_stale;
    }
}
