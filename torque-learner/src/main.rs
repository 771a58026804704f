//! `torque-learner`: learns CMPs' feed-forward torques (paper eq. 13) from C_high runs through the
//! executor. `torque-learner run` serves learning jobs on `reach/learner/{robot}/**`; `torque-learner
//! learn --cmp NAME` asks the running service for one and prints its report as JSON.

use std::time::Duration;

use clap::Parser;
use protocol::client::LearnerClient;
use protocol::msg::learner::{LearnRequest, Target};
use protocol::msg::JobStatus;
use protocol::CommonArgs;

#[derive(Parser)]
#[command(
    name = "torque-learner",
    version,
    about = "Learns CMPs' feed-forward torques (paper eq. 13) from C_high runs through the executor"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Subcommand)]
enum Command {
    /// Serve learning jobs on reach/learner/{robot}/** until Ctrl-C (needs the executor, the robot and the
    /// database running).
    Run(RunArgs),
    /// Ask the running learner to learn one CMP's torques and store it; prints the report as JSON.
    Learn(LearnArgs),
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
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
    /// The torque learned from the C_high runs: the commanded torque (the paper's method) or that plus
    /// C_low's damping torque along the motion (docs/feedforward.md).
    #[arg(long, value_enum, default_value = "commanded")]
    target: Target,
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
    /// Wall-time limit of each C_high run [s].
    #[arg(long, default_value_t = 300.0, value_name = "S")]
    run_limit: f64,
    /// Learn from the C_high runs the learner already made of this CMP at these κ with the same options
    /// (it keeps the newest within 256 MiB while it runs) instead of running the robot again: e.g. `--target
    /// low-gain-compensated --reuse-runs` after a default learn gives both torques from one set of runs.
    #[arg(long)]
    reuse_runs: bool,
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    match Cli::parse().command {
        Command::Run(args) => {
            let keys = args.zenoh.keys()?;
            let session = protocol::session::open(&args.zenoh).await?;
            torque_learner::node::serve(session, keys, protocol::cli::stop_signal()).await
        }
        Command::Learn(args) => learn(args).await,
    }
}

async fn learn(args: LearnArgs) -> anyhow::Result<()> {
    let keys = args.zenoh.keys()?;
    let session = protocol::session::open(&args.zenoh).await?;
    let mut req = LearnRequest::new(args.cmp, args.kappa);
    req.target = args.target;
    req.options.reset_to_start = args.reset_to_start;
    req.options.gains.high_stiffness = vec![args.high_stiffness];
    req.options.gains.low_ratio = args.low_ratio;
    req.n_basis = args.n_basis;
    req.run_limit_s = args.run_limit;
    req.reuse_runs = args.reuse_runs;
    // Every κ is a C_high run of at most `run_limit` plus its approach and the fit.
    let limit = Duration::from_secs_f64(args.run_limit * (req.kappas.len() as f64 + 1.0));
    let job = LearnerClient::new(&session, &keys)
        .learn(&req, limit, |j| {
            if let Some(k) = j.learned.last() {
                eprintln!(
                    "kappa {}: C_high sum of means {:.3} (1e-5 rad²), torque fit RMSE worst {:.3e} N·m over {} samples",
                    k.kappa,
                    k.high_sum_mean,
                    k.fit.worst_rmse(),
                    k.samples
                )
            }
        })
        .await
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    match (job.status, job.report) {
        (JobStatus::Completed, Some(report)) => {
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        (status, _) => {
            anyhow::bail!("learning job {} ended {status:?}: {}", job.job, job.error.unwrap_or_default())
        }
    }
}
