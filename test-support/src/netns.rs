//! Network namespaces for tests of stages on separate networks: each [`Netns`] is a namespace of its own
//! joined to this process's namespace by a veth pair (a /30 of 198.18.0.0/15, the range RFC 2544 keeps
//! for network tests, so no real route is shadowed), with packet loss on its end of the link by an
//! nftables rule. Real packets are dropped in the kernel; TCP retransmits them as on a lossy network.
//!
//! Needs root (CAP_NET_ADMIN and CAP_SYS_ADMIN for `ip netns`), `ip` (iproute2) and `nft` (nftables).
//! Everything a [`Netns`] made is removed when it is dropped, also when the test panics (the veth pair
//! goes with its namespace).

use std::net::Ipv4Addr;
use std::path::Path;
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicU32, Ordering};

/// Namespaces this process made so far: with its pid, what keeps names and addresses apart between
/// tests running at once (each nextest test is a process of its own; `cargo test` runs threads).
static MADE: AtomicU32 = AtomicU32::new(0);

/// Why this machine cannot run namespace tests, if it cannot: names what is missing.
pub fn unavailable() -> Option<String> {
    let uid = effective_uid();
    if uid != Some(0) {
        let uid = uid.map_or("unknown".into(), |u| u.to_string());
        return Some(format!(
            "network namespace tests need root (CAP_NET_ADMIN, CAP_SYS_ADMIN): running as uid {uid}"
        ));
    }
    for (tool, package) in [("ip", "iproute2"), ("nft", "nftables")] {
        let found = Command::new(tool).arg("-V").stdout(Stdio::null()).stderr(Stdio::null()).status();
        if !matches!(found, Ok(s) if s.success()) {
            return Some(format!(
                "network namespace tests need `{tool}` (Debian: apt-get install {package})"
            ));
        }
    }
    None
}

/// The effective uid of this process (`/proc/self/status`, line `Uid: real effective saved fs`).
fn effective_uid() -> Option<u32> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("Uid:"))?;
    line.split_whitespace().nth(2)?.parse().ok()
}

