//! Every stage as its own process: find the stage binaries, start them on one of two networks, wait for
//! their liveliness tokens, and stop them (SIGTERM-free: a kill on drop, after the stages have been asked
//! nothing more — every stage persists its work before replying).
//!
//! The networks ([`Network`]): the embedded default is a mesh of peers on loopback (multicast scouting
//! off, each stage listening on its own endpoint and connecting to those started before it); the other is
//! a zenoh router (`reach router` or `zenohd`) with every stage a zenoh client of it, so stages reach each
//! other only through the router — the topology for stages on several machines.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use protocol::access::{Credentials, Identity, TlsFiles};
use protocol::cli::{CommonArgs, ZenohMode};
use protocol::session::{wait_alive, LoopbackEndpoint};
use protocol::zenoh::Session;
use protocol::Keys;

use crate::error::{Error, Result};

/// Where the stage binaries are: `REACH_BIN_DIR`, else the directory of the running executable (cargo
/// puts every workspace binary there), else its parent (tests run from `target/<profile>/deps`).
pub fn binary(name: &str) -> Result<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("REACH_BIN_DIR") {
        dirs.push(PathBuf::from(d));
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Some(d) = exe.parent() {
            dirs.push(d.to_path_buf());
            if let Some(p) = d.parent() {
                dirs.push(p.to_path_buf());
            }
        }
    }
    for d in &dirs {
        let p = d.join(name);
        if p.is_file() {
            return Ok(p);
        }
    }
    Err(Error::BinaryNotFound {
        name: name.into(),
        searched: dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(" or "),
    })
}

/// A running stage process, killed when dropped.
pub struct Stage {
    pub name: String,
    pub child: Child,
    /// The endpoint others reach it on: its own listener in the mesh, the router's behind a router.
    pub endpoint: String,
    /// The mesh listener's port, held for the stage's lifetime (see [`LoopbackEndpoint`]).
    pub port: Option<LoopbackEndpoint>,
    /// How to start it again ([`Stage::supervise`]); `None` for a process this launcher did not start.
    pub restart: Option<Restart>,
}

/// The command a stage was started with, to start it again on the same endpoint, and when it was.
#[derive(Clone, Debug)]
pub struct Restart {
    program: PathBuf,
    args: Vec<String>,
    log: String,
    dir: PathBuf,
    log_file: Option<PathBuf>,
    /// Restarts within the last [`RESTART_WINDOW`].
    recent: Vec<Instant>,
}

/// A stage that exits more than [`MAX_RESTARTS`] times within this window is not started again (it
/// fails at start: a bad flag, a corrupt file, a port taken), so the launcher does not spin on it.
pub const RESTART_WINDOW: Duration = Duration::from_secs(60);
pub const MAX_RESTARTS: usize = 5;

/// What [`Stage::supervise`] did about a stage that exited.
#[derive(Debug)]
pub enum Supervised {
    /// Exited with `status` and was started again (`count`-th restart within the window).
    Restarted { status: ExitStatus, count: usize },
    /// Exited with `status` and was left down: it exited too often, or could not be started.
    GaveUp { status: ExitStatus, why: String },
}

impl Restart {
    fn spawn(&self, name: &str) -> Result<Child> {
        let mut cmd = Command::new(&self.program);
        cmd.args(&self.args);
        cmd.env("RUST_LOG", &self.log).current_dir(&self.dir).stdin(Stdio::null()).stdout(Stdio::null());
        if let Some(path) = &self.log_file {
            // A restarted stage appends to its log, so that what it said before it died stays there.
            let f = std::fs::OpenOptions::new().create(true).append(true).open(path).map_err(|source| {
                Error::Io { what: "cannot open the stage log", path: path.clone(), source }
            })?;
            cmd.stderr(f);
        }
        cmd.spawn()
            .map_err(|source| Error::Spawn { stage: format!("{name} ({})", self.program.display()), source })
    }
}

