//! `fri-bridge`: a KUKA LWR 4+ behind FRI 1.x served on reach's robot keys.

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::{Parser, Subcommand};
use fri::Quality;
use fri_bridge::bridge::{Bridge, BridgeSettings};
use fri_bridge::node::{self, NodeOptions};
use protocol::msg::robot::{ClockMode, DampingReference};
use protocol::realtime::RealtimeArgs;
use protocol::robot_side::GuardArgs;
use protocol::session::ControlLinkArgs;
use protocol::CommonArgs;

#[derive(Parser)]
#[command(
    name = "fri-bridge",
    version,
    about = "A KUKA LWR 4+ (FRI 1.x over UDP) on reach's robot keys",
    long_about = "A KUKA LWR 4+ (FRI 1.x over UDP) on reach's robot keys.\n\n\
        The bridge is FRI's remote PC: it receives the KRC's measured-data packets on --fri-listen, \
        publishes them as reach/robot/{robot}/state, and answers each with a joint-impedance command \
        packet carrying the commanding client's command. It asks the KRL program to enter command mode \
        ($FRI_FRM_INT[1] = 1, strategy 30 in $FRI_FRM_INT[2]) and serves the robot keys once it has; it \
        commands only in FRI's command state at --min-quality or better, and holds otherwise. \
        docs/real-robot.md is the lab guide."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Bridge the KRC to the robot keys until Ctrl-C or SIGTERM.
    Run(Box<RunArgs>),
}

#[derive(clap::Args)]
struct RunArgs {
    #[command(flatten)]
    zenoh: CommonArgs,
    /// UDP endpoint the KRC sends its packets to (the remote PC's FRI port; KUKA's default is 49938).
    #[arg(long, default_value = "0.0.0.0:49938", value_name = "HOST:PORT")]
    fri_listen: SocketAddr,
    /// The KRC's address: only its datagrams are taken (default: the first sender, until the link is lost).
    #[arg(long, value_name = "HOST:PORT")]
    krc: Option<SocketAddr>,
    /// The robot's URDF (joint names, limits; served on the info key). Default: the LWR 4+ reach ships.
    #[arg(long, value_name = "FILE.urdf")]
    urdf: Option<PathBuf>,
    /// lockstep: the KRC waits for each answer (a simulated KRC, `plant-sim run --fri`); realtime: a real
    /// KRC's cycle.
    #[arg(long, value_enum, default_value = "realtime")]
    clock: Clock,
    /// Lowest FRI quality at which the bridge commands (unacceptable, bad, ok, perfect); below it the
    /// bridge holds. Default: the lowest at which FRI allows commanding.
    #[arg(long, default_value = BridgeSettings::MIN_QUALITY.as_str(), value_parser = parse_quality)]
    min_quality: Quality,
    /// Largest stiffness a command may ask for [N·m/rad].
    #[arg(long, default_value_t = BridgeSettings::MAX_STIFFNESS, value_name = "N·m/rad")]
    max_stiffness: f64,
    /// Hold stiffness [N·m/rad] (the C_high of the design, a common KRL axis stiffness).
    #[arg(long, default_value_t = BridgeSettings::HOLD_STIFFNESS, value_name = "N·m/rad")]
    hold_stiffness: f64,
    /// Hold damping, normalised (ζ).
    #[arg(long, default_value_t = BridgeSettings::HOLD_DAMPING, value_name = "ζ")]
    hold_damping: f64,
    /// What the KRC's joint-impedance law damps, as the info key reports it (KUKA does not document it;
    /// docs/plant.md): measured-velocity or setpoint-velocity.
    #[arg(long, value_enum, default_value = "setpoint-velocity")]
    damping_reference: Damping,
    /// Real time: hold after this long without a command from the commanding client [ms].
    #[arg(long, default_value_t = BridgeSettings::WATCHDOG_TIMEOUT * 1e3, value_name = "MS")]
    watchdog_ms: f64,
    /// The KRC's silence after which the link counts as lost and the bridge holds [ms].
    #[arg(long, default_value_t = 200.0, value_name = "MS")]
    krc_timeout_ms: f64,
    /// Real time: how long after the KRC's packet the client's command may arrive; then the bridge answers
    /// with the command in effect [ms]. Keep it below the FRI cycle less the network's round trip.
    #[arg(long, default_value_t = 0.7, value_name = "MS")]
    answer_within_ms: f64,
    /// Lockstep: republish the state this often while waiting for the client [ms].
    #[arg(long, default_value_t = 50.0, value_name = "MS")]
    republish_ms: f64,
    #[command(flatten)]
    guard: GuardArgs,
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

#[derive(Clone, Copy, clap::ValueEnum)]
enum Damping {
    MeasuredVelocity,
    SetpointVelocity,
}

fn parse_quality(s: &str) -> Result<Quality, String> {
    Quality::parse(s).ok_or_else(|| format!("{s:?}: expected unacceptable, bad, ok or perfect"))
}

fn positive_ms(name: &str, ms: f64) -> anyhow::Result<Duration> {
    anyhow::ensure!(
        ms.is_finite() && ms > 0.0 && ms <= 60_000.0,
        "--{name} must be a number of milliseconds in (0, 60000], got {ms}"
    );
    Ok(Duration::from_secs_f64(ms / 1e3))
}

fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    let cli = Cli::parse();
    let Command::Run(args) = &cli.command;
    anyhow::ensure!(
        args.realtime.rt_priority.is_none() || matches!(args.clock, Clock::Realtime),
        "--rt-priority needs --clock realtime"
    );
    args.realtime.apply();
    tokio::runtime::Runtime::new().context("start the tokio runtime")?.block_on(run(cli))
}

