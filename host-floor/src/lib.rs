//! # host-floor — what this machine allows a real-time loop between two processes
//!
//! The plant's real-time schedule (wake at each period's end, publish, wait for the answer until the next
//! end) driven by the lightest client there can be: a second process that echoes an 8-byte sequence number
//! over loopback TCP — no zenoh, no decoding, nothing allocated. A period whose echo is not back before it
//! ends is stale, as the plant's real-time monitor counts its periods
//! without their command.
//!
//! No client of the robot does better on the same machine in the same minute: the echo needs two
//! wake-ups per period (the client's receive and the robot's), the fewest two processes can have, while
//! reach's loop adds zenoh's reactor threads, decoding and the executor's work. It is what the real-time
//! figures of `docs/BENCHMARKS.md` are read against. On a virtual machine the floor follows the
//! hypervisor, so the CPU time it stole from the guest meanwhile is reported too (Linux, `/proc/stat`).
//! With `--rt-priority` both processes run under `SCHED_FIFO` (the echo inherits it), for the floor of
//! `plant-sim run --rt-priority`, `fri-bridge` and `executor run --rt-priority`.
//!
//! `--over zenoh` (or `zenoh-low-latency`) carries the same 8 bytes over zenoh instead, published as the
//! robot publishes its state and answered from the echo's subscriber callback — the least a zenoh client
//! can do. Between the TCP floor and reach's loop it shows what zenoh's transport itself costs here.

use std::io::{self, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use protocol::msg::robot::LatencySummary;
use protocol::realtime::Scheduling;
use protocol::session::{declare_control_publisher, ControlLinkArgs};
use protocol::zenoh::bytes::Encoding;
use protocol::zenoh::pubsub::{Publisher, Subscriber};
use protocol::zenoh::{Config, Session, Wait};
use protocol::Keys;
use serde::{Deserialize, Serialize};

use protocol::realtime::{precise_timers, LatencyHistogram, RESYNC_AFTER_PERIODS};

/// How long [`measure`] waits for the echo process to connect.
const CONNECT_TIMEOUT: Duration = Duration::from_secs(10);

/// What carries the echo.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum FloorTransport {
    /// A bare loopback TCP socket: no zenoh (the floor of any two-process loop).
    #[default]
    Tcp,
    /// zenoh with its default transport, as every reach stage talks.
    Zenoh,
    /// zenoh's low-latency transport, as the robot and the executor talk with `--low-latency-link`.
    ZenohLowLatency,
}

impl std::fmt::Display for FloorTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Tcp => "loopback TCP (no zenoh)",
            Self::Zenoh => "zenoh on loopback (default transport)",
            Self::ZenohLowLatency => "zenoh on loopback (low-latency transport)",
        })
    }
}

impl FloorTransport {
    /// A loopback-only peer configuration for one end of a zenoh floor (`listen` for the loop, `connect`
    /// for the echo), with the low-latency transport where asked.
    pub fn zenoh_config(self, listen: Option<&str>, connect: &[String]) -> Config {
        let mut config = protocol::session::loopback_config(listen, connect);
        // Two fixed keys set on a fresh config: cannot fail.
        self.link().apply(&mut config).expect("low-latency keys");
        config
    }

    /// The control-link flag of a session on this transport.
    pub fn link(self) -> ControlLinkArgs {
        ControlLinkArgs { low_latency_link: self == Self::ZenohLowLatency }
    }
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct FloorOptions {
    /// The control period (the plant's default: 1 ms).
    pub period: Duration,
    /// How many periods.
    pub periods: u64,
}

/// What the loop saw.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FloorReport {
    pub period_us: f64,
    pub periods: u64,
    /// Periods whose echo did not come back before they ended.
    pub stale: u64,
    /// Send → echo received, over the echoes that came back in time.
    pub round_trip: Option<LatencySummary>,
    /// How late the loop woke at each period's end (its own scheduling jitter).
    pub wake_lateness: Option<LatencySummary>,
    /// CPU time the hypervisor stole from this machine during the run, as a fraction of all its CPU time
    /// (Linux only; 0 on bare metal).
    pub cpu_steal: Option<f64>,
    /// CPU time spent running anything (user, system, interrupts), as a fraction of all CPU time.
    pub cpu_busy: Option<f64>,
    /// How the loop (and the echo, which inherits it) was scheduled (`--rt-priority`).
    pub scheduling: Scheduling,
    /// What carried the echo (reports from before `--over` existed were all TCP).
    #[serde(default)]
    pub over: FloorTransport,
}

