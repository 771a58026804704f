//! The stages of reach as separate processes on this machine (the embedded default): the robot
//! (plant-sim, lockstep unless asked), the simulated human, the database, the teach recorder, the
//! executor, the torque learner and the planner. This process's session opens first; each stage connects
//! to it and to those started before it. With [`WorldOptions::secure`] every process authenticates and
//! every session enforces the access policy (`protocol::access`, docs/security.md).

use std::path::{Path, PathBuf};
use std::time::Duration;

use protocol::access::{to_zenoh, Credentials, Identity, TlsFiles};
use protocol::session::{loopback_config, LoopbackEndpoint};
use protocol::zenoh::{Config, Session};
use protocol::Keys;

use crate::error::{Error, Result};
use crate::stages::{wait_all_alive, Access, Launch, Network, Stage, Supervised};

/// The running stages.
pub struct World {
    pub plant: Stage,
    pub database: Stage,
    pub human: Stage,
    pub recorder: Stage,
    pub executor: Stage,
    pub learner: Stage,
    pub planner: Stage,
    /// The FRI bridge, when the robot is the simulated KRC behind it ([`WorldOptions::fri_bridge`]).
    pub bridge: Option<Stage>,
    /// The Rerun monitor, when asked for ([`WorldOptions::monitor`]).
    pub monitor: Option<Stage>,
    pub session: Session,
    pub keys: Keys,
    pub data_dir: PathBuf,
    pub launch: Launch,
    /// The endpoint on loopback where this process listens for the stages (mesh only; held).
    pub launcher_endpoint: Option<LoopbackEndpoint>,
    /// `<data-dir>/access/observer.json5` and `operator.json5` when access control is on: the client
    /// configurations to attach with (docs/security.md).
    pub observer_config: Option<PathBuf>,
    pub operator_config: Option<PathBuf>,
}

/// What to start.
#[derive(Clone, Debug)]
pub struct WorldOptions {
    pub data_dir: PathBuf,
    /// Extra flags of `plant-sim run` (e.g. `--clock realtime`).
    pub plant_args: Vec<String>,
    /// Extra flags of `executor run` (e.g. `--rt-priority 50`).
    pub executor_args: Vec<String>,
    /// The robot as a real LWR 4+ would be: plant-sim as the KUKA controller (`plant-sim run --fri`)
    /// behind `fri-bridge run` with these extra flags (its clock follows the plant's). `None`: plant-sim
    /// serves the robot keys itself.
    pub fri_bridge: Option<Vec<String>>,
    /// Seed of the simulated human.
    pub human_seed: u64,
    /// Directories whose scenario files the simulated human may read (`plant-sim human --scenario-dir`).
    pub scenario_dirs: Vec<PathBuf>,
    /// Also listen on this endpoint in this process (so that clients can attach), e.g. tcp/127.0.0.1:7447.
    /// Mesh only: behind a router, clients attach to the router.
    pub listen: Option<String>,
    /// Start the monitor (zenoh → Rerun) with these sink flags, e.g. `["--spawn"]` or
    /// `["--save", "run.rrd"]` (docs/monitor.md).
    pub monitor: Option<Vec<String>>,
    pub launch: Launch,
    /// Authenticate every process and enforce the access policy in every session (docs/security.md),
    /// with the credentials of `<data-dir>/access/` (created on first use). `reach up` and `reach paper`
    /// turn it on unless `--insecure`.
    pub secure: bool,
    /// Behind a TLS router (`tls/` endpoint): the CA and optional client certificate of every client.
    pub tls: Option<TlsFiles>,
}

impl Default for WorldOptions {
    fn default() -> Self {
        Self {
            data_dir: PathBuf::from("reach-data"),
            plant_args: vec![],
            executor_args: vec![],
            fri_bridge: None,
            human_seed: 7,
            scenario_dirs: vec![crate::stages::workspace_root().join("scenarios")],
            listen: None,
            monitor: None,
            launch: Launch::default(),
            secure: false,
            tls: None,
        }
    }
}

