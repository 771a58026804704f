//! `reach`: start every stage of reach as its own process on this machine (`reach up`), run the paper's
//! experiment end to end and write its report (`reach paper`), record the traffic (`reach record`), check
//! a robot against the robot contract (`reach conformance`), or route for stages on several machines
//! (`reach router`).

use std::path::PathBuf;

use clap::{Parser, Subcommand};
use protocol::conformance::{self, ConformanceOptions};
use reach::paper::{run_and_report, summary, PaperOptions, Progress};
use reach::stages::{workspace_root, Launch, Network, Supervised, MAX_RESTARTS, RESTART_WINDOW};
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
    /// Instead of the loopback mesh, make every stage (and this process) a zenoh client of the router at
    /// ENDPOINT (`reach router` or `zenohd`): the stages then reach each other only through it, and
    /// monitors attach to the router. See docs/architecture.md, "More than one machine".
    #[arg(long, value_name = "ENDPOINT", conflicts_with = "listen")]
    router: Option<String>,
    /// Run the robot on the wall clock at 1 kHz instead of lockstep.
    #[arg(long)]
    realtime: bool,
    /// With --realtime: run plant-sim and the executor under SCHED_FIFO at this priority, as a real
    /// robot's control processes run (they warn and run at normal priority where the OS refuses it);
    /// 0: normal priority. See docs/BENCHMARKS.md, "The control loop in real time".
    #[arg(long, default_value_t = 50, value_name = "0-99", value_parser = clap::value_parser!(u8).range(0..=99))]
    rt_priority: u8,
    /// With --realtime: keep zenoh's default transport between the robot and the executor instead of
    /// its low-latency one (`--low-latency-link` of both; docs/BENCHMARKS.md, "The control loop in real
    /// time").
    #[arg(long)]
    default_transport: bool,
    /// Also start the Rerun monitor: `spawn` (a viewer, the `rerun` binary of `pip install
    /// rerun-sdk==0.36.3`), `connect` (a running viewer on this machine) or FILE.rrd. Build it first:
    /// `cargo build --release -p monitor`.
    #[arg(long, value_name = "spawn|connect|FILE.rrd")]
    rerun: Option<String>,
    /// Where each stage's log goes (`<DIR>/<stage>.log`); default: this terminal.
    #[arg(long, value_name = "DIR")]
    log_dir: Option<PathBuf>,
    /// The simulated robot's settings (TOML; `plant-sim config` prints the defaults, docs/plant.md names
    /// each): passed to `plant-sim run --config`.
    #[arg(long, value_name = "FILE.toml")]
    plant: Option<PathBuf>,
    /// The robot: `sim`, plant-sim on the robot keys; `fri`, plant-sim as a KUKA controller speaking FRI
    /// 1.x over UDP to `fri-bridge`, which serves the robot keys as it would for a real LWR 4+
    /// (docs/real-robot.md).
    #[arg(long, value_enum, default_value = "sim")]
    robot: RobotSide,
    /// Turn off authentication and access control (development only): anyone who reaches an endpoint
    /// may then command the robot. Without it every stage authenticates with its own credentials from
    /// <DATA_DIR>/access/ and every session refuses what its neighbour may not send; attach with
    /// <DATA_DIR>/access/observer.json5 (watch) or operator.json5 (start runs). See docs/security.md.
    #[arg(long)]
    insecure: bool,
    #[command(flatten)]
    tls: TlsArgs,
}

/// TLS files of a client of a `tls/` router (`reach up --router tls/…`; docs/security.md).
#[derive(clap::Args, Clone, Debug, Default)]
struct TlsArgs {
    /// The CA certificate (PEM) that signed the router's certificate.
    #[arg(long, value_name = "FILE.pem")]
    tls_ca: Option<PathBuf>,
    /// With a mutual-TLS router: this side's certificate (PEM), signed by the router's CA.
    #[arg(long, value_name = "FILE.pem", requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// With --tls-cert: its private key (PEM).
    #[arg(long, value_name = "FILE.pem", requires = "tls_cert")]
    tls_key: Option<PathBuf>,
}