impl FloorReport {
    /// Stale periods as a fraction of all periods.
    pub fn stale_fraction(&self) -> f64 {
        if self.periods == 0 {
            0.0
        } else {
            self.stale as f64 / self.periods as f64
        }
    }
}

impl std::fmt::Display for FloorReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let us = |s: &Option<LatencySummary>| match s {
            Some(s) => format!("p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs", s.p50_us, s.p99_us, s.max_us),
            None => "none".into(),
        };
        write!(
            f,
            "{} periods of {:.0} µs between two processes over {} at {}: {} without their echo in time ({:.3} %); round trip {}; wake-up lateness {}",
            self.periods,
            self.period_us,
            self.over,
            self.scheduling,
            self.stale,
            100.0 * self.stale_fraction(),
            us(&self.round_trip),
            us(&self.wake_lateness)
        )?;
        if let (Some(steal), Some(busy)) = (self.cpu_steal, self.cpu_busy) {
            write!(f, "; CPU stolen by the hypervisor {:.1} % (busy {:.1} %)", 100.0 * steal, 100.0 * busy)?;
        }
        Ok(())
    }
}

/// The echo side: connect to `addr` and send every 8-byte word straight back until the other side closes.
pub fn echo(addr: SocketAddr) -> io::Result<()> {
    let mut stream = TcpStream::connect_timeout(&addr, CONNECT_TIMEOUT)?;
    stream.set_nodelay(true)?;
    let mut word = [0u8; 8];
    loop {
        let r = stream.read_exact(&mut word).and_then(|()| stream.write_all(&word));
        match r {
            Ok(()) => {}
            // The loop closed its end: done (a last echo may meet the closed socket).
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::UnexpectedEof | io::ErrorKind::BrokenPipe | io::ErrorKind::ConnectionReset
                ) =>
            {
                return Ok(())
            }
            Err(e) => return Err(e),
        }
    }
}

/// One end of the loop's link to its echo.
trait EchoLink {
    fn send(&mut self, k: u64) -> io::Result<()>;
    /// When the echo of `k` arrived, if it did before `deadline`; older echoes are dropped.
    fn wait_for(&mut self, k: u64, deadline: Instant) -> io::Result<Option<Instant>>;
}

struct TcpLink {
    stream: TcpStream,
    reply: Reply,
}

impl EchoLink for TcpLink {
    fn send(&mut self, k: u64) -> io::Result<()> {
        self.stream.write_all(&k.to_le_bytes())
    }
    fn wait_for(&mut self, k: u64, deadline: Instant) -> io::Result<Option<Instant>> {
        self.reply.wait_for(&mut self.stream, k, deadline)
    }
}

/// The robot side: accept the echo process on `listener`, then run `options.periods` periods.
pub fn measure(listener: &TcpListener, options: &FloorOptions) -> io::Result<FloorReport> {
    check(options)?;
    let stream = accept_within(listener, CONNECT_TIMEOUT)?;
    stream.set_nodelay(true)?;
    stream.set_nonblocking(true)?;
    run_loop(&mut TcpLink { stream, reply: Reply::default() }, options, FloorTransport::Tcp)
}

fn check(options: &FloorOptions) -> io::Result<()> {
    if options.period.is_zero() {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "the period must be positive"));
    }
    Ok(())
}

