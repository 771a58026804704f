//! Process-level test helpers: start the reach binaries (plant-sim, the simulated human, the database, the
//! teach recorder) as separate processes on loopback endpoints of their own, peer mode, multicast off.
//!
//! Binaries of other packages are not in `CARGO_BIN_EXE_*`: they are taken from the same target directory
//! as this test (`cargo nextest run --workspace` builds every workspace binary first).

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use protocol::session::{open_loopback, reserve_loopback_endpoint, wait_alive, LoopbackEndpoint};
use protocol::zenoh::Session;

/// A child process, killed when dropped.
pub struct Process {
    pub child: Child,
    pub endpoint: String,
    _port: LoopbackEndpoint,
}

impl Process {
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Path of a workspace binary next to this test's own target directory.
pub fn binary(name: &str) -> PathBuf {
    if name == "plant-sim" {
        return PathBuf::from(env!("CARGO_BIN_EXE_plant-sim"));
    }
    let exe = std::env::current_exe().expect("test executable path");
    // target/debug/deps/<test> → target/debug/<name>
    let dir = exe.parent().and_then(Path::parent).expect("target directory");
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is missing: build every binary first (cargo build --workspace --bins, or run the tests with \
         cargo nextest run --workspace)",
        path.display()
    );
    path
}

/// Start `binary args...` listening on a fresh endpoint and connecting to `connect`.
pub fn start(name: &str, args: &[&str], connect: &[String]) -> Process {
    let port = reserve_loopback_endpoint();
    let endpoint = port.to_string();
    let mut cmd = Command::new(binary(name));
    cmd.args(args).args(["--listen", &endpoint, "--no-multicast-scouting"]);
    for c in connect {
        cmd.args(["--connect", c]);
    }
    let child = cmd
        .env("RUST_LOG", "warn")
        .current_dir(workspace_root())
        .stdin(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("start {name}: {e}"));
    Process { child, endpoint, _port: port }
}

pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("workspace root").to_path_buf()
}

pub fn default_scenario() -> PathBuf {
    workspace_root().join("scenarios/default.toml")
}

/// The four processes of a teaching session, each connected to those started before it.
pub struct World {
    pub plant: Process,
    pub database: Process,
    pub human: Process,
    pub recorder: Process,
    pub data_dir: tempfile::TempDir,
    pub session: Session,
}

impl World {
    pub async fn start() -> Self {
        let data_dir = tempfile::tempdir().expect("temp dir");
        let data = data_dir.path().to_str().expect("utf-8 path").to_string();
        let plant = start("plant-sim", &["run"], &[]);
        let database = start("database", &["--data-dir", &data], std::slice::from_ref(&plant.endpoint));
        let human = start(
            "plant-sim",
            &["human", "--seed", "7"],
            &[plant.endpoint.clone(), database.endpoint.clone()],
        );
        let recorder = start(
            "teach-recorder",
            &["run", "--data-dir", &data],
            &[plant.endpoint.clone(), database.endpoint.clone(), human.endpoint.clone()],
        );
        let all = [&plant, &database, &human, &recorder].map(|p| p.endpoint.clone());
        let session = open_loopback(None, &all).await.expect("test session");
        for key in ["reach/alive/plant-sim/lwr", "reach/alive/human/lwr", "reach/alive/teach-recorder/lwr"] {
            wait_alive(&session, key, Duration::from_secs(30)).await.unwrap_or_else(|e| panic!("{key}: {e}"));
        }
        // The database answers once its store is open.
        let db = database::DbClient::new(&session, &protocol::Keys::default());
        let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
        while db.demonstrations().await.is_err() {
            assert!(tokio::time::Instant::now() < deadline, "the database did not answer within 30 s");
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        Self { plant, database, human, recorder, data_dir, session }
    }
}