impl TlsArgs {
    fn client(&self) -> anyhow::Result<Option<protocol::access::TlsFiles>> {
        if self.tls_ca.is_none() && self.tls_cert.is_none() {
            return Ok(None);
        }
        Ok(Some(protocol::access::TlsFiles {
            root_ca: self.tls_ca.as_deref().map(existing).transpose()?,
            connect_certificate: self.tls_cert.as_deref().map(existing).transpose()?,
            connect_private_key: self.tls_key.as_deref().map(existing).transpose()?,
            ..Default::default()
        }))
    }
}

/// `path`, absolute (the stages run in another directory), or an error if it is not a file.
fn existing(path: &std::path::Path) -> anyhow::Result<PathBuf> {
    anyhow::ensure!(path.is_file(), "{}: no such file", path.display());
    Ok(std::fs::canonicalize(path)?)
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
enum RobotSide {
    Sim,
    Fri,
}

#[derive(Subcommand)]
enum Command {
    /// Start every stage (robot simulator, simulated human, database, teach recorder, executor, torque
    /// learner, planner) and keep them running until Ctrl-C or SIGTERM: a stage that exits is logged and
    /// started again on its endpoint (at most 5 times a minute; then it stays down, logged).
    Up(WorldArgs),
    /// The paper's experiment: teach → learn torques at κ = 1, 2, 3 → Table I's upper half → motion
    /// database → plan Task12 and Task21 → execute them at every κ → the whole library (every ordered pair
    /// of demonstrations synthesized and run at every κ beside its two demonstrations, configurations drawn
    /// near it) → report.
    Paper {
        #[command(flatten)]
        world: WorldArgs,
        /// Where the report goes (Table I as CSV and markdown beside the paper's values).
        #[arg(long, default_value = "reach-report", value_name = "DIR")]
        out: PathBuf,
        /// The teaching scenario: every movement is taught and joins the library; its first two are
        /// Task1 and Task2 (default: scenarios/default.toml, six movements).
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// Teach only these movements of the scenario, in this order (the first two are Task1 and Task2),
        /// e.g. `reach-a,reach-b` for the paper's two alone; default: every movement.
        #[arg(long, value_delimiter = ',', value_name = "NAME")]
        movements: Option<Vec<String>>,
        /// Time multipliers κ.
        #[arg(long, value_delimiter = ',', default_value = "1,2,3", value_name = "K")]
        kappa: Vec<f64>,
        /// The torques learned from the one set of C_high runs and fed forward in the C_low + τ_ff rows,
        /// each executed in turn: `commanded` (the paper's method) and `low-gain-compensated` (ours: that
        /// plus C_low's damping along the motion, docs/feedforward.md). The store keeps the last one's.
        #[arg(
            long,
            value_enum,
            value_delimiter = ',',
            default_value = "low-gain-compensated,commanded",
            value_name = "METHOD"
        )]
        feedforward: Vec<protocol::msg::learner::Target>,
        /// How many start/goal configurations drawn near the library are planned and run at κ = 1
        /// (`configurations.csv`; 0: none).
        #[arg(long, default_value_t = reach::paper::DEFAULT_CONFIGURATIONS, value_name = "N")]
        configurations: usize,
        /// Seeds the draw of those configurations.
        #[arg(long, default_value_t = 1, value_name = "SEED")]
        seed: u64,
    },
    /// Record every publication under reach/** into one MCAP file (schemas on every channel) until Ctrl-C
    /// or --duration; attach with --connect (default tcp/127.0.0.1:7447, where `reach up` listens), and
    /// to a deployment with access control with `--zenoh-config <DATA_DIR>/access/observer.json5`. Exits 1
    /// if it reaches no router or peer within 5 s (without --listen).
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
    /// Exercise any robot on the bus (the simulator or a real robot's bridge) through the robot keys and
    /// report what it honours; exit 1 on a failure. It commands the robot while it runs: nothing else may.
    Conformance {
        #[command(flatten)]
        zenoh: protocol::CommonArgs,
        /// How long to wait for the robot to answer its info query [s].
        #[arg(long, default_value_t = 10.0, value_name = "S")]
        timeout: f64,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// A zenoh router for stages on several machines (what `zenohd` does, without its plugins): listens
    /// on --listen (default tcp/127.0.0.1:7447; tcp/0.0.0.0:7447 for other machines) until Ctrl-C. Start
    /// each stage with `--mode client --connect tcp/<this host>:7447`, or `reach up --router …`.
    Router {
        #[command(flatten)]
        zenoh: protocol::CommonArgs,
        /// Whose credentials it checks: <DIR>/access/ (created if absent; copy it to every machine that
        /// runs stages, with `reach up --data-dir`). See docs/security.md.
        #[arg(long, env = "REACH_DATA", default_value = "reach-data", value_name = "DIR")]
        data_dir: PathBuf,
        /// Accept anyone and enforce nothing (development only).
        #[arg(long)]
        insecure: bool,
        /// The router's TLS certificate (PEM) for `tls/` endpoints in --listen.
        #[arg(long, value_name = "FILE.pem", requires = "tls_key")]
        tls_cert: Option<PathBuf>,
        /// Its private key (PEM).
        #[arg(long, value_name = "FILE.pem", requires = "tls_cert")]
        tls_key: Option<PathBuf>,
        /// Mutual TLS: accept only clients whose certificate this CA (PEM) signed.
        #[arg(long, value_name = "FILE.pem", requires = "tls_cert")]
        tls_client_ca: Option<PathBuf>,
    },
}

