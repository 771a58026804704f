//! Every stage as its own process: find the stage binaries, start them on the embedded default (peer
//! mode, loopback, multicast scouting off, each listening on its own endpoint and connecting to those
//! started before it), wait for their liveliness tokens, and stop them (SIGTERM-free: a kill on drop, after
//! the stages have been asked nothing more — every stage persists its work before replying).

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use protocol::session::{free_loopback_endpoint, wait_alive};
use protocol::zenoh::Session;

/// Where the stage binaries are: `REACH_BIN_DIR`, else the directory of the running executable (cargo
/// puts every workspace binary there), else its parent (tests run from `target/<profile>/deps`).
pub fn binary(name: &str) -> Result<PathBuf, String> {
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
    Err(format!(
        "the stage binary `{name}` is not in {}; build every binary first (`cargo build --release --workspace --bins`) or set REACH_BIN_DIR",
        dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(" or ")
    ))
}

/// A running stage process, killed when dropped.
pub struct Stage {
    pub name: String,
    pub child: Child,
    /// The endpoint it listens on.
    pub endpoint: String,
}

impl Stage {
    pub fn stop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// Whether the process has exited (and how).
    pub fn exited(&mut self) -> Option<std::process::ExitStatus> {
        self.child.try_wait().ok().flatten()
    }
}

impl Drop for Stage {
    fn drop(&mut self) {
        self.stop();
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
}

impl Default for Launch {
    fn default() -> Self {
        Self { dir: PathBuf::from("."), log: "warn".into(), log_dir: None }
    }
}

impl Launch {
    /// Start `binary args…` on a fresh loopback endpoint, connected to `connect`.
    pub fn start(
        &self,
        name: &str,
        binary_name: &str,
        args: &[&str],
        connect: &[String],
    ) -> Result<Stage, String> {
        let endpoint = free_loopback_endpoint();
        let mut cmd = Command::new(binary(binary_name)?);
        cmd.args(args).args(["--listen", &endpoint, "--no-multicast-scouting"]);
        for c in connect {
            cmd.args(["--connect", c]);
        }
        cmd.env("RUST_LOG", &self.log).current_dir(&self.dir).stdin(Stdio::null()).stdout(Stdio::null());
        if let Some(d) = &self.log_dir {
            let f = std::fs::File::create(d.join(format!("{name}.log")))
                .map_err(|e| format!("cannot create the log of {name} in {}: {e}", d.display()))?;
            cmd.stderr(f);
        }
        let child = cmd.spawn().map_err(|e| format!("cannot start {name} ({binary_name}): {e}"))?;
        Ok(Stage { name: name.into(), child, endpoint })
    }
}

/// Wait until every liveliness `keys` answers.
pub async fn wait_all_alive(session: &Session, keys: &[String], timeout: Duration) -> Result<(), String> {
    for k in keys {
        wait_alive(session, k, timeout).await.map_err(|e| format!("{k}: {e}"))?;
    }
    Ok(())
}

/// The directory holding `scenarios/` etc. when run from a checkout (the workspace root).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default()
}
