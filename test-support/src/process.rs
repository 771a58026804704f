//! Stage binaries as child processes of a test.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use protocol::session::LoopbackEndpoint;

/// The workspace binary `name`: `REACH_BIN_DIR` if set, else next to the running test (tests run from
/// `target/<profile>/deps`, the binaries sit in `target/<profile>`).
pub fn binary(name: &str) -> PathBuf {
    let mut dirs = Vec::new();
    if let Some(d) = std::env::var_os("REACH_BIN_DIR") {
        dirs.push(PathBuf::from(d));
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    for d in exe.ancestors().skip(1).take(2) {
        dirs.push(d.to_path_buf());
    }
    dirs.iter().map(|d| d.join(name)).find(|p| p.is_file()).unwrap_or_else(|| {
        panic!(
            "the binary `{name}` is not in {dirs:?}: the test command builds every workspace binary \
             (`cargo nextest run --workspace`)"
        )
    })
}

/// A child process, killed (and reaped) when dropped.
pub struct Process {
    pub name: String,
    pub child: Child,
    /// The loopback endpoint it listens on (held so no one else takes the port; see [`LoopbackEndpoint`]).
    pub endpoint: Option<LoopbackEndpoint>,
}

impl Process {
    /// Start `binary args…` with `RUST_LOG=warn`, stdin closed.
    pub fn start(binary_name: &str, args: &[&str]) -> Self {
        Self::start_with(binary_name, args, |_| {})
    }

    /// As [`Process::start`], letting `configure` change the command first (environment, working
    /// directory, output).
    pub fn start_with(binary_name: &str, args: &[&str], configure: impl FnOnce(&mut Command)) -> Self {
        let mut cmd = Command::new(binary(binary_name));
        cmd.args(args).env("RUST_LOG", "warn").stdin(Stdio::null());
        configure(&mut cmd);
        let child = cmd.spawn().unwrap_or_else(|e| panic!("start {binary_name}: {e}"));
        Self { name: binary_name.into(), child, endpoint: None }
    }

    /// Start `binary args…` listening on a fresh loopback endpoint (`--listen`, multicast scouting off)
    /// and connecting to `connect`.
    pub fn start_listening(binary_name: &str, args: &[&str], connect: &[&str]) -> Self {
        Self::listening(binary_name, args, connect, |_| {})
    }

    /// [`Process::start_listening`] with `dir` as the working directory (where relative paths such as
    /// `scenarios/default.toml` resolve).
    pub fn start_listening_in(dir: &Path, binary_name: &str, args: &[&str], connect: &[&str]) -> Self {
        Self::listening(binary_name, args, connect, |cmd| {
            cmd.current_dir(dir);
        })
    }

    fn listening(
        binary_name: &str,
        args: &[&str],
        connect: &[&str],
        configure: impl FnOnce(&mut Command),
    ) -> Self {
        let endpoint = LoopbackEndpoint::reserve().expect("a loopback endpoint");
        let mut all: Vec<&str> = args.to_vec();
        all.extend(["--listen", endpoint.as_str(), "--no-multicast-scouting"]);
        for c in connect {
            all.extend(["--connect", c]);
        }
        let mut p = Self::start_with(binary_name, &all, configure);
        p.endpoint = Some(endpoint);
        p
    }

    /// The endpoint it listens on (panics if it was started without one).
    pub fn endpoint(&self) -> String {
        self.endpoint.as_ref().expect("started with start_listening").to_string()
    }

    /// Wait up to `timeout` for the process to exit by itself.
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let deadline = Instant::now() + timeout;
        while Instant::now() < deadline {
            if let Ok(Some(status)) = self.child.try_wait() {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }

    /// Send a signal (`INT`, `TERM`, `STOP`, `CONT`, `KILL`) through `kill`.
    pub fn signal(&self, signal: &str) {
        let ok = Command::new("kill").args([&format!("-{signal}"), &self.child.id().to_string()]).status();
        assert!(matches!(ok, Ok(s) if s.success()), "kill -{signal} {}", self.child.id());
    }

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

/// Stop `process` (SIGSTOP) for `stop`, asking with `ask` all the while (at a client's pace: once the
/// lease closed the link, "no reply" comes at once), then continue it (SIGCONT). Every answer must be the
/// client's own `timeout` or `unavailable` — never zenoh's bare "Timeout", never a reply — within
/// `timeout` + 0.3 s. Returns how many times it asked.
pub async fn ask_while_stopped<T, F, Fut>(
    process: &Process,
    stop: Duration,
    timeout: Duration,
    mut ask: F,
) -> usize
where
    T: std::fmt::Debug,
    F: FnMut() -> Fut,
    Fut: std::future::Future<Output = Result<T, protocol::query::QueryError>>,
{
    use protocol::msg::kind;
    use protocol::query::QueryError;
    process.signal("STOP");
    let stopped = Instant::now();
    let mut asked = 0;
    while stopped.elapsed() < stop {
        let t = Instant::now();
        let r = ask().await;
        let took = t.elapsed();
        let e = r.expect_err("a stopped process answered");
        let reply = e.error_reply();
        assert!(
            matches!(e, QueryError::Timeout { .. } | QueryError::NoReply { .. })
                && (reply.kind == kind::TIMEOUT || reply.kind == kind::UNAVAILABLE),
            "stopped {:?}: {e} ({reply:?})",
            stopped.elapsed()
        );
        assert_ne!(reply.error, "Timeout", "zenoh's bare reply reached the caller");
        assert!(took <= timeout + Duration::from_millis(300), "answered after {took:?} for {timeout:?}: {e}");
        asked += 1;
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    process.signal("CONT");
    asked
}