/// Run `program args…`, panicking with its stderr if it fails (a namespace test cannot go on without it).
fn run(program: &str, args: &[&str], stdin: Option<&str>) -> String {
    let mut cmd = Command::new(program);
    cmd.args(args).stdout(Stdio::piped()).stderr(Stdio::piped());
    cmd.stdin(if stdin.is_some() { Stdio::piped() } else { Stdio::null() });
    let mut child = cmd.spawn().unwrap_or_else(|e| panic!("{program} {args:?}: {e}"));
    if let Some(input) = stdin {
        use std::io::Write;
        child.stdin.take().expect("piped").write_all(input.as_bytes()).expect("write to nft");
    }
    let out = child.wait_with_output().unwrap_or_else(|e| panic!("{program} {args:?}: {e}"));
    assert!(
        out.status.success(),
        "{program} {} failed ({}): {}",
        args.join(" "),
        out.status,
        String::from_utf8_lossy(&out.stderr).trim()
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A network namespace with one veth link to this process's namespace.
pub struct Netns {
    name: String,
    /// The link's end in the namespace.
    inner_if: String,
    /// This namespace's address on the link, and the namespace's.
    host: Ipv4Addr,
    inner: Ipv4Addr,
}

impl Netns {
    /// Make the namespace `reach-<pid>-<role>` with its loopback up and a veth link to this namespace.
    /// Panics naming what is missing if the machine cannot ([`unavailable`]).
    pub fn new(role: &str) -> Self {
        if let Some(why) = unavailable() {
            panic!("{why}");
        }
        let pid = std::process::id();
        let k = MADE.fetch_add(1, Ordering::Relaxed);
        let name = format!("reach-{pid}-{role}");
        // Interface names have at most 15 bytes: pids below 2^22 have at most 7 digits.
        let (host_if, inner_if) = (format!("rf{pid}h{k}"), format!("rf{pid}n{k}"));
        // The /30 of this link within 198.18.0.0/15 (2^15 of them).
        let slot = (pid.wrapping_mul(8).wrapping_add(k)) % (1 << 15);
        let base = u32::from(Ipv4Addr::new(198, 18, 0, 0)) + slot * 4;
        let (host, inner) = (Ipv4Addr::from(base + 1), Ipv4Addr::from(base + 2));
        run("ip", &["netns", "add", &name], None);
        // From here on, Drop removes the namespace and the link with it.
        let ns = Self { name, inner_if, host, inner };
        run("ip", &["link", "add", &host_if, "type", "veth", "peer", "name", &ns.inner_if], None);
        run("ip", &["link", "set", &ns.inner_if, "netns", &ns.name], None);
        run("ip", &["addr", "add", &format!("{host}/30"), "dev", &host_if], None);
        run("ip", &["link", "set", &host_if, "up"], None);
        ns.exec_ok(&["ip", "addr", "add", &format!("{inner}/30"), "dev", &ns.inner_if]);
        ns.exec_ok(&["ip", "link", "set", &ns.inner_if, "up"]);
        ns.exec_ok(&["ip", "link", "set", "lo", "up"]);
        ns.set_loss_per_mille(0);
        ns
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    /// This process's address on the link (where the namespace reaches it).
    pub fn host_addr(&self) -> Ipv4Addr {
        self.host
    }

    /// The namespace's address on the link.
    pub fn inner_addr(&self) -> Ipv4Addr {
        self.inner
    }

    /// `program args…` to be run inside the namespace (`ip netns exec`, which execs the program: the
    /// child's pid is the program's).
    pub fn command(&self, program: &Path, args: &[&str]) -> Command {
        let mut cmd = Command::new("ip");
        cmd.args(["netns", "exec", &self.name]).arg(program).args(args);
        cmd
    }

    fn exec_ok(&self, args: &[&str]) -> String {
        let mut all = vec!["netns", "exec", &self.name];
        all.extend(args);
        run("ip", &all, None)
    }

    /// Drop `per_mille` of the packets that cross the link, in each direction, at random (nftables
    /// `numgen random`, independently per packet); 1000 drops all, 0 none. Replaces the previous rate
    /// in one nft transaction, and resets the counters [`Netns::dropped`] reads.
    pub fn set_loss_per_mille(&self, per_mille: u32) {
        assert!(per_mille <= 1000, "a loss of {per_mille} ‰");
        let matching = match per_mille {
            0 => None,
            1000 => Some(String::new()),
            n => Some(format!("numgen random mod 1000 < {n} ")),
        };
        let rule = |dir: &str| match &matching {
            None => String::new(),
            Some(m) => format!("{dir} \"{}\" {m}counter drop", self.inner_if),
        };
        // `table …` then `delete table …` makes the table exist before it is removed, so the script is
        // the same whether a rate was set before or not; nft applies the whole script atomically.
        let script = format!(
            "table inet reach_faults\ndelete table inet reach_faults\n\
             table inet reach_faults {{\n\
               chain input {{\n type filter hook input priority 0; policy accept;\n {}\n }}\n\
               chain output {{\n type filter hook output priority 0; policy accept;\n {}\n }}\n\
             }}\n",
            rule("iifname"),
            rule("oifname"),
        );
        run("ip", &["netns", "exec", &self.name, "nft", "-f", "-"], Some(&script));
    }

    /// Packets dropped on the link (both directions) since the rate was last set.
    pub fn dropped(&self) -> u64 {
        let listing = self.exec_ok(&["nft", "list", "table", "inet", "reach_faults"]);
        listing
            .split("packets ")
            .skip(1)
            .filter_map(|rest| rest.split_whitespace().next()?.parse::<u64>().ok())
            .sum()
    }
}

impl Drop for Netns {
    fn drop(&mut self) {
        // Deleting the namespace destroys its end of the veth pair, and the kernel the other end.
        let _ = Command::new("ip")
            .args(["netns", "del", &self.name])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status();
    }
}