impl Stage {
    pub fn stop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Ask the process to stop as Ctrl-C does (SIGINT, through `kill -INT`) and wait up to `timeout` for
    /// it to finish its work (the monitor closes its .rrd file); killed if it does not.
    pub fn interrupt(&mut self, timeout: Duration) {
        let asked = Command::new("kill").args(["-INT", &self.child.id().to_string()]).status();
        if matches!(asked, Ok(s) if s.success()) {
            let deadline = std::time::Instant::now() + timeout;
            while std::time::Instant::now() < deadline {
                if self.exited().is_some() {
                    return;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        self.stop();
    }

    /// Whether the process has exited (and how).
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// If the process has exited, start it again with the same command on the same endpoint (its
    /// neighbours reconnect to it), unless it exited more than [`MAX_RESTARTS`] times within
    /// [`RESTART_WINDOW`]; `None` while it runs (or once given up on).
    pub fn supervise(&mut self) -> Option<Supervised> {
        let status = self.exited()?;
        let restart = self.restart.as_mut()?;
        let now = Instant::now();
        restart.recent.retain(|t| now.duration_since(*t) < RESTART_WINDOW);
        if restart.recent.len() >= MAX_RESTARTS {
            self.restart = None;
            let why = format!("it exited {} times within {RESTART_WINDOW:?}", MAX_RESTARTS + 1);
            return Some(Supervised::GaveUp { status, why });
        }
        match restart.spawn(&self.name) {
            Ok(child) => {
                self.child = child;
                restart.recent.push(now);
                Some(Supervised::Restarted { status, count: restart.recent.len() })
            }
            Err(e) => {
                self.restart = None;
                Some(Supervised::GaveUp { status, why: e.to_string() })
            }
        }
    }
}

impl Drop for Stage {
    fn drop(&mut self) {
        self.stop();
    }
}

/// How the stages find each other.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum Network {
    /// Peers on loopback, each listening on a free port and connecting to the stages started before it
    /// (the embedded default: no router needed).
    #[default]
    Mesh,
    /// Every stage a zenoh client of the router at this endpoint (e.g. `tcp/10.0.0.1:7447`): clients
    /// neither listen nor connect to each other, so all traffic goes through the router.
    Router(String),
}

impl Network {
    /// The zenoh flags of a process on this network that connects to `connect` (mesh) and, in the mesh,
    /// listens on `listen`.
    pub fn zenoh_args(&self, connect: &[String], listen: Option<&str>) -> CommonArgs {
        match self {
            Network::Mesh => {
                CommonArgs::loopback(connect, &listen.map(String::from).into_iter().collect::<Vec<_>>())
            }
            Network::Router(router) => CommonArgs {
                mode: ZenohMode::Client,
                connect: vec![router.clone()],
                no_multicast_scouting: true,
                ..CommonArgs::loopback(&[], &[])
            },
        }
    }
}

/// How stages are started.
#[derive(Clone, Debug)]
pub struct Launch {
    /// Working directory of every stage.
    pub dir: PathBuf,
    /// `RUST_LOG` of the stages.
    pub log: String,
    /// Where each stage's stderr goes (`<name>.log` in this directory), or inherited when `None`.
    pub log_dir: Option<PathBuf>,
    /// How the stages find each other.
    pub network: Network,
    /// Authentication and access control (docs/security.md): each stage started with its own zenoh
    /// configuration; `None`: none (development).
    pub access: Option<Access>,
}

impl Default for Launch {
    fn default() -> Self {
        Self {
            dir: PathBuf::from("."),
            log: "warn".into(),
            log_dir: None,
            network: Network::Mesh,
            access: None,
        }
    }
}

/// The access control of a launch: the credentials of its data directory, the deployment's keys (the
/// policy names them), and behind a TLS router the CA (and client certificate) every client needs.
#[derive(Clone, Debug)]
pub struct Access {
    pub credentials: Credentials,
    pub keys: Keys,
    pub tls: Option<TlsFiles>,
}

impl Access {
    /// The zenoh configuration of the stage `name` (an [`Identity`]'s username) on `network`, written
    /// to `<data-dir>/access/<name>.json5`: a peer of the mesh enforcing the policy on what enters it,
    /// or a client of the router (which enforces it).
    pub fn stage_config(&self, name: &str, network: &Network) -> Result<PathBuf> {
        let identity = Identity::from_user(name).filter(|i| i.is_stage()).ok_or_else(|| {
            Error::Usage(format!("{name} is not a stage with an identity (docs/security.md)"))
        })?;
        let config = match network {
            Network::Mesh => self.credentials.mesh_config(&self.keys, identity),
            Network::Router(router) => {
                self.credentials.client_config(identity, std::slice::from_ref(router), self.tls.as_ref())
            }
        };
        self.credentials
            .write_config(name, &config)
            .map_err(|e| Error::Zenoh { what: format!("the configuration of {name}"), reason: e.to_string() })
    }
}

impl Launch {
    /// Start `binary args…`: in the mesh on a fresh loopback endpoint, connected to `connect`; behind a
    /// router as its client (`connect` is not needed there).
    pub fn start(&self, name: &str, binary_name: &str, args: &[&str], connect: &[String]) -> Result<Stage> {
        let (endpoint, port, zenoh) = match &self.network {
            Network::Mesh => {
                let port = LoopbackEndpoint::reserve().map_err(|e| Error::Zenoh {
                    what: format!("a loopback endpoint for {name}"),
                    reason: e.to_string(),
                })?;
                let zenoh = self.network.zenoh_args(connect, Some(port.as_str()));
                (port.to_string(), Some(port), zenoh)
            }
            Network::Router(router) => (router.clone(), None, self.network.zenoh_args(&[], None)),
        };
        let mut zenoh = zenoh;
        if let Some(access) = &self.access {
            zenoh.zenoh_config = Some(access.stage_config(name, &self.network)?);
        }
        let restart = Restart {
            program: binary(binary_name)?,
            args: args.iter().map(|a| a.to_string()).chain(zenoh_flags(&zenoh)).collect(),
            log: self.log.clone(),
            dir: self.dir.clone(),
            log_file: self.log_dir.as_ref().map(|d| d.join(format!("{name}.log"))),
            recent: Vec::new(),
        };
        if let Some(path) = &restart.log_file {
            // A new launch starts its logs afresh; restarts append ([`Restart::spawn`]).
            std::fs::File::create(path).map_err(|source| Error::Io {
                what: "cannot create the stage log",
                path: path.clone(),
                source,
            })?;
        }
        let child = restart.spawn(name)?;
        Ok(Stage { name: name.into(), child, endpoint, port, restart: Some(restart) })
    }
}

/// `args` as flags, without `--prefix` and `--robot`: a stage keeps its defaults and `REACH_PREFIX` /
/// `REACH_ROBOT` from the environment.
pub fn zenoh_flags(args: &CommonArgs) -> Vec<String> {
    let mut flags = args.to_args();
    if let Some(i) = flags.iter().position(|f| f == "--prefix") {
        flags.truncate(i);
    }
    flags
}

/// Wait until every liveliness `keys` answers.
pub async fn wait_all_alive(session: &Session, keys: &[String], timeout: Duration) -> Result<()> {
    for k in keys {
        wait_alive(session, k, timeout)
            .await
            .map_err(|e| Error::NotAlive { stage: k.clone(), reason: e.to_string() })?;
    }
    Ok(())
}

/// The directory holding `scenarios/` etc. when run from a checkout (the workspace root).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}
