//! The one session setup every binary and test shares.

use std::time::Duration;

use zenoh::{Config, Session};

use crate::cli::{CommonArgs, ZenohMode};
use crate::error::ProtocolError;
use crate::keys::Keys;

fn insert(config: &mut Config, key: &str, value: &str) -> Result<(), ProtocolError> {
    config.insert_json5(key, value).map_err(|e| ProtocolError::Config(format!("{key} = {value}: {e}")))
}

fn json_list(items: &[String]) -> String {
    serde_json::to_string(items).expect("strings serialise")
}

/// The zenoh configuration for `args`: the config file (if any), then the flags on top.
pub fn zenoh_config(args: &CommonArgs) -> Result<Config, ProtocolError> {
    let mut config = match &args.zenoh_config {
        Some(path) => Config::from_file(path)
            .map_err(|e| ProtocolError::Config(format!("cannot load {}: {e}", path.display())))?,
        None => Config::default(),
    };
    // The file decides the mode unless the flag was moved off its default.
    if args.zenoh_config.is_none() || args.mode != ZenohMode::Peer {
        insert(&mut config, "mode", &format!("\"{}\"", args.mode.as_str()))?;
    }
    if !args.connect.is_empty() {
        insert(&mut config, "connect/endpoints", &json_list(&args.connect))?;
    }
    if !args.listen.is_empty() {
        insert(&mut config, "listen/endpoints", &json_list(&args.listen))?;
    }
    if args.no_multicast_scouting {
        insert(&mut config, "scouting/multicast/enabled", "false")?;
    }
    Ok(config)
}

/// Whether `session` is connected to another zenoh node (a router or a peer) within `timeout`. A session
/// whose every connection is refused (a deployment with access control and no credentials, or nothing
/// at the endpoint) opens all the same and only retries in the background: a client that must reach
/// others asks this first instead of waiting on silence.
pub async fn reaches_others(session: &Session, timeout: Duration) -> bool {
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let info = session.info();
        if info.routers_zid().await.next().is_some() || info.peers_zid().await.next().is_some() {
            return true;
        }
        if tokio::time::Instant::now() >= deadline {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// Open the session described by `args`.
pub async fn open(args: &CommonArgs) -> Result<Session, ProtocolError> {
    let config = zenoh_config(args)?;
    zenoh::open(config).await.map_err(ProtocolError::from)
}

/// The largest message reach sends across a low-latency link (see [`ControlLinkArgs`]). zenoh's
/// low-latency transport does not fragment: a message must fit one batch, whose size is the smaller of
/// the two ends' link MTUs (on TCP at most 64 KiB; 48 KiB between two processes on loopback here), and a
/// larger one never arrives (a 100 kB sample between two low-latency peers: not in 10 s; zenoh's receiver
/// finds its length invalid). Half of that leaves room for zenoh's headers.
pub const LOW_LATENCY_MAX_MESSAGE: usize = 32 * 1024;

/// The flag of the two processes at the ends of the 1 kHz control link: the robot and the executor.
#[derive(clap::Args, Clone, Copy, Debug, Default)]
pub struct ControlLinkArgs {
    /// Use zenoh's low-latency transport on the link to a peer that asks for it too (give it to the robot
    /// and the executor): a sample is written to the socket by the thread that publishes it, instead of
    /// waiting in a queue for a transmit thread — one thread wake-up less per message, and no drop or
    /// 1 ms wait when that thread is late. Links to other peers keep zenoh's default transport. Costs:
    /// this process's links carry no priorities, and a link between two low-latency peers carries no
    /// message over 32 KiB (the robot refuses to start if its info is larger).
    #[arg(long)]
    pub low_latency_link: bool,
}

impl ControlLinkArgs {
    /// Turn `config` into a low-latency one if the flag is given (zenoh requires QoS off with it).
    pub fn apply(&self, config: &mut Config) -> Result<(), ProtocolError> {
        if self.low_latency_link {
            insert(config, "transport/unicast/lowlatency", "true")?;
            insert(config, "transport/unicast/qos/enabled", "false")?;
        }
        Ok(())
    }
}

/// Open the session of a process on the control link: [`open`], with [`ControlLinkArgs`] applied.
pub async fn open_control_link(args: &CommonArgs, link: ControlLinkArgs) -> Result<Session, ProtocolError> {
    let mut config = zenoh_config(args)?;
    link.apply(&mut config)?;
    zenoh::open(config).await.map_err(ProtocolError::from)
}

/// A loopback-only peer configuration for tests: multicast scouting off, listening on `listen`
/// (`tcp/127.0.0.1:0` when None: an ephemeral port) and connecting to `connect`.
pub fn loopback_config(listen: Option<&str>, connect: &[String]) -> Config {
    let mut config = Config::default();
    let listen = listen.unwrap_or("tcp/127.0.0.1:0");
    // These keys and values are fixed and valid; a failure here is a bug in this function.
    insert(&mut config, "mode", "\"peer\"").expect("mode");
    insert(&mut config, "scouting/multicast/enabled", "false").expect("multicast");
    insert(&mut config, "listen/endpoints", &json_list(&[listen.to_string()])).expect("listen");
    if !connect.is_empty() {
        insert(&mut config, "connect/endpoints", &json_list(connect)).expect("connect");
    }
    config
}

/// A `tcp/127.0.0.1:PORT` endpoint held for a process that others must connect to (zenoh does not report
/// the port it picked for `:0`, so the launcher picks it).
///
/// The port stays reserved while this value lives: a socket bound to it with `SO_REUSEADDR` but not
/// listening. Zenoh's listener (which sets `SO_REUSEADDR` too) can still bind and listen on it, while the
/// kernel hands it to no other `bind(…:0)` and to no outgoing connection as its source port. Picking a
/// free port and releasing it at once lost that race in a CI run: with ~30 zenoh processes connecting on
/// loopback, another test's connection took the port in the ~100 ms before the stage bound it ("Address
/// already in use").
pub struct LoopbackEndpoint {
    endpoint: String,
    port: u16,
    _hold: tokio::net::TcpSocket,
}

impl LoopbackEndpoint {
    /// Reserve a free loopback port.
    pub fn reserve() -> Result<Self, ProtocolError> {
        let fail = |e: std::io::Error| ProtocolError::Config(format!("cannot reserve a loopback port: {e}"));
        let hold = tokio::net::TcpSocket::new_v4().map_err(fail)?;
        hold.set_reuseaddr(true).map_err(fail)?;
        hold.bind(std::net::SocketAddr::from(([127, 0, 0, 1], 0))).map_err(fail)?;
        let port = hold.local_addr().map_err(fail)?.port();
        Ok(Self { endpoint: format!("tcp/127.0.0.1:{port}"), port, _hold: hold })
    }

    /// `tcp/127.0.0.1:PORT`.
    pub fn as_str(&self) -> &str {
        &self.endpoint
    }

    /// The port alone (for a program that takes `--port`).
    pub fn port(&self) -> u16 {
        self.port
    }
}

impl std::fmt::Display for LoopbackEndpoint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.endpoint)
    }
}