fn zenoh_error(e: impl std::fmt::Display) -> io::Error {
    io::Error::other(format!("zenoh: {e}"))
}

/// The echo's sequence number, or None for a payload that is not 8 bytes.
fn decode_word(bytes: &[u8]) -> Option<u64> {
    Some(u64::from_le_bytes(bytes.try_into().ok()?))
}

/// The sequence number the loop sends until its first echo comes back (the echo process subscribed).
const WARM_UP: u64 = u64::MAX;

struct ZenohLink {
    ping: Publisher<'static>,
    pong: Receiver<(u64, Instant)>,
    _subscriber: Subscriber<()>,
}

impl EchoLink for ZenohLink {
    fn send(&mut self, k: u64) -> io::Result<()> {
        self.ping.put(k.to_le_bytes().to_vec()).wait().map_err(zenoh_error)
    }
    /// As the plant judges a command: in time if zenoh delivered it to this process before `deadline`
    /// (the moment the callback saw it), whenever this thread gets round to it.
    fn wait_for(&mut self, k: u64, deadline: Instant) -> io::Result<Option<Instant>> {
        loop {
            let got = match self.pong.try_recv() {
                Ok(got) => got,
                Err(TryRecvError::Disconnected) => return Err(zenoh_error("the echo subscriber is gone")),
                Err(TryRecvError::Empty) => {
                    let now = Instant::now();
                    if now >= deadline {
                        return Ok(None);
                    }
                    match self.pong.recv_timeout(deadline - now) {
                        Ok(got) => got,
                        Err(RecvTimeoutError::Timeout) => return Ok(None),
                        Err(RecvTimeoutError::Disconnected) => {
                            return Err(zenoh_error("the echo subscriber is gone"))
                        }
                    }
                }
            };
            match got {
                (j, at) if j == k => return Ok((at <= deadline).then_some(at)),
                _ => continue,
            }
        }
    }
}

/// The robot side over zenoh: publish on `reach/floor/ping` of `session`, wait for the echo process
/// ([`serve_zenoh_echo`]) to answer, then run `options.periods` periods. `over` names the transport the
/// session was configured with, for the report.
pub fn measure_zenoh(
    session: &Session,
    options: &FloorOptions,
    over: FloorTransport,
) -> io::Result<FloorReport> {
    check(options)?;
    let keys = Keys::default();
    let ping = declare_control_publisher(
        session,
        keys.floor("ping"),
        Encoding::APPLICATION_OCTET_STREAM,
        false,
        over.link(),
    )
    .map_err(zenoh_error)?;
    // Far more than a run's worth of stale echoes in flight; a full queue drops (never blocks zenoh).
    let (tx, pong) = mpsc::sync_channel(4096);
    let subscriber = session
        .declare_subscriber(keys.floor("pong"))
        .callback(move |s| {
            if let Some(k) = decode_word(&s.payload().to_bytes()) {
                let _ = tx.try_send((k, Instant::now()));
            }
        })
        .wait()
        .map_err(zenoh_error)?;
    let mut link = ZenohLink { ping, pong, _subscriber: subscriber };
    let deadline = Instant::now() + CONNECT_TIMEOUT;
    loop {
        link.send(WARM_UP)?;
        if link.wait_for(WARM_UP, Instant::now() + Duration::from_millis(20))?.is_some() {
            break;
        }
        if Instant::now() >= deadline {
            return Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "the echo process did not answer over zenoh",
            ));
        }
    }
    while link.pong.try_recv().is_ok() {}
    run_loop(&mut link, options, over)
}

