//! `plant-sim`: the simulated KUKA LWR 4+ as a zenoh node, plus two tools that check robots and models.

use std::io::IsTerminal;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};
use plant_sim::conformance::{self, ConformanceOptions};
use plant_sim::dynamics_cli::{self, DynamicsArgs};
use plant_sim::host_floor::{FloorOptions, FloorTransport};
use plant_sim::node::{self, NodeOptions};
use plant_sim::plant::Plant;
use plant_sim::PlantArgs;
use protocol::msg::robot::ClockMode;
use protocol::realtime::RealtimeArgs;
use protocol::session::ControlLinkArgs;
use protocol::zenoh::Wait;
use protocol::CommonArgs;

#[derive(Parser)]
#[command(name = "plant-sim", version, about = "The simulated KUKA LWR 4+ robot of reach", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Serve the simulated robot on the robot keys (reach/robot/{robot}/...) until Ctrl-C.
    Run(Box<RunArgs>),
    /// Read JSON lines {q, qd, tau | qdd} on stdin, write forward or inverse dynamics as JSON lines.
    Dynamics(DynamicsArgs),
    /// Exercise any robot on the bus (simulated or real) and report what it honours; exit 1 on a failure.
    Conformance(ConformanceArgs),
    /// The simulated human demonstrator: serve reach/sim/{robot}/human/** until Ctrl-C (or `generate` a
    /// scenario library).
    Human(HumanArgs),
    /// Measure what this machine allows a real-time loop between two processes: the plant's schedule
    /// answered by a bare loopback echo in a second process (no zenoh; `--over zenoh…`: by the least a
    /// zenoh client can do). Read `--clock realtime` figures against it.
    HostFloor(HostFloorArgs),
}

#[derive(clap::Args)]
struct HostFloorArgs {
    /// How long to measure [s].
    #[arg(long, default_value_t = 60.0, value_name = "S")]
    seconds: f64,
    /// The control period [ms] (the plant's is 1 ms).
    #[arg(long, default_value_t = 1.0, value_name = "MS")]
    period_ms: f64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
    /// What carries the echo: a bare TCP socket (the floor of any loop), or zenoh (its default or its
    /// low-latency transport: what zenoh itself costs, between the TCP floor and reach's loop).
    #[arg(long, value_enum, default_value_t = FloorTransport::Tcp)]
    over: FloorTransport,
    #[command(flatten)]
    realtime: RealtimeArgs,
    /// Internal: be the echo process, connecting to this address.
    #[arg(long, hide = true, value_name = "ADDR")]
    echo: Option<std::net::SocketAddr>,
    /// Internal: be the zenoh echo process, connecting to this endpoint.
    #[arg(long, hide = true, value_name = "ENDPOINT")]
    echo_zenoh: Option<String>,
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
    /// How long a guide waits for the robot to answer its info query [s].
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    connect_timeout: f64,
}

#[derive(Subcommand)]
enum HumanAction {
    /// Print a scenario of N reaching movements sharing corridors (TOML) on stdout.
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
    realtime: RealtimeArgs,
    #[command(flatten)]
    link: ControlLinkArgs,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Clock {
    Lockstep,
    Realtime,
}

#[derive(clap::Args)]
struct ConformanceArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    /// How long to wait for the robot to answer its info query [s].
    #[arg(long, default_value_t = 10.0, value_name = "S")]
    timeout: f64,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

fn positive_ms(name: &str, ms: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        ms.is_finite() && ms > 0.0,
        "--{name} must be a positive number of milliseconds, got {ms}"
    );
    Ok(Duration::from_secs_f64(ms / 1e3))
}

/// The zenoh echo process: answer until the loop's session is gone (or never came).
fn zenoh_echo(endpoint: &str, over: FloorTransport) -> anyhow::Result<()> {
    let session = protocol::zenoh::open(over.zenoh_config(None, &[endpoint.to_string()]))
        .wait()
        .map_err(|e| anyhow::anyhow!("echo session to {endpoint}: {e}"))?;
    let _echo = plant_sim::host_floor::serve_zenoh_echo(&session).context("zenoh echo")?;
    let started = std::time::Instant::now();
    let mut seen = false;
    loop {
        std::thread::sleep(Duration::from_millis(200));
        let connected = session.info().peers_zid().wait().next().is_some();
        seen |= connected;
        if (seen && !connected) || (!seen && started.elapsed() > Duration::from_secs(10)) {
            return Ok(());
        }
    }
}