impl World {
    pub async fn start(o: &WorldOptions) -> Result<Self> {
        if let (Some(listen), Network::Router(router)) = (&o.listen, &o.launch.network) {
            return Err(Error::Usage(format!(
                "cannot listen on {listen} behind the router {router}: every process is its client (attach to the router instead)"
            )));
        }
        std::fs::create_dir_all(&o.data_dir).map_err(|source| Error::Io {
            what: "cannot create the data directory",
            path: o.data_dir.clone(),
            source,
        })?;
        let keys = Keys::default();
        let mut launch = o.launch.clone();
        if o.secure {
            let credentials = Credentials::load_or_create(&o.data_dir)
                .map_err(|e| Error::Zenoh { what: "the access credentials".into(), reason: e.to_string() })?;
            launch.access = Some(Access { credentials, keys: keys.clone(), tls: o.tls.clone() });
        }
        let config_error = |e: protocol::ProtocolError| Error::Zenoh {
            what: "this process's configuration".into(),
            reason: e.to_string(),
        };
        // This process opens first and the stages connect to it, so that it accepts every link it has
        // and knows each neighbour by the name it authenticated with. Behind a router, a missing router is
        // one clear error before any stage starts (zenoh clients fail at once without it).
        let (session, launcher_endpoint, attach) = match &launch.network {
            Network::Router(router) => {
                let config = || match &launch.access {
                    Some(a) => to_zenoh(&a.credentials.client_config(
                        Identity::Launcher,
                        std::slice::from_ref(router),
                        a.tls.as_ref(),
                    ))
                    .map_err(config_error),
                    None => protocol::session::zenoh_config(&launch.network.zenoh_args(&[], None))
                        .map_err(config_error),
                };
                (connect_router(router, config).await?, None, router.clone())
            }
            Network::Mesh => {
                let held = LoopbackEndpoint::reserve().map_err(|e| Error::Zenoh {
                    what: "a loopback endpoint for this process".into(),
                    reason: e.to_string(),
                })?;
                let mut config = match &launch.access {
                    Some(a) => to_zenoh(&a.credentials.mesh_config(&keys, Identity::Launcher))
                        .map_err(config_error)?,
                    None => loopback_config(None, &[]),
                };
                let listen: Vec<String> =
                    std::iter::once(held.to_string()).chain(o.listen.iter().cloned()).collect();
                config
                    .insert_json5(
                        "listen/endpoints",
                        &serde_json::to_string(&listen).expect("strings serialise"),
                    )
                    .map_err(|e| Error::Zenoh {
                        what: "this process's listen endpoints".into(),
                        reason: e.to_string(),
                    })?;
                let session = protocol::zenoh::open(config).await.map_err(|e| Error::Zenoh {
                    what: format!("this process's session on {}", listen.join(", ")),
                    reason: e.to_string(),
                })?;
                // People attach where this process listens for them; on an ephemeral port (`:0`, whose
                // number zenoh does not report) or without one, where the stages reach it.
                let attach = match &o.listen {
                    Some(l) if !l.ends_with(":0") => l.clone(),
                    _ => held.to_string(),
                };
                (session, Some(held), attach)
            }
        };
        let (observer_config, operator_config) = match &launch.access {
            Some(a) => {
                let write = |who: Identity| {
                    let c = a.credentials.client_config(who, std::slice::from_ref(&attach), a.tls.as_ref());
                    a.credentials.write_config(who.user(), &c).map_err(config_error)
                };
                (Some(write(Identity::Observer)?), Some(write(Identity::Operator)?))
            }
            None => (None, None),
        };
        let data = absolute(&o.data_dir);
        let data = data
            .to_str()
            .ok_or_else(|| Error::Usage(format!("the data directory {} is not UTF-8", data.display())))?
            .to_string();
        let l = &launch;
        let launcher: Vec<String> = launcher_endpoint.iter().map(|e| e.to_string()).collect();
        let mut plant_args = vec!["run".to_string()];
        plant_args.extend(o.plant_args.iter().cloned());
        let fri_endpoint = match &o.fri_bridge {
            Some(_) => {
                let port = std::net::UdpSocket::bind("127.0.0.1:0")
                    .and_then(|s| s.local_addr())
                    .map_err(|e| Error::Zenoh { what: "a UDP port for FRI".into(), reason: e.to_string() })?
                    .port();
                let endpoint = format!("127.0.0.1:{port}");
                plant_args.extend(["--fri".to_string(), endpoint.clone()]);
                Some(endpoint)
            }
            None => None,
        };
        let plant_args: Vec<&str> = plant_args.iter().map(String::as_str).collect();
        let plant = l.start("plant-sim", "plant-sim", &plant_args, &launcher)?;
        let bridge = match (&o.fri_bridge, &fri_endpoint) {
            (Some(extra), Some(endpoint)) => {
                let realtime = o.plant_args.windows(2).any(|w| w[0] == "--clock" && w[1] == "realtime");
                let mut args = vec!["run", "--fri-listen", endpoint];
                args.extend(["--clock", if realtime { "realtime" } else { "lockstep" }]);
                args.extend(extra.iter().map(String::as_str));
                let to: Vec<String> = launcher.iter().cloned().chain([plant.endpoint.clone()]).collect();
                Some(l.start("fri-bridge", "fri-bridge", &args, &to)?)
            }
            _ => None,
        };
        // The robot's endpoints: the plant's, and the bridge's when the robot keys are the bridge's.
        let mut robot: Vec<String> = launcher.iter().cloned().chain([plant.endpoint.clone()]).collect();
        robot.extend(bridge.iter().map(|b| b.endpoint.clone()));
        let with_robot = |others: &[&Stage]| -> Vec<String> {
            robot.iter().cloned().chain(others.iter().map(|s| s.endpoint.clone())).collect()
        };
        let database = l.start("database", "database", &["run", "--data-dir", &data], &with_robot(&[]))?;
        let seed = o.human_seed.to_string();
        let mut human_args = vec!["human".to_string(), "--seed".into(), seed];
        for d in &o.scenario_dirs {
            let d = absolute(d);
            let d = d.to_str().ok_or_else(|| {
                Error::Usage(format!("the scenario directory {} is not UTF-8", d.display()))
            })?;
            human_args.extend(["--scenario-dir".to_string(), d.to_string()]);
        }
        let human_args: Vec<&str> = human_args.iter().map(String::as_str).collect();
        let human = l.start("human", "plant-sim", &human_args, &with_robot(&[&database]))?;
        let recorder = l.start(
            "teach-recorder",
            "teach-recorder",
            &["run", "--data-dir", &data],
            &with_robot(&[&database, &human]),
        )?;
        let mut executor_args = vec!["run", "--data-dir", &data];
        executor_args.extend(o.executor_args.iter().map(String::as_str));
        let executor =
            l.start("executor", "executor", &executor_args, &with_robot(&[&database, &recorder]))?;
        let learner =
            l.start("torque-learner", "torque-learner", &["run"], &with_robot(&[&database, &executor]))?;
        let planner =
            l.start("planner", "planner", &["run"], &with_robot(&[&database, &executor, &learner]))?;
        let all = with_robot(&[&database, &human, &recorder, &executor, &learner, &planner]);
        let bridged = bridge.is_some().then_some(("fri-bridge", "lwr"));
        let alive: Vec<String> = [
            ("plant-sim", "lwr"),
            ("human", "lwr"),
            ("teach-recorder", "lwr"),
            ("executor", "lwr"),
            ("torque-learner", "lwr"),
            ("planner", "main"),
        ]
        .iter()
        .chain(bridged.iter())
        .map(|(c, i)| keys.alive(c, i))
        .collect();
        wait_all_alive(&session, &alive, Duration::from_secs(60)).await?;
        let monitor = match &o.monitor {
            Some(sink) => {
                let sink: Vec<&str> = sink.iter().map(String::as_str).collect();
                let m = l.start("monitor", "monitor", &sink, &all)?;
                wait_all_alive(&session, &[keys.alive("monitor", "lwr")], Duration::from_secs(30)).await?;
                Some(m)
            }
            None => None,
        };
        let db = protocol::client::DbClient::new(&session, &keys);
        let deadline = tokio::time::Instant::now() + Duration::from_secs(60);
        while db.demonstrations().await.is_err() {
            if tokio::time::Instant::now() > deadline {
                return Err(Error::NotAlive {
                    stage: "database".into(),
                    reason: "no answer within 60 s".into(),
                });
            }
            tokio::time::sleep(Duration::from_millis(100)).await;
        }
        Ok(Self {
            plant,
            database,
            human,
            recorder,
            executor,
            learner,
            planner,
            bridge,
            monitor,
            session,
            keys,
            data_dir: o.data_dir.clone(),
            launch,
            launcher_endpoint,
            observer_config,
            operator_config,
        })
    }

