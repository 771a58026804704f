//! `planner run`: serves `reach/planner/plan` (docs/protocol.md) until Ctrl-C.

use clap::{Parser, Subcommand};
use protocol::CommonArgs;

#[derive(Parser)]
#[command(
    name = "planner",
    version,
    about = "Synthesizes new compliant movements by search over the motion database (paper section III-B)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve reach/planner/plan until Ctrl-C.
    Run {
        #[command(flatten)]
        zenoh: CommonArgs,
    },
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let Command::Run { zenoh } = Cli::parse().command;
    let keys = zenoh.keys()?;
    let session = protocol::session::open(&zenoh).await?;
    let stop = protocol::cli::stop_signal();
    planner::node::serve(session, keys, stop).await
}
