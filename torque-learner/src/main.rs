//! `torque-learner learn --cmp NAME`: learn a CMP's feed-forward torques at κ = 1, 2, 3 (or `--kappa`)
//! through the executor and store the CMP in the database. Prints the learning report as JSON.

use std::time::Duration;

use clap::Parser;
use database::DbClient;
use executor::run::RunOptions;
use executor::ExecutorClient;
use protocol::CommonArgs;
use torque_learner::{learn, LearnRequest, Target};

#[derive(Parser)]
#[command(
    name = "torque-learner",
    version,
    about = "Learns a CMP's feed-forward torques (paper eq. 13) from C_high runs through the executor"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Learn one CMP's torques and store it (needs the executor, the robot and the database running).
    Learn(LearnArgs),
}

#[derive(clap::Args)]
struct LearnArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    /// The CMP (a demonstration's name) whose torques to learn.
    #[arg(long)]
    cmp: String,
    /// Time multipliers κ, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3", value_name = "K")]
    kappa: Vec<f64>,
    /// Learn the literal commanded torque instead of adding C_low's damping torque (see the crate docs).
    #[arg(long)]
    commanded_torque: bool,
    /// C_high stiffness [N·m/rad] for every joint.
    #[arg(long, default_value_t = 1000.0, value_name = "K")]
    high_stiffness: f64,
    /// C_low = C_high / this ratio (the torques are learned for that C_low).
    #[arg(long, default_value_t = 20.0)]
    low_ratio: f64,
    /// Simulation: teleport the arm to the start instead of moving it there.
    #[arg(long)]
    reset_to_start: bool,
    /// Basis functions per torque DMP (default: as many as the kinematic DMP).
    #[arg(long)]
    n_basis: Option<usize>,
    /// Wall-time limit of each run [s].
    #[arg(long, default_value_t = 300.0, value_name = "S")]
    run_limit: f64,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let Command::Learn(args) = Cli::parse().command;
    anyhow::ensure!(
        args.run_limit.is_finite() && args.run_limit > 0.0,
        "--run-limit must be a positive number of seconds, got {}",
        args.run_limit
    );
    let keys = args.zenoh.keys()?;
    let session = protocol::session::open(&args.zenoh).await?;
    let mut options = RunOptions { reset_to_start: args.reset_to_start, ..RunOptions::default() };
    options.gains.high_stiffness = vec![args.high_stiffness];
    options.gains.low_ratio = args.low_ratio;
    let req = LearnRequest {
        cmp: args.cmp,
        kappas: args.kappa,
        target: if args.commanded_torque { Target::Commanded } else { Target::LowGainCompensated },
        options,
        n_basis: args.n_basis,
    };
    let (executor, db) = (ExecutorClient::new(&session, &keys), DbClient::new(&session, &keys));
    let report = learn(&executor, &db, &req, Duration::from_secs_f64(args.run_limit), |k| {
        eprintln!(
            "kappa {}: C_high sum of means {:.3} (1e-5 rad²), torque fit RMSE worst {:.3e} N·m over {} samples",
            k.kappa,
            k.high_sum_mean,
            k.fit.worst_rmse(),
            k.samples
        )
    })
    .await
    .map_err(|e| anyhow::anyhow!("{e}"))?;
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}
