//! `host-floor`: what this machine allows a 1 kHz loop between two processes — the plant's real-time
//! schedule answered by a bare loopback echo in a second process (no zenoh), or with `--over zenoh…` by
//! the least a zenoh client can do. Read the real-time figures of reach (`docs/BENCHMARKS.md`) against it.

use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use host_floor::{FloorOptions, FloorTransport};
use protocol::realtime::RealtimeArgs;
use protocol::zenoh::Wait;

#[derive(Parser)]
#[command(
    name = "host-floor",
    version,
    about = "What this machine allows a real-time loop between two processes (a bare loopback echo, or zenoh's)"
)]
struct HostFloorArgs {
    /// How long to measure [s].
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    seconds: f64,
    /// The control period [ms] (the plant's is 1 ms).
    #[arg(long, default_value_t = 1.0, value_name = "MS")]
    period_ms: f64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// What carries the echo: a bare TCP socket (the floor of any loop), or zenoh (its default or its
    /// low-latency transport: what zenoh itself costs, between the TCP floor and reach's loop).
    #[arg(long, value_enum, default_value_t = FloorTransport::Tcp)]
    over: FloorTransport,
    #[command(flatten)]
    realtime: RealtimeArgs,
    /// Internal: be the echo process, connecting to this address.
    #[arg(long, hide = true, value_name = "ADDR")]
    echo: Option<std::net::SocketAddr>,
    /// Internal: be the zenoh echo process, connecting to this endpoint.
    #[arg(long, hide = true, value_name = "ENDPOINT")]
    echo_zenoh: Option<String>,
}

fn positive_ms(name: &str, ms: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        ms.is_finite() && ms > 0.0,
        "--{name} must be a positive number of milliseconds, got {ms}"
    );
    Ok(Duration::from_secs_f64(ms / 1e3))
}

/// The zenoh echo process: answer until the loop's session is gone (or never came).
fn zenoh_echo(endpoint: &str, over: FloorTransport) -> anyhow::Result<()> {
    let session = protocol::zenoh::open(over.zenoh_config(None, &[endpoint.to_string()]))
        .wait()
        .map_err(|e| anyhow::anyhow!("echo session to {endpoint}: {e}"))?;
    let _echo = host_floor::serve_zenoh_echo(&session, over).context("zenoh echo")?;
    let started = std::time::Instant::now();
    let mut seen = false;
    loop {
        std::thread::sleep(Duration::from_millis(200));
        let connected = session.info().peers_zid().wait().next().is_some();
        seen |= connected;
        if (seen && !connected) || (!seen && started.elapsed() > Duration::from_secs(10)) {
            return Ok(());
        }
    }
}

fn host_floor(args: &HostFloorArgs) -> anyhow::Result<()> {
    if let Some(addr) = args.echo {
        return host_floor::echo(addr).context("echo");
    }
    if let Some(endpoint) = &args.echo_zenoh {
        return zenoh_echo(endpoint, args.over);
    }
    let period = positive_ms("period-ms", args.period_ms)?;
    anyhow::ensure!(
        args.seconds.is_finite() && args.seconds > 0.0,
        "--seconds must be a positive number, got {}",
        args.seconds
    );
    let periods = (args.seconds / period.as_secs_f64()).round().max(1.0) as u64;
    let options = FloorOptions { period, periods };
    let exe = std::env::current_exe().context("locate host-floor for the echo process")?;
    let report = if args.over == FloorTransport::Tcp {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").context("bind a loopback port")?;
        let addr = listener.local_addr()?;
        let mut peer = std::process::Command::new(exe)
            .args(["--echo", &addr.to_string()])
            .spawn()
            .context("start the echo process")?;
        let report = host_floor::measure(&listener, &options);
        // The echo ends when the loop's connection closes; kill it if the loop never got one.
        if report.is_err() {
            let _ = peer.kill();
        }
        let _ = peer.wait();
        report
    } else {
        let held = protocol::session::LoopbackEndpoint::reserve()?;
        let session = protocol::zenoh::open(args.over.zenoh_config(Some(held.as_str()), &[]))
            .wait()
            .map_err(|e| anyhow::anyhow!("zenoh session on {held}: {e}"))?;
        let over = clap::ValueEnum::to_possible_value(&args.over).expect("no skipped variants");
        let mut peer = std::process::Command::new(exe)
            .args(["--echo-zenoh", held.as_str(), "--over", over.get_name()])
            .spawn()
            .context("start the echo process")?;
        let report = host_floor::measure_zenoh(&session, &options, args.over);
        let _ = peer.kill();
        let _ = peer.wait();
        report
    };
    let report = report.context("host-floor loop")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{report}");
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let args = HostFloorArgs::parse();
    // Before any other thread exists, so that every thread (and the echo process) inherits it.
    args.realtime.apply();
    host_floor(&args)
}