async fn run(cli: Cli) -> anyhow::Result<()> {
    let Command::Run(args) = cli.command;
    let model = match &args.urdf {
        Some(path) => robot_model::RobotModel::from_urdf_file(path)
            .with_context(|| format!("read the URDF {}", path.display()))?,
        None => robot_model::RobotModel::lwr4plus(),
    };
    for (name, v, max) in [
        ("max-stiffness", args.max_stiffness, 1e5),
        ("hold-stiffness", args.hold_stiffness, args.max_stiffness),
        ("hold-damping", args.hold_damping, 1.0),
    ] {
        anyhow::ensure!(v.is_finite() && (0.0..=max).contains(&v), "--{name} must be in [0, {max}], got {v}");
    }
    let keys = args.zenoh.keys()?;
    let clock = match args.clock {
        Clock::Lockstep => ClockMode::Lockstep,
        Clock::Realtime => ClockMode::Realtime,
    };
    let settings = BridgeSettings {
        max_stiffness: args.max_stiffness,
        hold_stiffness: args.hold_stiffness,
        hold_damping: args.hold_damping,
        min_quality: args.min_quality,
        damping_reference: match args.damping_reference {
            Damping::MeasuredVelocity => DampingReference::MeasuredVelocity,
            Damping::SetpointVelocity => DampingReference::SetpointVelocity,
        },
        watchdog_timeout: positive_ms("watchdog-ms", args.watchdog_ms)?.as_secs_f64(),
        guard: args.guard.to_options().map_err(anyhow::Error::msg)?,
        ..BridgeSettings::from_model(keys.robot(), &model, clock)
    };
    let bridge = Bridge::new(settings).map_err(anyhow::Error::msg)?;
    let options = NodeOptions {
        listen: args.fri_listen,
        krc: args.krc,
        krc_timeout: positive_ms("krc-timeout-ms", args.krc_timeout_ms)?,
        answer_within: positive_ms("answer-within-ms", args.answer_within_ms)?,
        republish_interval: positive_ms("republish-ms", args.republish_ms)?,
        watchdog_timeout: positive_ms("watchdog-ms", args.watchdog_ms)?,
        instance: keys.robot().to_string(),
        link: args.link,
    };
    let session = protocol::session::open_control_link(&args.zenoh, args.link).await?;
    let stop = protocol::cli::stop_signal();
    node::serve(session, keys, bridge, options, stop).await?;
    Ok(())
}
