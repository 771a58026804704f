//! `reach`: start every stage of reach as its own process on this machine (`reach up`), or run the paper's
//! experiment end to end and write its report (`reach paper`).

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use reach::paper::{run_paper, summary, PaperOptions};
use reach::stages::{workspace_root, Launch};
use reach::world::{World, WorldOptions};

#[derive(Parser)]
#[command(
    name = "reach",
    version,
    about = "Compliant reaching movements: learn, synthesize and execute them (every stage a process over zenoh)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args, Clone)]
struct WorldArgs {
    /// Data directory of every stage (database, recordings, runs).
    #[arg(long, env = "REACH_DATA", default_value = "reach-data", value_name = "DIR")]
    data_dir: PathBuf,
    /// This process also listens here, so zenoh clients on this machine (or, with another address, on
    /// others) can attach: monitors, Python scripts, other planners.
    #[arg(long, default_value = "tcp/127.0.0.1:7447", value_name = "ENDPOINT")]
    listen: String,
    /// Run the robot on the wall clock at 1 kHz instead of lockstep.
    #[arg(long)]
    realtime: bool,
    /// Where each stage's log goes (`<DIR>/<stage>.log`); default: this terminal.
    #[arg(long, value_name = "DIR")]
    log_dir: Option<PathBuf>,
}

#[derive(Subcommand)]
enum Command {
    /// Start every stage (robot simulator, simulated human, database, teach recorder, executor, planner) and
    /// keep them running until Ctrl-C.
    Up(WorldArgs),
    /// The paper's experiment: teach → learn torques at κ = 1, 2, 3 → Table I's upper half → motion
    /// database → plan Task12 and Task21 → execute them at every κ → report.
    Paper {
        #[command(flatten)]
        world: WorldArgs,
        /// Where the report goes (Table I as CSV and markdown beside the paper's values).
        #[arg(long, default_value = "reach-data/report", value_name = "DIR")]
        out: PathBuf,
        /// The teaching scenario (its first two movements are Task1 and Task2).
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// Time multipliers κ.
        #[arg(long, value_delimiter = ',', default_value = "1,2,3", value_name = "K")]
        kappa: Vec<f64>,
    },
    /// Record every publication under reach/** into one MCAP file (schemas on every channel) until Ctrl-C
    /// or --duration; attach with --connect (default tcp/127.0.0.1:7447, where `reach up` listens).
    Record {
        #[command(flatten)]
        zenoh: protocol::CommonArgs,
        /// The MCAP file to write.
        #[arg(long, value_name = "FILE.mcap")]
        out: PathBuf,
        /// Stop after this many seconds.
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
    },
}

async fn start(args: &WorldArgs) -> anyhow::Result<World> {
    let mut plant_args = vec![];
    if args.realtime {
        plant_args.extend(["--clock".to_string(), "realtime".to_string()]);
    }
    if let Some(d) = &args.log_dir {
        std::fs::create_dir_all(d)?;
    }
    let options = WorldOptions {
        data_dir: args.data_dir.clone(),
        plant_args,
        listen: Some(args.listen.clone()),
        launch: Launch { log_dir: args.log_dir.clone(), ..Launch::default() },
        ..WorldOptions::default()
    };
    World::start(&options).await.map_err(|e| anyhow::anyhow!("starting the stages: {e}"))
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    match Cli::parse().command {
        Command::Up(args) => {
            let world = start(&args).await?;
            eprintln!("every stage is up; attach on {} (Ctrl-C stops them)", args.listen);
            for s in [
                &world.plant,
                &world.database,
                &world.human,
                &world.recorder,
                &world.executor,
                &world.planner,
            ] {
                eprintln!("  {:<15} {}", s.name, s.endpoint);
            }
            protocol::cli::ctrl_c().await;
            drop(world);
            Ok(())
        }
        Command::Record { mut zenoh, out, duration } => {
            if zenoh.connect.is_empty() && zenoh.listen.is_empty() {
                zenoh.connect.push("tcp/127.0.0.1:7447".into());
            }
            if let Some(d) = duration {
                anyhow::ensure!(
                    d.is_finite() && d > 0.0,
                    "--duration must be a positive number of seconds, got {d}"
                );
            }
            let keys = zenoh.keys()?;
            let session = protocol::session::open(&zenoh).await?;
            let stop = async move {
                match duration {
                    Some(d) => {
                        tokio::select! {
                            _ = tokio::time::sleep(std::time::Duration::from_secs_f64(d)) => {}
                            _ = protocol::cli::ctrl_c() => {}
                        }
                    }
                    None => protocol::cli::ctrl_c().await,
                }
            };
            eprintln!("recording {} into {}", keys.everything(), out.display());
            let report = reach::record::record(&session, &keys.everything(), &out, stop)
                .await
                .map_err(anyhow::Error::msg)?;
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        Command::Paper { world: args, out, scenario, kappa } => {
            let scenario = scenario.unwrap_or_else(|| {
                let local = PathBuf::from("scenarios/default.toml");
                if local.exists() {
                    local
                } else {
                    workspace_root().join("scenarios/default.toml")
                }
            });
            anyhow::ensure!(scenario.exists(), "the scenario {} does not exist", scenario.display());
            anyhow::ensure!(
                !kappa.is_empty() && kappa.contains(&1.0),
                "--kappa must include 1 (Table I's κ)"
            );
            let world = start(&args).await?;
            let t = std::time::Instant::now();
            let options = PaperOptions { scenario, kappas: kappa, out: out.clone() };
            let result =
                run_paper(&world, &options, |s| eprintln!("{s}")).await.map_err(anyhow::Error::msg)?;
            let text = summary(&result);
            reach::report::write(&out, &result.rows, &text)?;
            println!("{text}");
            println!(
                "report: {} and {} ({:.0} s)",
                out.join("table1.md").display(),
                out.join("table1.csv").display(),
                t.elapsed().as_secs_f64()
            );
            Ok(())
        }
    }
}