/// The experiment's progress on the terminal: a bar over its steps with the elapsed time when stderr is a
/// terminal, one line per step otherwise (logs, CI).
struct ProgressLine(Option<indicatif::ProgressBar>);

impl ProgressLine {
    fn new() -> Self {
        use std::io::IsTerminal;
        if !std::io::stderr().is_terminal() {
            return Self(None);
        }
        let bar = indicatif::ProgressBar::new(1);
        let style =
            indicatif::ProgressStyle::with_template("{elapsed_precise:.dim} [{bar:30}] {pos:>2}/{len} {msg}")
                .expect("a valid template")
                .progress_chars("=> ");
        bar.set_style(style);
        bar.enable_steady_tick(std::time::Duration::from_millis(200));
        Self(Some(bar))
    }

    fn step(&self, p: &Progress) {
        match &self.0 {
            Some(bar) => {
                bar.set_length(p.steps as u64);
                bar.set_position(p.step.saturating_sub(1) as u64);
                bar.set_message(p.what.clone());
            }
            None => eprintln!("[{:>2}/{}] {}", p.step, p.steps, p.what),
        }
    }

    fn finish(&self, elapsed: std::time::Duration) {
        if let Some(bar) = &self.0 {
            bar.set_position(bar.length().unwrap_or(0));
            bar.finish_with_message(format!("done in {:.0} s", elapsed.as_secs_f64()));
        }
    }
}