/// The echo over zenoh: answer every `reach/floor/ping` on `reach/floor/pong` from the subscriber
/// callback, until the returned subscriber is dropped (`over`: the transport `session` was opened with).
pub fn serve_zenoh_echo(session: &Session, over: FloorTransport) -> io::Result<Subscriber<()>> {
    let keys = Keys::default();
    let pong = declare_control_publisher(
        session,
        keys.floor("pong"),
        Encoding::APPLICATION_OCTET_STREAM,
        false,
        over.link(),
    )
    .map_err(zenoh_error)?;
    session
        .declare_subscriber(keys.floor("ping"))
        .callback(move |s| {
            if let Some(k) = decode_word(&s.payload().to_bytes()) {
                // Drop congestion control: a put can only fail if the session is closing.
                let _ = pong.put(k.to_le_bytes().to_vec()).wait();
            }
        })
        .wait()
        .map_err(zenoh_error)
}

/// The plant's real-time schedule against `link`.
fn run_loop(
    link: &mut impl EchoLink,
    options: &FloorOptions,
    over: FloorTransport,
) -> io::Result<FloorReport> {
    precise_timers();
    let cpu_before = cpu_times();
    let period = options.period;
    let mut round_trip = LatencyHistogram::default();
    let mut wake_lateness = LatencyHistogram::default();
    let mut stale = 0;
    let mut next = Instant::now() + period;
    for k in 0..options.periods {
        let sent = Instant::now();
        link.send(k)?;
        match link.wait_for(k, next)? {
            Some(at) => round_trip.record(at.saturating_duration_since(sent)),
            None => stale += 1,
        }
        let now = Instant::now();
        if now < next {
            std::thread::sleep(next - now);
        }
        let woke = Instant::now();
        wake_lateness.record(woke.saturating_duration_since(next));
        next += period;
        // The plant's rule after a stall.
        if woke > next + RESYNC_AFTER_PERIODS * period {
            next = woke + period;
        }
    }
    let (cpu_steal, cpu_busy) = match (cpu_before, cpu_times()) {
        (Some(a), Some(b)) => {
            let total = b.total.saturating_sub(a.total).max(1) as f64;
            (
                Some(b.steal.saturating_sub(a.steal) as f64 / total),
                Some(b.busy.saturating_sub(a.busy) as f64 / total),
            )
        }
        _ => (None, None),
    };
    Ok(FloorReport {
        period_us: period.as_secs_f64() * 1e6,
        periods: options.periods,
        stale,
        round_trip: round_trip.summary(),
        wake_lateness: wake_lateness.summary(),
        cpu_steal,
        cpu_busy,
        scheduling: protocol::realtime::current(),
        over,
    })
}

fn accept_within(listener: &TcpListener, timeout: Duration) -> io::Result<TcpStream> {
    listener.set_nonblocking(true)?;
    let deadline = Instant::now() + timeout;
    loop {
        match listener.accept() {
            Ok((stream, _)) => {
                stream.set_nonblocking(false)?;
                return Ok(stream);
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock && Instant::now() < deadline => {
                std::thread::sleep(Duration::from_millis(5))
            }
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                return Err(io::Error::new(io::ErrorKind::TimedOut, "the echo process did not connect"))
            }
            Err(e) => return Err(e),
        }
    }
}

/// The echo being read: TCP may deliver a word in pieces, and a late echo arrives in a later period.
#[derive(Default)]
struct Reply {
    word: [u8; 8],
    filled: usize,
}

impl Reply {
    /// Read until the echo of `k` is in (when it was read) or `deadline` passes with nothing to read
    /// (None); older echoes are dropped. An echo that was there before the deadline counts even if this
    /// thread reads it later, as the plant takes a command queued before its period ended. The stream is
    /// non-blocking and the wait is `ppoll`'s, to the nanosecond: a socket read timeout (`SO_RCVTIMEO`)
    /// counts in scheduler ticks and overshot the deadline by up to 4 ms.
    fn wait_for(&mut self, stream: &mut TcpStream, k: u64, deadline: Instant) -> io::Result<Option<Instant>> {
        loop {
            match stream.read(&mut self.word[self.filled..]) {
                Ok(0) => return Err(io::Error::new(io::ErrorKind::UnexpectedEof, "the echo process left")),
                Ok(n) => {
                    self.filled += n;
                    if self.filled == self.word.len() {
                        self.filled = 0;
                        if u64::from_le_bytes(self.word) == k {
                            return Ok(Some(Instant::now()));
                        }
                    }
                    continue;
                }
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {}
                Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            }
            let now = Instant::now();
            if now >= deadline || !wait_readable(stream, deadline - now)? {
                return Ok(None);
            }
        }
    }
}

