//! `executor`: the only process that commands the robot. `executor run` serves
//! `reach/executor/{robot}/{run,status,cancel}` and publishes `tracking` (docs/protocol.md).

use std::path::PathBuf;
use std::time::Duration;

use clap::{Parser, Subcommand};
use executor::node::{self, NodeOptions};
use protocol::realtime::RealtimeArgs;
use protocol::session::ControlLinkArgs;
use protocol::CommonArgs;

#[derive(Parser)]
#[command(
    name = "executor",
    version,
    about = "Runs CMPs on the robot with C_high, C_low or C_low + tau_ff (paper eqs. 9, 14), records them and measures tracking (eq. 20)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve run requests until Ctrl-C.
    Run(RunArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    /// Data directory: run recordings go to <DIR>/runs/*.mcap.
    #[arg(long, env = "REACH_DATA", default_value = "reach-data", value_name = "DIR")]
    data_dir: PathBuf,
    /// How long a run request waits for the robot [s].
    #[arg(long, default_value_t = 5.0, value_name = "S")]
    connect_timeout: f64,
    /// Rate of the live tracking stream [Hz]; 0 turns it off.
    #[arg(long, default_value_t = 100.0, value_name = "HZ")]
    live_rate: f64,
    /// For a robot on the wall clock (a real arm, `plant-sim run --clock realtime`).
    #[command(flatten)]
    realtime: RealtimeArgs,
    #[command(flatten)]
    link: ControlLinkArgs,
}

fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let Command::Run(args) = Cli::parse().command;
    // Before any other thread exists, so that every thread (zenoh's among them) inherits it.
    args.realtime.apply();
    tokio::runtime::Runtime::new()
        .map_err(|e| anyhow::anyhow!("start the tokio runtime: {e}"))?
        .block_on(run(args))
}

async fn run(args: RunArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.connect_timeout.is_finite() && args.connect_timeout > 0.0,
        "--connect-timeout must be a positive number of seconds, got {}",
        args.connect_timeout
    );
    let keys = args.zenoh.keys()?;
    let session = protocol::session::open_control_link(&args.zenoh, args.link).await?;
    let options = NodeOptions {
        data_dir: args.data_dir,
        connect_timeout: Duration::from_secs_f64(args.connect_timeout),
        live_rate_hz: args.live_rate,
        link: args.link,
        ..NodeOptions::default()
    };
    let stop = protocol::cli::stop_signal();
    node::serve(session, keys, options, stop).await
}