    /// Endpoints of every stage (the router's, repeated, behind a router).
    pub fn endpoints(&self) -> Vec<String> {
        self.stages().iter().map(|s| s.endpoint.clone()).collect()
    }

    /// Every stage process (the bridge, when there is one, after the plant).
    pub fn stages(&self) -> Vec<&Stage> {
        let mut all = vec![&self.plant];
        all.extend(self.bridge.iter());
        all.extend([
            &self.database,
            &self.human,
            &self.recorder,
            &self.executor,
            &self.learner,
            &self.planner,
        ]);
        all
    }

    /// Restart every stage (and the monitor) that has exited since the last call, as
    /// [`Stage::supervise`] does; what happened, per stage. `reach up` calls it twice a second.
    pub fn supervise(&mut self) -> Vec<(String, Supervised)> {
        let mut all: Vec<&mut Stage> = vec![&mut self.plant];
        all.extend(self.bridge.iter_mut());
        all.extend([
            &mut self.database,
            &mut self.human,
            &mut self.recorder,
            &mut self.executor,
            &mut self.learner,
            &mut self.planner,
        ]);
        all.extend(self.monitor.iter_mut());
        all.into_iter().filter_map(|s| Some((s.name.clone(), s.supervise()?))).collect()
    }

    /// Stop every stage; the monitor first, as Ctrl-C would (so its .rrd file is complete).
    pub fn shutdown(mut self) {
        if let Some(m) = &mut self.monitor {
            m.interrupt(Duration::from_secs(20));
        }
    }
}

/// A client session of the router, retried for 10 s (a router started a moment ago may not listen yet).
async fn connect_router(router: &str, config: impl Fn() -> Result<Config>) -> Result<Session> {
    let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
    loop {
        match protocol::zenoh::open(config()?).await {
            Ok(s) => return Ok(s),
            Err(e) if tokio::time::Instant::now() > deadline => {
                return Err(Error::Zenoh {
                    what: format!("no zenoh router answers at {router} (for 10 s)"),
                    reason: e.to_string(),
                })
            }
            Err(_) => tokio::time::sleep(Duration::from_millis(100)).await,
        }
    }
}

fn absolute(p: &Path) -> PathBuf {
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().map(|d| d.join(p)).unwrap_or_else(|_| p.to_path_buf())
    }
}
