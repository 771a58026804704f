//! A synchronous client of the robot keys, for control threads: everything that talks to a robot (the
//! executor, the teach recorder, the simulated human, the conformance check, tests) goes through it.
//!
//! It works the same against the simulated plant and a real robot bridge. In lockstep the caller answers
//! every state `k` with a command carrying `seq = k`; in real time it answers the newest state it has.
//!
//! The commanding modes are leased to one client at a time (`docs/protocol.md`, "Robot guard"): the
//! client names itself ([`RobotClient::set_owner`]) when it asks for impedance or torque, keeps the lease
//! id the reply carries, stamps it on every command it sends whose own `lease` is 0, and returns it with
//! the request that leaves the commanding modes ([`RobotClient::set_mode`] to hold or teach).

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use zenoh::handlers::RingChannelHandler;
use zenoh::pubsub::{Publisher, Subscriber};
use zenoh::sample::Sample;
use zenoh::{Session, Wait};

use crate::codec::{cdr_encoding, check_cdr_encoding, decode_cdr_into, encode_cdr, CdrWriter};
use crate::error::ProtocolError;
use crate::keys::Keys;
use crate::msg::kind::LEASED;
use crate::msg::robot::{
    schema, ClockMode, Disturbance, ModeRequest, ModeStatus, RobotCommand, RobotInfo, RobotMode, RobotState,
};
use crate::query::{get_json_blocking, QueryError};
use crate::robot_side::mode_is_commanded;
use crate::session::{declare_control_publisher, ControlLinkArgs};

/// Queue length for incoming states: 2 s at 1 kHz, so a briefly busy client loses nothing in lockstep.
/// A ring, not a FIFO: a FIFO that is not drained (a client kept idle between jobs) blocks zenoh's
/// receiving thread, the TCP window closes and the robot's blocking lockstep publisher stalls for
/// everyone (seen: a stalled plant after ~2 s of states to an idle client). A full ring drops the oldest
/// state of this client only.
const STATE_QUEUE: usize = 2048;

/// A connection to one robot.
pub struct RobotClient {
    session: Session,
    keys: Keys,
    info: RobotInfo,
    states: Subscriber<RingChannelHandler<Sample>>,
    commands: Publisher<'static>,
    disturbances: Publisher<'static>,
    writer: CdrWriter,
    state: RobotState,
    /// Who this client is, as the robot shows it to others while this client holds the lease.
    owner: String,
    /// The lease this client holds, 0 for none (atomic: the mode requests take `&self`).
    lease: AtomicU64,
    /// Query timeout for info and mode requests.
    pub query_timeout: Duration,
}

impl RobotClient {
    /// Wait up to `timeout` for the robot's info queryable to answer, then subscribe to its state.
    pub fn connect(session: &Session, keys: &Keys, timeout: Duration) -> Result<Self, QueryError> {
        Self::connect_on(session, keys, timeout, ControlLinkArgs::default())
    }

