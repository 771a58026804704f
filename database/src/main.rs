//! `database`: the durable library of reach and its hierarchical motion database, served over zenoh on
//! `reach/db/**` (see docs/protocol.md).

use std::path::PathBuf;
use std::time::Duration;

use clap::Parser;
use database::node::{self, NodeOptions};
use protocol::CommonArgs;

#[derive(Parser)]
#[command(
    name = "database",
    version,
    about = "The durable library and motion database of reach, on reach/db/**"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Serve the library and the motion database on reach/db/** until Ctrl-C.
    Run(RunArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    /// Data directory: holds reach.sqlite3 (created if absent) and recordings/.
    #[arg(long, env = "REACH_DATA", default_value = "reach-data", value_name = "DIR")]
    data_dir: PathBuf,
    /// Do not rebuild the motion database when CMPs are added, changed or deleted.
    #[arg(long)]
    no_auto_rebuild: bool,
    /// After a CMP change, wait this long for further changes before rebuilding [ms].
    #[arg(long, default_value_t = 500, value_name = "MS")]
    rebuild_debounce_ms: u64,
    /// Store a run being streamed as aborted ("executor lost") when no chunk of it arrived for this long,
    /// even if its executor's liveliness token is still there (an executor heartbeats every 0.5 s; a lost
    /// token is acted on at once) [s].
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    stream_stall_s: f64,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let Command::Run(cli) = Cli::parse().command;
    let keys = cli.zenoh.keys()?;
    anyhow::ensure!(
        cli.stream_stall_s.is_finite() && (1.0..=3600.0).contains(&cli.stream_stall_s),
        "--stream-stall-s must be within [1, 3600] s, got {}",
        cli.stream_stall_s
    );
    std::fs::create_dir_all(&cli.data_dir)
        .map_err(|e| anyhow::anyhow!("cannot create the data directory {}: {e}", cli.data_dir.display()))?;
    let session = protocol::session::open(&cli.zenoh).await?;
    let options = NodeOptions {
        data_dir: cli.data_dir,
        auto_rebuild: !cli.no_auto_rebuild,
        rebuild_debounce: Duration::from_millis(cli.rebuild_debounce_ms),
        stream_stall: Duration::from_secs_f64(cli.stream_stall_s),
    };
    let stop = protocol::cli::stop_signal();
    node::serve(session, keys, options, stop).await
}