/// Wait until `stream` is readable (true) or `timeout` passes (false).
#[cfg(target_os = "linux")]
fn wait_readable(stream: &TcpStream, timeout: Duration) -> io::Result<bool> {
    use std::os::fd::AsRawFd;
    let mut fd = libc::pollfd { fd: stream.as_raw_fd(), events: libc::POLLIN, revents: 0 };
    let ts = libc::timespec {
        tv_sec: timeout.as_secs() as libc::time_t,
        tv_nsec: timeout.subsec_nanos() as libc::c_long,
    };
    // SAFETY: one valid pollfd, a valid timespec, no signal mask.
    let r = unsafe { libc::ppoll(&mut fd, 1, &ts, std::ptr::null()) };
    poll_result(r)
}

/// `poll`'s return value: readable, timed out, or interrupted (as readable: the caller reads and looks).
fn poll_result(r: libc::c_int) -> io::Result<bool> {
    if r < 0 {
        let e = io::Error::last_os_error();
        return if e.kind() == io::ErrorKind::Interrupted { Ok(true) } else { Err(e) };
    }
    Ok(r > 0)
}

/// Wait until `stream` is readable (true) or `timeout` passes (false; to the millisecond, rounded up).
#[cfg(all(unix, not(target_os = "linux")))]
fn wait_readable(stream: &TcpStream, timeout: Duration) -> io::Result<bool> {
    use std::os::fd::AsRawFd;
    let mut fd = libc::pollfd { fd: stream.as_raw_fd(), events: libc::POLLIN, revents: 0 };
    let ms = timeout.as_micros().div_ceil(1000).min(i32::MAX as u128) as libc::c_int;
    // SAFETY: one valid pollfd.
    poll_result(unsafe { libc::poll(&mut fd, 1, ms) })
}

/// The machine's CPU time so far (all CPUs, in clock ticks): stolen by the hypervisor, busy, total.
struct CpuTimes {
    steal: u64,
    busy: u64,
    total: u64,
}

fn cpu_times() -> Option<CpuTimes> {
    let stat = std::fs::read_to_string("/proc/stat").ok()?;
    parse_cpu_line(stat.lines().next()?)
}