    /// [`RobotClient::connect`] on a session opened with `link` ([`crate::session::open_control_link`]),
    /// whose command and disturbance publishers follow it ([`declare_control_publisher`]).
    pub fn connect_on(
        session: &Session,
        keys: &Keys,
        timeout: Duration,
        link: ControlLinkArgs,
    ) -> Result<Self, QueryError> {
        let deadline = Instant::now() + timeout;
        let info: RobotInfo = loop {
            let left = deadline.saturating_duration_since(Instant::now()).min(Duration::from_secs(2));
            match get_json_blocking::<(), RobotInfo>(
                session,
                &keys.info(),
                None,
                left.max(Duration::from_millis(100)),
            ) {
                Ok(info) => break info,
                Err(QueryError::NoReply { .. }) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(50))
                }
                Err(QueryError::NoReply { key, .. }) => return Err(QueryError::NoReply { key, timeout }),
                Err(e) => return Err(e),
            }
        };
        let zerr = |e: ProtocolError| QueryError::Zenoh(e.to_string());
        let block = info.clock == ClockMode::Lockstep;
        let states = session
            .declare_subscriber(keys.state())
            .with(zenoh::handlers::RingChannel::new(STATE_QUEUE))
            .wait()
            .map_err(|e| QueryError::Zenoh(e.to_string()))?;
        let commands =
            declare_control_publisher(session, keys.command(), cdr_encoding::<RobotCommand>(), block, link)
                .map_err(zerr)?;
        let disturbances = declare_control_publisher(
            session,
            keys.disturbance(),
            cdr_encoding::<Disturbance>(),
            block,
            link,
        )
        .map_err(zerr)?;
        let dof = info.dof();
        let program = std::env::current_exe()
            .ok()
            .and_then(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
            .unwrap_or_else(|| "client".into());
        Ok(Self {
            owner: owner_name(&program, session),
            lease: AtomicU64::new(0),
            session: session.clone(),
            keys: keys.clone(),
            info,
            states,
            commands,
            disturbances,
            writer: CdrWriter::new(),
            state: RobotState::zeroed(dof),
            query_timeout: Duration::from_secs(5),
        })
    }

    pub fn info(&self) -> &RobotInfo {
        &self.info
    }
    /// Name this client as the lease's owner (the zenoh session id is added, so that two clients of the
    /// same name stay apart).
    pub fn set_owner(&mut self, name: &str) {
        self.owner = owner_name(name, &self.session);
    }
    pub fn owner(&self) -> &str {
        &self.owner
    }
    /// The lease this client holds (as the robot's last reply to it said).
    pub fn lease(&self) -> Option<u64> {
        Some(self.lease.load(Ordering::Relaxed)).filter(|l| *l != 0)
    }
    pub fn keys(&self) -> &Keys {
        &self.keys
    }
    pub fn dof(&self) -> usize {
        self.info.dof()
    }
    /// The last state received.
    pub fn state(&self) -> &RobotState {
        &self.state
    }

    /// Block until the next state arrives (or `timeout` passes: `Ok(None)`). A sample that does not decode
    /// is an error; the previous state stays.
    pub fn next_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, ProtocolError> {
        match self.states.recv_timeout(timeout) {
            Ok(Some(sample)) => {
                check_cdr_encoding::<RobotState>(sample.encoding())?;
                decode_cdr_into(&sample.payload().to_bytes(), &mut self.state)?;
                Ok(Some(&self.state))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(ProtocolError::Zenoh(e.to_string())),
        }
    }

    /// Wait for the next state with `seq >= min_seq`, skipping older (republished) ones.
    pub fn state_at_least(
        &mut self,
        min_seq: u64,
        timeout: Duration,
    ) -> Result<Option<&RobotState>, ProtocolError> {
        let deadline = Instant::now() + timeout;
        loop {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Ok(None);
            }
            match self.next_state(left)? {
                Some(s) if s.seq >= min_seq => return Ok(Some(&self.state)),
                Some(_) => continue,
                None => return Ok(None),
            }
        }
    }

    /// Drop queued states and wait for a fresh one: the robot's present state.
    pub fn fresh_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, ProtocolError> {
        while let Ok(Some(_)) = self.states.try_recv() {}
        self.next_state(timeout)
    }

    /// Wait up to `timeout` for a state, then skip to the newest one queued (real time: answer the
    /// present, not states that queued up while the caller worked). Only the newest is decoded.
    pub fn newest_state(&mut self, timeout: Duration) -> Result<Option<&RobotState>, ProtocolError> {
        let mut sample = match self.states.recv_timeout(timeout) {
            Ok(Some(s)) => s,
            Ok(None) => return Ok(None),
            Err(e) => return Err(ProtocolError::Zenoh(e.to_string())),
        };
        while let Ok(Some(s)) = self.states.try_recv() {
            sample = s;
        }
        check_cdr_encoding::<RobotState>(sample.encoding())?;
        decode_cdr_into(&sample.payload().to_bytes(), &mut self.state)?;
        Ok(Some(&self.state))
    }

    /// Send a command (encoded into a reused buffer), carrying the lease this client holds unless the
    /// command names one itself.
    pub fn send(&mut self, cmd: &RobotCommand) -> Result<(), ProtocolError> {
        let lease = if cmd.lease == 0 { self.lease.load(Ordering::Relaxed) } else { cmd.lease };
        let bytes = cmd.encode_with_lease(lease, &mut self.writer);
        self.commands.put(bytes.to_vec()).wait()?;
        Ok(())
    }

    /// Send raw bytes on the command key (for conformance checks of malformed input).
    pub fn send_raw(&self, bytes: Vec<u8>) -> Result<(), ProtocolError> {
        self.commands.put(bytes).wait()?;
        Ok(())
    }

    /// Apply external joint torques (simulation only).
    pub fn disturb(&mut self, d: &Disturbance) -> Result<(), ProtocolError> {
        let bytes = encode_cdr(d, &mut self.writer);
        self.disturbances.put(bytes.to_vec()).wait()?;
        Ok(())
    }

    /// A mode request as this client: with its lease if it holds one, with its name when it asks for a
    /// commanding mode; the reply says whether it holds the lease afterwards.
    fn mode_query(&self, mut req: ModeRequest) -> Result<ModeStatus, QueryError> {
        if let Some(lease) = self.lease() {
            req.lease = Some(lease);
        }
        if req.mode.is_some_and(mode_is_commanded) && req.owner.is_none() {
            req.owner = Some(self.owner.clone());
        }
        let reply: Result<ModeStatus, QueryError> = get_json_blocking(
            &self.session,
            &self.keys.mode(),
            Some((schema::MODE_REQUEST, &req)),
            self.query_timeout,
        );
        match &reply {
            Ok(status) => self.lease.store(status.lease.unwrap_or(0), Ordering::Relaxed),
            // Refused because another client holds the lease: this one does not.
            Err(e) if e.remote().is_some_and(|r| r.kind == LEASED) => self.lease.store(0, Ordering::Relaxed),
            Err(_) => {}
        }
        reply
    }

    /// Switch the robot's mode. Impedance and torque take the lease (refused, naming the holder, while
    /// another client holds it); hold and teach release it.
    pub fn set_mode(&self, mode: RobotMode) -> Result<ModeStatus, QueryError> {
        self.mode_query(ModeRequest::mode(mode))
    }

    /// A mode request as it is (the lease and owner this client holds added as [`RobotClient::set_mode`]
    /// adds them).
    pub fn request(&self, req: ModeRequest) -> Result<ModeStatus, QueryError> {
        self.mode_query(req)
    }

    /// Read mode, counters and the last rejection.
    pub fn status(&self) -> Result<ModeStatus, QueryError> {
        get_json_blocking::<(), _>(&self.session, &self.keys.mode(), None, self.query_timeout)
    }

    /// Simulation only: teleport the arm to `q` at rest (mode hold).
    pub fn reset(&self, q: &[f64]) -> Result<ModeStatus, QueryError> {
        self.mode_query(ModeRequest::reset(q))
    }
}

/// `name (zenoh <session id>)`.
fn owner_name(name: &str, session: &Session) -> String {
    format!("{name} (zenoh {})", session.zid())
}
