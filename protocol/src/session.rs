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

/// Open the session described by `args`.
pub async fn open(args: &CommonArgs) -> Result<Session, ProtocolError> {
    let config = zenoh_config(args)?;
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

/// A `tcp/127.0.0.1:PORT` endpoint on a port that was free a moment ago, for a test process that others
/// must connect to (zenoh does not report the port it picked for `:0` on loopback).
pub fn free_loopback_endpoint() -> String {
    let l = std::net::TcpListener::bind("127.0.0.1:0").expect("bind an ephemeral loopback port");
    format!("tcp/127.0.0.1:{}", l.local_addr().expect("local addr").port())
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

/// Declare a publisher for a control-rate stream (state, command, disturbance): express (no batching,
/// so a 1 kHz sample leaves at once) at real-time priority. `block` selects congestion control: lockstep
/// streams must never lose a sample (block); real-time streams must never stall the loop (drop).
pub fn declare_control_publisher(
    session: &Session,
    key: String,
    encoding: zenoh::bytes::Encoding,
    block: bool,
) -> Result<zenoh::pubsub::Publisher<'static>, ProtocolError> {
    use zenoh::qos::{CongestionControl, Priority};
    use zenoh::Wait;
    let cc = if block { CongestionControl::Block } else { CongestionControl::Drop };
    Ok(session
        .declare_publisher(key)
        .encoding(encoding)
        .express(true)
        .priority(Priority::RealTime)
        .congestion_control(cc)
        .wait()?)
}
