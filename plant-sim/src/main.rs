//! `plant-sim`: the simulated KUKA LWR 4+ as a zenoh node, its simulated human demonstrator, and the
//! model's dynamics over JSON lines.

use std::io::IsTerminal;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};
use plant_sim::dynamics_cli::{self, DynamicsArgs};
use plant_sim::node::{self, NodeOptions};
use plant_sim::plant::Plant;
use plant_sim::PlantArgs;
use protocol::msg::robot::ClockMode;
use protocol::realtime::RealtimeArgs;
use protocol::robot_side::GuardArgs;
use protocol::session::ControlLinkArgs;
use protocol::CommonArgs;

#[derive(Parser)]
#[command(name = "plant-sim", version, about = "The simulated KUKA LWR 4+ robot of reach", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the simulated robot on the robot keys (reach/robot/{robot}/...) until Ctrl-C, or with --fri as
    /// a KUKA controller speaking FRI 1.x to a robot bridge.
    Run(Box<RunArgs>),
    /// Print the plant configuration these flags give as TOML, the format `--config` reads (with --config
    /// FILE: that file's settings, the defaults for what it leaves out), checked as `run` checks it.
    Config(Box<PlantArgs>),
    /// Read JSON lines {q, qd, tau | qdd} on stdin, write forward or inverse dynamics as JSON lines.
    Dynamics(DynamicsArgs),
    /// The simulated human demonstrator: serve reach/sim/{robot}/human/** until Ctrl-C (or `generate` a
    /// scenario library).
    Human(HumanArgs),
}

#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true)]
struct HumanArgs {
    #[command(subcommand)]
    action: Option<HumanAction>,
    #[command(flatten)]
    zenoh: CommonArgs,
    /// Seed of the human's imprecision (tremor, pace, via points) when a request gives none.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Scenario used when a guide request names none.
    #[arg(long, default_value = "scenarios/default.toml", value_name = "FILE.toml")]
    scenario: std::path::PathBuf,
    /// A directory whose .toml scenario files guide requests may name (repeat for more); the --scenario
    /// file's directory is always one. Requests naming any other file are refused unread.
    #[arg(long = "scenario-dir", value_name = "DIR")]
    scenario_dirs: Vec<std::path::PathBuf>,
    /// How long a guide waits for the robot to answer its info query [s].
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    connect_timeout: f64,
}

#[derive(Subcommand)]
enum HumanAction {
    /// Print a scenario of N reaching movements crossing on shared corridors (TOML) on stdout.
    Generate {
        /// Number of movements.
        #[arg(long)]
        movements: usize,
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    #[command(flatten)]
    plant: PlantArgs,
    /// lockstep: integrate one period per command (deterministic); realtime: integrate on the wall clock.
    #[arg(long, value_enum, default_value = "lockstep")]
    clock: Clock,
    /// Real time: hold the arm after this long without a command [ms].
    #[arg(long, default_value_t = 20.0, value_name = "MS")]
    watchdog_ms: f64,
    /// Lockstep: republish the current state this often while waiting for a command [ms].
    #[arg(long, default_value_t = 50.0, value_name = "MS")]
    republish_ms: f64,
    #[command(flatten)]
    guard: GuardArgs,
    #[command(flatten)]
    realtime: RealtimeArgs,
    #[command(flatten)]
    link: ControlLinkArgs,
    #[command(flatten)]
    fri: FriArgs,
}

/// The simulated KUKA controller: serve the plant over FRI 1.x (UDP) to a robot bridge instead of on the
/// robot keys.
#[derive(clap::Args)]
struct FriArgs {
    /// Be a KRC speaking FRI 1.x to the remote PC at this UDP address (the bridge's `--fri-listen`), e.g.
    /// 127.0.0.1:49938. The robot keys are then the bridge's; this process keeps only the simulated
    /// human's `disturbance` key.
    #[arg(long, value_name = "HOST:PORT")]
    fri: Option<std::net::SocketAddr>,
    /// The KRC's own UDP endpoint (with --fri).
    #[arg(long, default_value = "127.0.0.1:0", value_name = "HOST:PORT")]
    fri_bind: std::net::SocketAddr,
    /// Probability that an FRI packet is lost, in each direction (with --fri).
    #[arg(long, default_value_t = 0.0, value_name = "P")]
    fri_loss: f64,
    /// Real time: each FRI packet leaves up to this long after its cycle starts, uniformly (with --fri).
    #[arg(long, default_value_t = 0.0, value_name = "MS")]
    fri_jitter_ms: f64,
    /// Seed of the simulated link's loss and jitter (with --fri).
    #[arg(long, default_value_t = 1)]
    fri_seed: u64,
    /// Stand in for a real KRC (with --fri): do not mark the packets as a simulator's, so that the bridge
    /// treats the arm as real and refuses reset, as it does in the lab.
    #[arg(long)]
    fri_as_real_krc: bool,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Clock {
    Lockstep,
    Realtime,
}

fn positive_ms(name: &str, ms: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        ms.is_finite() && ms > 0.0,
        "--{name} must be a positive number of milliseconds, got {ms}"
    );
    Ok(Duration::from_secs_f64(ms / 1e3))
}

fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let cli = Cli::parse();
    // Real-time scheduling before any other thread exists, so that every thread inherits it.
    if let Command::Run(args) = &cli.command {
        anyhow::ensure!(
            args.realtime.rt_priority.is_none() || matches!(args.clock, Clock::Realtime),
            "--rt-priority needs --clock realtime: in lockstep the plant waits for each command and has no deadline to keep"
        );
        args.realtime.apply();
    }
    tokio::runtime::Runtime::new().context("start the tokio runtime")?.block_on(run(cli))
}

async fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Run(args) => {
            let (model, settings) = args.plant.to_settings()?;
            let plant = Plant::new(model, settings)?;
            let keys = args.zenoh.keys()?;
            let options = NodeOptions {
                clock: match args.clock {
                    Clock::Lockstep => ClockMode::Lockstep,
                    Clock::Realtime => ClockMode::Realtime,
                },
                watchdog_timeout: positive_ms("watchdog-ms", args.watchdog_ms)?,
                republish_interval: positive_ms("republish-ms", args.republish_ms)?,
                instance: keys.robot().to_string(),
                low_latency_link: args.link.low_latency_link,
                guard: args.guard.to_options().map_err(anyhow::Error::msg)?,
            };
            if let Some(remote) = args.fri.fri {
                anyhow::ensure!(
                    args.fri.fri_jitter_ms.is_finite() && args.fri.fri_jitter_ms >= 0.0,
                    "--fri-jitter-ms must be a number of milliseconds ≥ 0, got {}",
                    args.fri.fri_jitter_ms
                );
                let krc = plant_sim::krc::KrcOptions {
                    clock: options.clock,
                    remote,
                    bind: args.fri.fri_bind,
                    republish_interval: options.republish_interval,
                    loss: args.fri.fri_loss,
                    jitter: Duration::from_secs_f64(args.fri.fri_jitter_ms / 1e3),
                    seed: args.fri.fri_seed,
                    instance: options.instance,
                    simulator_mark: !args.fri.fri_as_real_krc,
                };
                krc.check()?;
                let session = protocol::session::open(&args.zenoh).await?;
                let stop = protocol::cli::stop_signal();
                plant_sim::krc::serve(session, keys, plant, krc, stop).await?;
                return Ok(());
            }
            let session = protocol::session::open_control_link(&args.zenoh, args.link).await?;
            let stop = protocol::cli::stop_signal();
            node::serve(session, keys, plant, options, stop).await?;
            Ok(())
        }
        Command::Config(args) => {
            let (model, settings) = args.to_settings()?;
            Plant::new(model, settings.clone())?;
            print!("{}", settings.to_toml());
            Ok(())
        }
        Command::Dynamics(args) => {
            if std::io::stdin().is_terminal() {
                eprintln!("plant-sim dynamics: reading JSON lines on stdin, e.g. {{\"q\":[0,0,0,0,0,0,0],\"qd\":[0,0,0,0,0,0,0],\"qdd\":[0,0,0,0,0,0,0]}}");
            }
            let stdin = std::io::stdin().lock();
            let stdout = std::io::stdout().lock();
            let bad = dynamics_cli::run(&args, stdin, stdout)?;
            if bad > 0 {
                eprintln!("plant-sim dynamics: {bad} input line(s) had errors (see their output lines)");
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Human(args) => match args.action {
            Some(HumanAction::Generate { movements, seed }) => {
                let limits = plant_sim::plant::joint_limits(&robot_model::RobotModel::lwr4plus());
                let scenario = plant_sim::human::scenario::generate(movements, seed, &limits)?;
                print!("{}", scenario.to_toml());
                Ok(())
            }
            None => {
                anyhow::ensure!(
                    args.connect_timeout.is_finite() && args.connect_timeout > 0.0,
                    "--connect-timeout must be a positive number of seconds, got {}",
                    args.connect_timeout
                );
                let keys = args.zenoh.keys()?;
                let session = protocol::session::open(&args.zenoh).await?;
                let options = plant_sim::human::node::HumanOptions {
                    seed: args.seed,
                    scenario: args.scenario,
                    scenario_dirs: args.scenario_dirs,
                    connect_timeout: Duration::from_secs_f64(args.connect_timeout),
                };
                let stop = protocol::cli::stop_signal();
                plant_sim::human::node::serve(session, keys, options, stop).await
            }
        },
    }
}