/// A held loopback endpoint for a test process (see [`LoopbackEndpoint`]); panics if the machine has no
/// free loopback port.
pub fn reserve_loopback_endpoint() -> LoopbackEndpoint {
    LoopbackEndpoint::reserve().expect("reserve a loopback port")
}

/// Open a loopback peer for tests (see [`loopback_config`]).
pub async fn open_loopback(listen: Option<&str>, connect: &[String]) -> Result<Session, ProtocolError> {
    zenoh::open(loopback_config(listen, connect)).await.map_err(ProtocolError::from)
}

/// Declare this process's liveliness token `reach/alive/{component}/{instance}`; keep it alive as long
/// as the process should be seen.
pub async fn declare_alive(
    session: &Session,
    keys: &Keys,
    component: &str,
    instance: &str,
) -> Result<zenoh::liveliness::LivelinessToken, ProtocolError> {
    let key = keys.alive(component, instance);
    Ok(session.liveliness().declare_token(key).await?)
}

/// Wait until a liveliness token matching `key_expr` exists, or fail after `timeout`.
pub async fn wait_alive(session: &Session, key_expr: &str, timeout: Duration) -> Result<(), ProtocolError> {
    let deadline = tokio::time::Instant::now() + timeout;
    loop {
        let replies = session.liveliness().get(key_expr).timeout(Duration::from_millis(500)).await?;
        while let Ok(reply) = replies.recv_async().await {
            if reply.result().is_ok() {
                return Ok(());
            }
        }
        if tokio::time::Instant::now() >= deadline {
            return Err(ProtocolError::Zenoh(format!("no live {key_expr} within {timeout:?}")));
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Declare a publisher for a control-rate stream (state, command, disturbance) at real-time priority.
/// `block` selects congestion control: lockstep streams must never lose a sample (block); real-time
/// streams must never stall the loop (drop). `link` is the flag the session was opened with
/// ([`open_control_link`]):
/// - default transport: express (no batching, so a 1 kHz sample leaves at once);
/// - low-latency link: not express. The low-latency transport writes every sample from the publishing
///   thread whatever the flag, but this session's links to peers that are not on it (observers, the
///   other stages) run zenoh's default transport with QoS off — one queue for every priority — where an
///   express sample under drop congestion control is lost whenever that queue's batch is still being
///   sent: 1 kHz states from a QoS-off express publisher reached clients 28 to 1716 of 3000 (five
///   peers in a mesh, a client attached to each in turn), all 3000 at every peer without express.
pub fn declare_control_publisher(
    session: &Session,
    key: String,
    encoding: zenoh::bytes::Encoding,
    block: bool,
    link: ControlLinkArgs,
) -> Result<zenoh::pubsub::Publisher<'static>, ProtocolError> {
    use zenoh::qos::{CongestionControl, Priority};
    use zenoh::Wait;
    let cc = if block { CongestionControl::Block } else { CongestionControl::Drop };
    Ok(session
        .declare_publisher(key)
        .encoding(encoding)
        .express(!link.low_latency_link)
        .priority(Priority::RealTime)
        .congestion_control(cc)
        .wait()?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sample of `size` bytes from `from` reaches a subscriber of `to`, intact.
    async fn delivers(from: &Session, to: &Session, key: &'static str, size: usize) {
        use zenoh::Wait;
        let payload: Vec<u8> = (0..size).map(|i| (i % 251) as u8).collect();
        let sub = to.declare_subscriber(key).await.unwrap();
        let publisher = from.declare_publisher(key).await.unwrap();
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        loop {
            publisher.put(payload.clone()).wait().unwrap();
            if let Ok(Ok(s)) = tokio::time::timeout(Duration::from_millis(200), sub.recv_async()).await {
                assert!(s.payload().to_bytes().as_ref() == payload.as_slice(), "{key}: payload changed");
                return;
            }
            assert!(tokio::time::Instant::now() < deadline, "nothing on {key} within 10 s");
        }
    }

    fn low_latency(held: Option<&LoopbackEndpoint>, connect: &[String]) -> Config {
        let mut config = loopback_config(held.map(|h| h.as_str()), connect);
        ControlLinkArgs { low_latency_link: true }.apply(&mut config).unwrap();
        config
    }

    #[test]
    fn the_low_latency_flag_sets_zenohs_transport_and_turns_qos_off() {
        let mut config = loopback_config(None, &[]);
        ControlLinkArgs::default().apply(&mut config).unwrap();
        assert_eq!(config.get_json("transport/unicast/lowlatency").unwrap(), "false");
        ControlLinkArgs { low_latency_link: true }.apply(&mut config).unwrap();
        assert_eq!(config.get_json("transport/unicast/lowlatency").unwrap(), "true");
        assert_eq!(config.get_json("transport/unicast/qos/enabled").unwrap(), "false");
    }

    /// Two low-latency peers talk over a low-latency link (messages up to [`LOW_LATENCY_MAX_MESSAGE`]);
    /// a low-latency peer and a default one (the executor and the database) talk over zenoh's default
    /// transport, which the link falls back to when one end does not ask for low latency: there a 4 MB
    /// message (a run's upload) crosses in both directions, fragmented as usual.
    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn low_latency_peers_talk_to_each_other_and_to_default_peers() {
        let held = LoopbackEndpoint::reserve().unwrap();
        let robot = zenoh::open(low_latency(Some(&held), &[])).await.unwrap();
        let executor = zenoh::open(low_latency(None, &[held.to_string()])).await.unwrap();
        let database = open_loopback(None, &[held.to_string()]).await.unwrap();
        delivers(&robot, &executor, "test/ll/state", 500).await;
        delivers(&executor, &robot, "test/ll/command", LOW_LATENCY_MAX_MESSAGE).await;
        delivers(&robot, &database, "test/ll/to-default", 4 << 20).await;
        delivers(&database, &robot, "test/ll/from-default", 4 << 20).await;
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn a_reserved_port_is_zenohs_to_listen_on_and_nobody_elses() {
        let held = LoopbackEndpoint::reserve().unwrap();
        // Nobody else is handed the port while it is held: 200 more reservations all differ from it.
        let others: Vec<LoopbackEndpoint> = (0..200).map(|_| LoopbackEndpoint::reserve().unwrap()).collect();
        assert!(others.iter().all(|o| o.port() != held.port()), "{held} handed out twice");
        // …but a zenoh peer listens on it (while it is held), and another connects there.
        let server = open_loopback(Some(held.as_str()), &[]).await.unwrap();
        let client = open_loopback(None, &[held.to_string()]).await.unwrap();
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        while !client.info().peers_zid().await.any(|z| z == server.zid()) {
            assert!(tokio::time::Instant::now() < deadline, "no session through {held}");
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        assert!(reaches_others(&client, Duration::from_secs(1)).await);
        // Nobody listens on a released port: a session connecting there reaches no one.
        let gone = LoopbackEndpoint::reserve().unwrap().to_string();
        let alone = open_loopback(None, &[gone]).await.unwrap();
        assert!(!reaches_others(&alone, Duration::from_millis(300)).await);
    }
}