/// Start every stage; the simulated human may also read the scenario files of `scenario_dir`.
async fn start(args: &WorldArgs, scenario_dir: Option<&std::path::Path>) -> anyhow::Result<World> {
    let mut plant_args = vec![];
    let mut executor_args = vec![];
    // Behind FRI the robot on the control link is the bridge; plant-sim (the KRC) keeps its cycle.
    let mut bridge_args = vec![];
    if args.realtime {
        plant_args.extend(["--clock".to_string(), "realtime".to_string()]);
        if args.rt_priority > 0 {
            let priority = ["--rt-priority".to_string(), args.rt_priority.to_string()];
            plant_args.extend(priority.clone());
            bridge_args.extend(priority.clone());
            executor_args.extend(priority);
        }
        if !args.default_transport {
            match args.robot {
                RobotSide::Sim => plant_args.push("--low-latency-link".to_string()),
                RobotSide::Fri => bridge_args.push("--low-latency-link".to_string()),
            }
            executor_args.push("--low-latency-link".to_string());
        }
    }
    if let Some(p) = &args.plant {
        anyhow::ensure!(p.is_file(), "--plant {}: no such file", p.display());
        let p = std::fs::canonicalize(p)?;
        let p =
            p.to_str().ok_or_else(|| anyhow::anyhow!("--plant {}: the path is not UTF-8", p.display()))?;
        plant_args.extend(["--config".to_string(), p.to_string()]);
    }
    if let Some(d) = &args.log_dir {
        std::fs::create_dir_all(d)?;
    }
    let network = args.router.clone().map(Network::Router).unwrap_or_default();
    let monitor = args.rerun.as_deref().map(|r| match r {
        "spawn" => vec!["--spawn".to_string()],
        "connect" => vec!["--connect-viewer".to_string()],
        file => vec!["--save".to_string(), file.to_string()],
    });
    let tls = args.tls.client()?;
    anyhow::ensure!(
        tls.is_none() || args.router.as_deref().is_some_and(|r| r.starts_with("tls/")),
        "--tls-ca / --tls-cert are for a router on a tls/ endpoint (--router tls/HOST:PORT)"
    );
    let mut options = WorldOptions {
        data_dir: args.data_dir.clone(),
        plant_args,
        executor_args,
        fri_bridge: (args.robot == RobotSide::Fri).then_some(bridge_args),
        listen: args.router.is_none().then(|| args.listen.clone()),
        monitor,
        launch: Launch { log_dir: args.log_dir.clone(), network, ..Launch::default() },
        secure: !args.insecure,
        tls,
        ..WorldOptions::default()
    };

    if let Some(d) = scenario_dir {
        options.scenario_dirs.push(if d.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            d.to_path_buf()
        });
    }
    World::start(&options).await.map_err(|e| anyhow::anyhow!("starting the stages: {e}"))
}

