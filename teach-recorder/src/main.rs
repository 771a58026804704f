//! `teach-recorder`: record kinesthetic demonstrations (`run`) or import recordings of a real robot
//! (`import`).

use std::path::PathBuf;
use std::time::Duration;

use clap::{Parser, Subcommand};
use protocol::CommonArgs;
use teach_recorder::import::{csv_recording, mcap_recording, DEFAULT_PERIOD};
use teach_recorder::node::{self, RecorderOptions};

#[derive(Parser)]
#[command(name = "teach-recorder", version, about = "Records kinesthetic demonstrations of reach", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve reach/teach/{robot}/{start,stop,status} until Ctrl-C.
    Run(RunArgs),
    /// Import a recording (CSV: time, q1..qn; or MCAP with a JointState-like channel) as a demonstration.
    Import(ImportArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    /// Data directory: recordings go to <DIR>/recordings/<name>.mcap.
    #[arg(long, env = "REACH_DATA", default_value = "reach-data", value_name = "DIR")]
    data_dir: PathBuf,
    /// How long start waits for the robot [s].
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    connect_timeout: f64,
}

#[derive(clap::Args)]
#[command(group(clap::ArgGroup::new("file").required(true).args(["csv", "mcap"])))]
struct ImportArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    #[arg(long, env = "REACH_DATA", default_value = "reach-data", value_name = "DIR")]
    data_dir: PathBuf,
    /// A CSV file: columns time [s], q1..qn [rad]; an optional header line.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// An MCAP file with a sensor_msgs/msg/JointState or reach_msgs/msg/RobotState channel (CDR).
    #[arg(long, value_name = "FILE")]
    mcap: Option<PathBuf>,
    /// The MCAP channel to import (default: the only joint channel).
    #[arg(long)]
    topic: Option<String>,
    /// Name of the demonstration.
    #[arg(long)]
    name: String,
    /// Resampling period [s].
    #[arg(long, default_value_t = DEFAULT_PERIOD, value_name = "S")]
    period: f64,
    /// Replace a demonstration of the same name.
    #[arg(long)]
    overwrite: bool,
    /// Check, fit and write the MCAP recording, but do not store it in the database.
    #[arg(long)]
    dry_run: bool,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    match Cli::parse().command {
        Command::Run(args) => {
            anyhow::ensure!(
                args.connect_timeout.is_finite() && args.connect_timeout > 0.0,
                "--connect-timeout must be a positive number of seconds, got {}",
                args.connect_timeout
            );
            let keys = args.zenoh.keys()?;
            let session = protocol::session::open(&args.zenoh).await?;
            let options = RecorderOptions {
                data_dir: args.data_dir,
                connect_timeout: Duration::from_secs_f64(args.connect_timeout),
                ..RecorderOptions::default()
            };
            let stop = protocol::cli::stop_signal();
            node::serve(session, keys, options, stop).await
        }
        Command::Import(args) => {
            let keys = args.zenoh.keys()?;
            let topic = keys.state();
            let raw = match (&args.csv, &args.mcap) {
                (Some(f), _) => csv_recording(f, args.period, &topic)?,
                (None, Some(f)) => mcap_recording(f, args.topic.as_deref(), args.period, &topic)?,
                (None, None) => unreachable!("clap requires --csv or --mcap"),
            };
            let fin = teach_recorder::finalize(&args.name, &raw, &args.data_dir, args.overwrite)?;
            let mut stats = fin.stats.clone();
            if !args.dry_run {
                let session = protocol::session::open(&args.zenoh).await?;
                let db = protocol::client::DbClient::new(&session, &keys);
                stats = node::store(&db, &fin, args.overwrite).await.map_err(|e| anyhow::anyhow!("{e}"))?;
                stats.stored = true;
            }
            println!("{}", serde_json::to_string_pretty(&stats)?);
            Ok(())
        }
    }
}
