//! `planner run`: serves `reach/planner/plan` (docs/protocol.md) until Ctrl-C.

use clap::{Parser, Subcommand};
use protocol::msg::planner::Synthesis;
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
        /// How a path becomes a movement: `demonstration-segments` (each stretch of the path from the
        /// demonstration that passes it, its own samples and learned torques, blended across each switch
        /// node; docs/library.md has the measured errors) or `node-means` (eq. 19 as the paper prints it:
        /// every node's mean state and mean torque). The environment variable reaches a planner that a
        /// launcher starts (`REACH_PLANNER_SYNTHESIS=node-means reach paper`).
        #[arg(long, env = "REACH_PLANNER_SYNTHESIS", default_value = "demonstration-segments", value_parser = Synthesis::parse)]
        synthesis: Synthesis,
        #[command(flatten)]
        zenoh: CommonArgs,
    },
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let Command::Run { synthesis, zenoh } = Cli::parse().command;
    let keys = zenoh.keys()?;
    let session = protocol::session::open(&zenoh).await?;
    let stop = protocol::cli::stop_signal();
    planner::node::serve(session, keys, synthesis, stop).await
}
