//! Shared by the plant's process-level tests: start the `plant-sim` binary on a loopback endpoint of its
//! own, and a test session connected to it (peer mode, multicast scouting off).

#![allow(dead_code)]

use std::process::{Child, Command, Stdio};
use std::time::Duration;

use protocol::robot_client::RobotClient;
use protocol::session::{open_loopback, reserve_loopback_endpoint, ControlLinkArgs, LoopbackEndpoint};
use protocol::zenoh::Session;
use protocol::Keys;

/// A running `plant-sim run` process, killed when dropped.
pub struct PlantProcess {
    pub child: Child,
    pub endpoint: String,
    _port: LoopbackEndpoint,
}

impl PlantProcess {
    pub fn start(extra: &[&str]) -> Self {
        let port = reserve_loopback_endpoint();
        let endpoint = port.to_string();
        let child = Command::new(env!("CARGO_BIN_EXE_plant-sim"))
            .args(["run", "--listen", &endpoint, "--no-multicast-scouting"])
            .args(extra)
            .env("RUST_LOG", "warn")
            .stdin(Stdio::null())
            .spawn()
            .expect("start plant-sim");
        Self { child, endpoint, _port: port }
    }
}

impl Drop for PlantProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A test session connected to `endpoint` only.
pub async fn session_to(endpoint: &str) -> Session {
    open_loopback(None, &[endpoint.to_string()]).await.expect("open loopback session")
}

/// A test session connected to `endpoint` only, asking for zenoh's low-latency transport as the executor
/// does with `--low-latency-link`.
pub async fn low_latency_session_to(endpoint: &str) -> Session {
    let mut config = protocol::session::loopback_config(None, &[endpoint.to_string()]);
    ControlLinkArgs { low_latency_link: true }.apply(&mut config).expect("low-latency config");
    protocol::zenoh::open(config).await.expect("open low-latency loopback session")
}

/// Connect a robot client (blocking; call from a blocking thread).
pub fn client(session: &Session) -> RobotClient {
    RobotClient::connect(session, &Keys::default(), Duration::from_secs(20))
        .expect("robot answers its info query")
}