#[tokio::main]
async fn main() -> anyhow::Result<()> {
    protocol::cli::init_tracing();
    match Cli::parse().command {
        Command::Up(args) => {
            let world = start(&args, None).await?;
            let attach = args.router.as_ref().unwrap_or(&args.listen);
            eprintln!("every stage is up; attach on {attach} (Ctrl-C or SIGTERM stops them)");
            for s in world.stages() {
                eprintln!("  {:<15} {}", s.name, s.endpoint);
            }
            match (&world.observer_config, &world.operator_config) {
                (Some(observer), Some(operator)) => eprintln!(
                    "access control on: watch with --zenoh-config {} (reach record, monitor, Python), start runs with {}",
                    observer.display(),
                    operator.display()
                ),
                _ => eprintln!("access control OFF (--insecure): anyone who reaches {attach} may command the robot"),
            }
            let mut world = world;
            let stop = protocol::cli::stop_signal();
            tokio::pin!(stop);
            let mut tick = tokio::time::interval(std::time::Duration::from_millis(500));
            loop {
                tokio::select! {
                    _ = &mut stop => break,
                    _ = tick.tick() => {
                        for (name, what) in world.supervise() {
                            match what {
                                Supervised::Restarted { status, count } => eprintln!(
                                    "{name} exited ({status}); started again ({count} of at most {MAX_RESTARTS} restarts per {RESTART_WINDOW:?})"
                                ),
                                Supervised::GaveUp { status, why } => eprintln!(
                                    "{name} exited ({status}) and stays down: {why}; the other stages go on (Ctrl-C stops them)"
                                ),
                            }
                        }
                    }
                }
            }
            world.shutdown();
            Ok(())
        }
        Command::Record { mut zenoh, out, duration } => {
            if zenoh.connect.is_empty() && zenoh.listen.is_empty() && zenoh.zenoh_config.is_none() {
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
            // A recorder attached to nothing records nothing: say so instead of writing an empty file.
            if zenoh.listen.is_empty()
                && !protocol::session::reaches_others(&session, std::time::Duration::from_secs(5)).await
            {
                anyhow::bail!(
                    "nothing answered at {} within 5 s: no deployment there, or one with access control that \
                     refused this session (attach with --zenoh-config <DATA_DIR>/access/observer.json5, which \
                     `reach up` writes)",
                    if zenoh.connect.is_empty() { "the --zenoh-config endpoints".to_string() } else { zenoh.connect.join(", ") }
                );
            }
            let stop = async move {
                match duration {
                    Some(d) => {
                        tokio::select! {
                            _ = tokio::time::sleep(std::time::Duration::from_secs_f64(d)) => {}
                            _ = protocol::cli::stop_signal() => {}
                        }
                    }
                    None => protocol::cli::stop_signal().await,
                }
            };
            eprintln!("recording {} into {}", keys.everything(), out.display());
            let report = reach::record::record(&session, &keys.everything(), &out, stop).await?;
            println!("{}", serde_json::to_string_pretty(&report)?);
            Ok(())
        }
        Command::Conformance { zenoh, timeout, json } => {
            anyhow::ensure!(
                timeout.is_finite() && timeout > 0.0,
                "--timeout must be a positive number of seconds, got {timeout}"
            );
            let keys = zenoh.keys()?;
            let session = protocol::session::open(&zenoh).await?;
            let options = ConformanceOptions {
                connect_timeout: std::time::Duration::from_secs_f64(timeout),
                start: None,
            };
            let report = tokio::task::spawn_blocking(move || conformance::run(&session, &keys, &options))
                .await?
                .map_err(|e| anyhow::anyhow!(e))?;
            if json {
                println!("{}", serde_json::to_string_pretty(&report)?);
            } else {
                println!("{report}");
            }
            if !report.passed() {
                std::process::exit(1);
            }
            Ok(())
        }
        Command::Router { zenoh, data_dir, insecure, tls_cert, tls_key, tls_client_ca } => {
            let access = if insecure {
                None
            } else {
                let credentials = protocol::access::Credentials::load_or_create(&data_dir)?;
                let tls = protocol::access::TlsFiles {
                    listen_certificate: tls_cert.as_deref().map(existing).transpose()?,
                    listen_private_key: tls_key.as_deref().map(existing).transpose()?,
                    mtls: tls_client_ca.is_some(),
                    root_ca: tls_client_ca.as_deref().map(existing).transpose()?,
                    ..Default::default()
                };
                Some((credentials, tls))
            };
            let router = reach::router::open(&zenoh, access.as_ref()).await?;
            let (zid, listen) = (router.session.zid(), router.listen.join(", "));
            eprintln!("zenoh router {zid} listening on {listen} (Ctrl-C stops it)");
            protocol::cli::stop_signal().await;
            router.session.close().await.map_err(|e| anyhow::anyhow!("closing the router: {e}"))?;
            Ok(())
        }
        Command::Paper {
            world: args,
            out,
            scenario,
            movements,
            kappa,
            feedforward,
            configurations,
            seed,
        } => {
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
            anyhow::ensure!(
                (1..feedforward.len()).all(|i| !feedforward[..i].contains(&feedforward[i])),
                "--feedforward names a method twice"
            );
            let world = start(&args, scenario.parent()).await?;
            let t = std::time::Instant::now();
            let options = PaperOptions {
                scenario,
                movements,
                kappas: kappa,
                out: out.clone(),
                feedforward,
                plant_config: args.plant.clone(),
                configurations,
                seed,
            };
            let bar = ProgressLine::new();
            let (result, files) = run_and_report(&world, &options, |p| bar.step(p)).await?;
            bar.finish(t.elapsed());
            println!("{}", summary(&result));
            println!("report in {} ({:.0} s):", files.dir.display(), t.elapsed().as_secs_f64());
            for f in &files.files {
                println!("  {}", f.display());
            }
            println!(
                "  (traffic.mcap: {} messages on {} channels; open it in Foxglove)",
                files.traffic.messages, files.traffic.channels
            );
            world.shutdown();
            Ok(())
        }
    }
}
