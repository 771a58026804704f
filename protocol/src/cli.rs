//! The flag set every reach binary shares (zenoh's `CommonArgs` pattern): flatten [`CommonArgs`] into a
//! binary's clap struct and turn it into a session with [`crate::session::open`].

use std::path::PathBuf;

use clap::{Args, ValueEnum};

use crate::error::ProtocolError;
use crate::keys::{Keys, DEFAULT_PREFIX, DEFAULT_ROBOT};

/// zenoh's node modes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum ZenohMode {
    /// Talk directly to other peers (the embedded default: no router needed).
    #[default]
    Peer,
    /// Talk only through a router given with --connect.
    Client,
    /// Route for others (stages on other machines connect to it).
    Router,
}

impl ZenohMode {
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Peer => "peer",
            Self::Client => "client",
            Self::Router => "router",
        }
    }
}

/// Flags shared by every reach binary: how to reach the zenoh network, and which deployment to talk to.
#[derive(Args, Clone, Debug, Default)]
pub struct CommonArgs {
    /// zenoh mode of this process.
    #[arg(long, value_enum, default_value_t = ZenohMode::Peer, env = "REACH_ZENOH_MODE")]
    pub mode: ZenohMode,
    /// Endpoint to connect to, e.g. tcp/127.0.0.1:7447 (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub connect: Vec<String>,
    /// Endpoint to listen on, e.g. tcp/0.0.0.0:7447 (repeatable).
    #[arg(long, value_name = "ENDPOINT")]
    pub listen: Vec<String>,
    /// A zenoh configuration file (JSON5); the flags above are applied on top of it.
    #[arg(long, value_name = "FILE.json5", env = "REACH_ZENOH_CONFIG")]
    pub zenoh_config: Option<PathBuf>,
    /// Turn off zenoh's multicast scouting (discovery of peers on the LAN); --connect still works.
    #[arg(long)]
    pub no_multicast_scouting: bool,
    /// First chunk(s) of every key expression.
    #[arg(long, default_value = DEFAULT_PREFIX, env = "REACH_PREFIX")]
    pub prefix: String,
    /// Robot id used in robot-specific keys.
    #[arg(long, default_value = DEFAULT_ROBOT, env = "REACH_ROBOT")]
    pub robot: String,
}

impl CommonArgs {
    /// The key builder for `--prefix` and `--robot`.
    pub fn keys(&self) -> Result<Keys, ProtocolError> {
        Keys::new(&self.prefix, &self.robot)
    }

    /// Flags for a process on the embedded loopback default: peer mode, no multicast, connecting to
    /// `connect` and listening on `listen`.
    pub fn loopback(connect: &[String], listen: &[String]) -> Self {
        Self {
            mode: ZenohMode::Peer,
            connect: connect.to_vec(),
            listen: listen.to_vec(),
            no_multicast_scouting: true,
            prefix: DEFAULT_PREFIX.into(),
            robot: DEFAULT_ROBOT.into(),
            zenoh_config: None,
        }
    }

    /// The same flags as command-line arguments, to start a child process on the same network.
    pub fn to_args(&self) -> Vec<String> {
        let mut a = vec!["--mode".to_string(), self.mode.as_str().to_string()];
        for c in &self.connect {
            a.extend(["--connect".to_string(), c.clone()]);
        }
        for l in &self.listen {
            a.extend(["--listen".to_string(), l.clone()]);
        }
        if let Some(f) = &self.zenoh_config {
            a.extend(["--zenoh-config".to_string(), f.display().to_string()]);
        }
        if self.no_multicast_scouting {
            a.push("--no-multicast-scouting".to_string());
        }
        a.extend(["--prefix".to_string(), self.prefix.clone(), "--robot".to_string(), self.robot.clone()]);
        a
    }
}

/// Resolves on Ctrl-C (SIGINT) or SIGTERM (what `kill`, systemd and container runtimes send): every
/// binary's shutdown signal for its node's `serve`, so that a stage stops cleanly either way and `reach up`
/// stops its stages instead of orphaning them.
pub async fn stop_signal() {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{signal, SignalKind};
        match signal(SignalKind::terminate()) {
            Ok(mut term) => tokio::select! {
                _ = tokio::signal::ctrl_c() => tracing::info!("Ctrl-C: stopping"),
                _ = term.recv() => tracing::info!("SIGTERM: stopping"),
            },
            Err(e) => {
                tracing::warn!("cannot watch SIGTERM ({e}); only Ctrl-C stops this process cleanly");
                let _ = tokio::signal::ctrl_c().await;
                tracing::info!("Ctrl-C: stopping");
            }
        }
    }
    #[cfg(not(unix))]
    {
        let _ = tokio::signal::ctrl_c().await;
        tracing::info!("Ctrl-C: stopping");
    }
}

/// Logging for every binary: `RUST_LOG` filters (default `info`, zenoh itself at `warn`), to stderr.
pub fn init_tracing() {
    use tracing_subscriber::EnvFilter;
    let filter = EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| EnvFilter::new("info,zenoh=warn,zenoh_transport=warn"));
    let _ = tracing_subscriber::fmt().with_env_filter(filter).with_writer(std::io::stderr).try_init();
}
