//! `monitor`: the flags, the session, and [`monitor::node::run`] until Ctrl-C or `--duration`.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::{Args, Parser};
use monitor::{Rates, Sink};
use protocol::cli::{init_tracing, stop_signal, CommonArgs};

/// Shows a reach deployment in Rerun: per joint the desired and actual positions, the commanded,
/// external and feed-forward torques, the tracking error e(t) (eq. 20), and the arm in 3D from the
/// robot's URDF.
///
/// Choose one sink: --spawn (starts the `rerun` viewer on PATH, e.g. from `pip install
/// rerun-sdk==0.36.3`), --connect-viewer [ADDR] (a running viewer), or --save FILE.rrd (open it later
/// with `rerun FILE.rrd`). The monitor waits for the robot's info query to answer, then logs until
/// Ctrl-C or --duration, flushes and closes the sink. Scalars are logged for every state (1 kHz) unless
/// --scalar-every says otherwise; the 3D arm at most --arm-hz per second of robot time. docs/monitor.md
/// lists the entities.
#[derive(Parser, Debug)]
#[command(name = "monitor", version, verbatim_doc_comment)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    #[command(flatten)]
    sink: SinkArgs,
    /// Stop after this many seconds (wall clock); default: until Ctrl-C.
    #[arg(long, value_name = "SECONDS")]
    duration: Option<f64>,
    /// Log the scalar series of every N-th state and command (1 = all, 1 kHz on the simulated LWR).
    #[arg(long, value_name = "N", default_value_t = 1)]
    scalar_every: u64,
    /// Largest rate of the 3D arm's link transforms [Hz of robot time].
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    arm_hz: f64,
}

#[derive(Args, Debug)]
#[group(required = true, multiple = false)]
struct SinkArgs {
    /// Spawn a Rerun viewer (the `rerun` binary on PATH) and stream to it; an already running viewer on
    /// the default port is used instead.
    #[arg(long)]
    spawn: bool,
    /// Stream to a running viewer: HOST:PORT or a rerun+http://HOST:PORT/proxy URL.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = rerun::DEFAULT_CONNECT_URL)]
    connect_viewer: Option<String>,
    /// Write everything to this .rrd file (complete once the monitor stops).
    #[arg(long, value_name = "FILE.rrd")]
    save: Option<PathBuf>,
}

impl SinkArgs {
    fn sink(&self) -> anyhow::Result<Sink> {
        Ok(match (&self.save, &self.connect_viewer) {
            (Some(path), _) => Sink::Save(path.clone()),
            (None, Some(addr)) => Sink::connect(addr)?,
            (None, None) => Sink::Spawn,
        })
    }
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    init_tracing();
    let cli = Cli::parse();
    anyhow::ensure!(cli.scalar_every >= 1, "--scalar-every {} must be at least 1", cli.scalar_every);
    anyhow::ensure!(
        cli.arm_hz.is_finite() && cli.arm_hz > 0.0,
        "--arm-hz {} must be a positive number of Hz",
        cli.arm_hz
    );
    let duration = match cli.duration {
        Some(s) if s.is_finite() && s > 0.0 => Some(Duration::from_secs_f64(s)),
        Some(s) => anyhow::bail!("--duration {s} must be a positive number of seconds"),
        None => None,
    };
    let sink = cli.sink.sink()?;
    let rates = Rates { scalar_every: cli.scalar_every, arm_hz: cli.arm_hz, ..Rates::default() };
    let keys = cli.common.keys()?;
    let session = protocol::session::open(&cli.common).await.context("open the zenoh session")?;
    let stop = async move {
        match duration {
            Some(d) => tokio::select! {
                () = stop_signal() => {},
                () = tokio::time::sleep(d) => tracing::info!("--duration reached: stopping"),
            },
            None => stop_signal().await,
        }
    };
    let report = monitor::node::run(&session, &keys, &sink, rates, stop).await?;
    tracing::info!(
        states = report.states,
        commands = report.commands,
        tracking = report.tracking_samples,
        arm_frames = report.arm_frames,
        skipped = report.skipped,
        "monitor stopped"
    );
    println!("{}", serde_json::to_string(&report)?);
    let _ = session.close().await;
    Ok(())
}