/// `cpu  user nice system idle iowait irq softirq steal …` (proc(5)).
fn parse_cpu_line(line: &str) -> Option<CpuTimes> {
    let mut fields = line.split_whitespace();
    if fields.next()? != "cpu" {
        return None;
    }
    let v: Vec<u64> = fields.take(8).map(str::parse).collect::<Result<_, _>>().ok()?;
    let [user, nice, system, idle, iowait, irq, softirq, steal] = v.try_into().ok()?;
    Some(CpuTimes {
        steal,
        busy: user + nice + system + irq + softirq,
        total: user + nice + system + idle + iowait + irq + softirq + steal,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_cpu_line_of_proc_stat() {
        let t = parse_cpu_line("cpu  100 5 40 800 10 3 2 40 0 0").unwrap();
        assert_eq!((t.steal, t.busy, t.total), (40, 150, 1000));
        assert!(parse_cpu_line("cpu0 1 2 3 4 5 6 7 8").is_none());
        assert!(parse_cpu_line("cpu 1 2 3").is_none());
    }

    /// The loop against an echo thread (the binary runs the echo as its own process): every period is
    /// answered, and what the report says adds up.
    #[test]
    fn an_echo_answers_every_period_it_can() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let peer = std::thread::spawn(move || echo(addr));
        let options = FloorOptions { period: Duration::from_millis(2), periods: 200 };
        let report = measure(&listener, &options).unwrap();
        drop(listener);
        let rtt = report.round_trip.clone().unwrap();
        assert_eq!(report.periods, 200);
        assert_eq!(rtt.count + report.stale, 200, "{report}");
        // A loopback echo takes ~0.15 ms of a 2 ms period; even a test machine in a stolen minute (1-4 %
        // of 1 ms periods missed by the echo process) answers far more than half of them.
        assert!(report.stale <= 100, "{report}");
        peer.join().unwrap().ok();
    }

    /// A client that answers only every other period: those it skips are all stale, and an echo that
    /// comes back late is not taken for a later period's.
    #[test]
    fn periods_without_their_echo_are_stale() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let addr = listener.local_addr().unwrap();
        let peer = std::thread::spawn(move || {
            let mut stream = TcpStream::connect(addr).unwrap();
            stream.set_nodelay(true).unwrap();
            let (mut word, mut held) = ([0u8; 8], None);
            while stream.read_exact(&mut word).is_ok() {
                let k = u64::from_le_bytes(word);
                if k % 4 == 1 {
                    // Answered late: sent in the next period, just before that period's own echo.
                    held = Some(word);
                } else if k % 2 == 0 {
                    if let Some(late) = held.take() {
                        stream.write_all(&late).unwrap();
                    }
                    stream.write_all(&word).unwrap();
                }
            }
        });
        let options = FloorOptions { period: Duration::from_millis(2), periods: 100 };
        let report = measure(&listener, &options).unwrap();
        let answered = report.round_trip.as_ref().map_or(0, |r| r.count);
        assert_eq!(answered + report.stale, 100, "{report}");
        assert!(answered <= 50 && report.stale >= 50, "{report}");
        assert!(answered >= 25, "{report}");
        peer.join().unwrap();
    }

    /// The same loop over zenoh, both transports, against an echo in this process (its own session,
    /// over loopback TCP as between two processes).
    #[test]
    fn a_zenoh_echo_answers_every_period_it_can() {
        for over in [FloorTransport::Zenoh, FloorTransport::ZenohLowLatency] {
            let held = protocol::session::reserve_loopback_endpoint();
            let robot = protocol::zenoh::open(over.zenoh_config(Some(held.as_str()), &[])).wait().unwrap();
            let peer = protocol::zenoh::open(over.zenoh_config(None, &[held.to_string()])).wait().unwrap();
            let echo = serve_zenoh_echo(&peer, over).unwrap();
            let options = FloorOptions { period: Duration::from_millis(2), periods: 200 };
            let report = measure_zenoh(&robot, &options, over).unwrap();
            let answered = report.round_trip.as_ref().map_or(0, |r| r.count);
            assert_eq!(answered + report.stale, 200, "{report}");
            assert_eq!(report.over, over);
            // zenoh's loopback round trip is ~0.2 ms of the 2 ms period (docs/BENCHMARKS.md); as for TCP,
            // even a stolen minute answers far more than half.
            assert!(report.stale <= 100, "{report}");
            drop(echo);
        }
    }

    #[test]
    fn a_zenoh_echo_that_never_answers_is_an_error() {
        let robot = protocol::zenoh::open(FloorTransport::Zenoh.zenoh_config(None, &[])).wait().unwrap();
        let options = FloorOptions { period: Duration::from_millis(1), periods: 10 };
        let err = measure_zenoh(&robot, &options, FloorTransport::Zenoh).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::TimedOut, "{err}");
    }

    #[test]
    fn echoes_of_any_other_size_are_ignored() {
        assert_eq!(decode_word(&7u64.to_le_bytes()), Some(7));
        assert_eq!(decode_word(&[1, 2, 3]), None);
        assert_eq!(decode_word(&[0; 9]), None);
    }

    #[test]
    fn a_peer_that_never_connects_is_an_error() {
        let listener = TcpListener::bind("127.0.0.1:0").unwrap();
        let err = accept_within(&listener, Duration::from_millis(50)).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::TimedOut);
    }
}