fn host_floor(args: &HostFloorArgs) -> anyhow::Result<()> {
    if let Some(addr) = args.echo {
        return plant_sim::host_floor::echo(addr).context("echo");
    }
    if let Some(endpoint) = &args.echo_zenoh {
        return zenoh_echo(endpoint, args.over);
    }
    let period = positive_ms("period-ms", args.period_ms)?;
    anyhow::ensure!(
        args.seconds.is_finite() && args.seconds > 0.0,
        "--seconds must be a positive number, got {}",
        args.seconds
    );
    let periods = (args.seconds / period.as_secs_f64()).round().max(1.0) as u64;
    let options = FloorOptions { period, periods };
    let exe = std::env::current_exe().context("locate plant-sim for the echo process")?;
    let report = if args.over == FloorTransport::Tcp {
        let listener = std::net::TcpListener::bind("127.0.0.1:0").context("bind a loopback port")?;
        let addr = listener.local_addr()?;
        let mut peer = std::process::Command::new(exe)
            .args(["host-floor", "--echo", &addr.to_string()])
            .spawn()
            .context("start the echo process")?;
        let report = plant_sim::host_floor::measure(&listener, &options);
        // The echo ends when the loop's connection closes; kill it if the loop never got one.
        if report.is_err() {
            let _ = peer.kill();
        }
        let _ = peer.wait();
        report
    } else {
        let held = protocol::session::LoopbackEndpoint::reserve()?;
        let session = protocol::zenoh::open(args.over.zenoh_config(Some(held.as_str()), &[]))
            .wait()
            .map_err(|e| anyhow::anyhow!("zenoh session on {held}: {e}"))?;
        let over = clap::ValueEnum::to_possible_value(&args.over).expect("no skipped variants");
        let mut peer = std::process::Command::new(exe)
            .args(["host-floor", "--echo-zenoh", held.as_str(), "--over", over.get_name()])
            .spawn()
            .context("start the echo process")?;
        let report = plant_sim::host_floor::measure_zenoh(&session, &options, args.over);
        let _ = peer.kill();
        let _ = peer.wait();
        report
    };
    let report = report.context("host-floor loop")?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{report}");
    }
    Ok(())
}

fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let cli = Cli::parse();
    // Real-time scheduling before any other thread exists, so that every thread inherits it.
    match &cli.command {
        Command::Run(args) => {
            anyhow::ensure!(
                args.realtime.rt_priority.is_none() || matches!(args.clock, Clock::Realtime),
                "--rt-priority needs --clock realtime: in lockstep the plant waits for each command and has no deadline to keep"
            );
            args.realtime.apply();
        }
        Command::HostFloor(args) => {
            args.realtime.apply();
        }
        _ => {}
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
            };
            let session = protocol::session::open_control_link(&args.zenoh, args.link).await?;
            let ctrl_c = protocol::cli::ctrl_c();
            node::serve(session, keys, plant, options, ctrl_c).await?;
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
                let model = plant_sim::RobotModel::lwr4plus();
                let scenario = plant_sim::human::scenario::generate(movements, seed, model.limits())?;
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
                    connect_timeout: Duration::from_secs_f64(args.connect_timeout),
                };
                let ctrl_c = protocol::cli::ctrl_c();
                plant_sim::human::node::serve(session, keys, options, ctrl_c).await
            }
        },
        Command::HostFloor(args) => {
            tokio::task::spawn_blocking(move || host_floor(&args)).await.context("host-floor thread")?
        }
        Command::Conformance(args) => {
            let keys = args.zenoh.keys()?;
            let session = protocol::session::open(&args.zenoh).await?;
            let options =
                ConformanceOptions { connect_timeout: Duration::from_secs_f64(args.timeout), start: None };
            let report = tokio::task::spawn_blocking(move || conformance::run(&session, &keys, &options))
                .await
                .context("conformance thread")?
                .map_err(|e| anyhow::anyhow!(e))?;
            if args.json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!("{report}");
            }
            if !report.passed() {
                std::process::exit(1);
            }
            Ok(())
        }
    }
}
