//! `plant-sim human`: the simulated human as its own process, serving
//! - `reach/sim/{robot}/human/guide` — body [`GuideRequest`]; replies [`GuideReport`] when the movement is
//!   done (seconds: callers set an explicit query timeout, e.g. 60 s);
//! - `reach/sim/{robot}/human/status` — reply [`HumanStatus`].
//!
//! The robot is reached lazily, on the first guide, through a [`RobotClient`]; a robot that went away is
//! reconnected on the next guide.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use protocol::client::RobotClient;
use protocol::msg::ErrorReply;
use protocol::query::{query_body, reply_error, reply_json};
use protocol::session::declare_alive;
use protocol::zenoh::Session;
use protocol::Keys;

use protocol::msg::human::{leaf, schema, GuideRequest, HumanParams, HumanStatus};

use super::guide::{guide, GuideError};
use super::scenario::{Movement, ResolvedHuman, Scenario};

/// How the human process runs.
#[derive(Clone, Debug)]
pub struct HumanOptions {
    pub seed: u64,
    /// The scenario used when a request names none.
    pub scenario: PathBuf,
    /// The only directories a request's `scenario` file may be in (a request names a path, and the
    /// process must not read whatever file it is asked to). The default scenario's directory is always
    /// allowed.
    pub scenario_dirs: Vec<PathBuf>,
    /// How long to wait for the robot's info query on a guide.
    pub connect_timeout: Duration,
}

impl Default for HumanOptions {
    fn default() -> Self {
        Self {
            seed: 1,
            scenario: PathBuf::from("scenarios/default.toml"),
            scenario_dirs: Vec::new(),
            connect_timeout: Duration::from_secs(10),
        }
    }
}

/// The movement and parameters a request asks for.
pub fn resolve_request(
    req: &GuideRequest,
    options: &HumanOptions,
    completed: u64,
) -> Result<(Movement, HumanParams, u64), ErrorReply> {
    let bad = |e: String| ErrorReply::new("bad_request", e);
    let seed = req.seed.unwrap_or(options.seed.wrapping_add(completed));
    if let Some(points) = &req.points {
        let durations = req.durations.clone().ok_or_else(|| {
            bad("an explicit path needs \"durations\" (s, one per segment) with its \"points\"".into())
        })?;
        let m = Movement {
            name: req.movement.clone().unwrap_or_else(|| "custom".into()),
            points: points.clone(),
            durations,
        };
        return Ok((m, req.human.clone().unwrap_or_default(), seed));
    }
    let Some(name) = &req.movement else {
        return Err(bad(
            "give a \"movement\" of a scenario (e.g. {\"movement\": \"reach-a\"}) or an explicit path \
             ({\"points\": [[...], ...], \"durations\": [...]})"
                .into(),
        ));
    };
    let file = match &req.scenario {
        Some(f) => allowed_scenario(f, options).map_err(bad)?,
        None => options.scenario.clone(),
    };
    let scenario = Scenario::load(&file).map_err(|e| bad(e.0))?;
    let m = scenario.movement(name).map_err(|e| bad(e.0))?.clone();
    Ok((m, req.human.clone().unwrap_or(scenario.human), seed))
}

/// `file` if it is a `.toml` file inside one of the allowed scenario directories (symbolic links and `..`
/// resolved first), else why not — without reading it.
fn allowed_scenario(file: &std::path::Path, options: &HumanOptions) -> Result<PathBuf, String> {
    let dirs: Vec<PathBuf> = options
        .scenario_dirs
        .iter()
        .cloned()
        .chain(options.scenario.parent().map(|p| {
            if p.as_os_str().is_empty() {
                ".".into()
            } else {
                p.to_path_buf()
            }
        }))
        .filter_map(|d| std::fs::canonicalize(d).ok())
        .collect();
    let refused = || {
        format!(
            "scenario {}: scenario files are read only from {:?} (plant-sim human --scenario-dir), as .toml files",
            file.display(),
            dirs
        )
    };
    let real = std::fs::canonicalize(file).map_err(|_| refused())?;
    if real.extension().is_some_and(|e| e == "toml") && dirs.iter().any(|d| real.starts_with(d)) {
        Ok(real)
    } else {
        Err(refused())
    }
}

#[derive(Default)]
struct Shared {
    client: Option<RobotClient>,
}

/// Serve the human's keys until `shutdown` resolves.
pub async fn serve(
    session: Session,
    keys: Keys,
    options: HumanOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let status = Arc::new(Mutex::new(HumanStatus::default()));
    let shared = Arc::new(Mutex::new(Shared::default()));
    let guide_q = session
        .declare_queryable(keys.human(leaf::GUIDE))
        .await
        .map_err(|e| anyhow::anyhow!("declare {}: {e}", keys.human(leaf::GUIDE)))?;
    let status_q = session
        .declare_queryable(keys.human(leaf::STATUS))
        .await
        .map_err(|e| anyhow::anyhow!("declare {}: {e}", keys.human(leaf::STATUS)))?;
    let _alive = declare_alive(&session, &keys, "human", keys.robot()).await?;
    tracing::info!("simulated human serving {}", keys.human(leaf::GUIDE));

    let st = status.clone();
    let status_task = tokio::spawn(async move {
        while let Ok(query) = status_q.recv_async().await {
            let s = st.lock().expect("status lock").clone();
            reply_json(&query, schema::STATUS, &s).await;
        }
    });
    let guide_task = tokio::spawn(async move {
        while let Ok(query) = guide_q.recv_async().await {
            let req: GuideRequest = match query_body(&query, "GuideRequest") {
                Ok(r) => r,
                Err(e) => {
                    reply_error(&query, &e).await;
                    continue;
                }
            };
            let completed = status.lock().expect("status lock").completed;
            let (movement, params, seed) = match resolve_request(&req, &options, completed) {
                Ok(r) => r,
                Err(e) => {
                    reply_error(&query, &e).await;
                    continue;
                }
            };
            let busy = {
                let mut s = status.lock().expect("status lock");
                if s.busy {
                    Some(format!("already guiding {:?}; wait for it to finish", s.movement))
                } else {
                    s.busy = true;
                    s.movement = Some(movement.name.clone());
                    None
                }
            };
            if let Some(e) = busy {
                reply_error(&query, &ErrorReply::new("busy", e)).await;
                continue;
            }
            let (session, keys, shared, status, timeout) =
                (session.clone(), keys.clone(), shared.clone(), status.clone(), options.connect_timeout);
            // One guidance at a time, in its own task so that a second request is answered `busy`.
            tokio::spawn(async move {
                let result = tokio::task::spawn_blocking(move || {
                    let mut sh = shared.lock().expect("client lock");
                    if sh.client.is_none() {
                        let c = RobotClient::connect(&session, &keys, timeout).map_err(|e| {
                            ErrorReply::new("unavailable", format!("cannot reach the robot: {e}"))
                        })?;
                        sh.client = Some(c);
                    }
                    let client = sh.client.as_mut().expect("connected");
                    let dof = client.dof();
                    let human =
                        ResolvedHuman::new(&params, dof).map_err(|e| ErrorReply::new("bad_request", e.0))?;
                    tracing::info!("guiding {:?} (seed {seed})", movement.name);
                    let result = guide(client, &movement, &human, seed);
                    // Let go of the robot between guidances: an idle subscription would only queue states.
                    sh.client = None;
                    result.map_err(|e| match e {
                        GuideError::BadRequest(m) => ErrorReply::new("bad_request", m),
                        GuideError::Unavailable(m) => ErrorReply::new("unavailable", m),
                    })
                })
                .await
                .unwrap_or_else(|e| {
                    Err(ErrorReply::new("unavailable", format!("guidance thread failed: {e}")))
                });
                {
                    let mut s = status.lock().expect("status lock");
                    s.busy = false;
                    s.movement = None;
                    if let Ok(r) = &result {
                        s.completed += 1;
                        s.last = Some(r.clone());
                    }
                }
                match result {
                    Ok(r) => {
                        tracing::info!(
                            "guided {:?}: {:.3} s, max tracking error {:.4} rad",
                            r.movement,
                            r.duration,
                            r.max_tracking_error
                        );
                        reply_json(&query, schema::GUIDE_REPORT, &r).await
                    }
                    Err(e) => reply_error(&query, &e).await,
                }
            });
        }
    });
    shutdown.await;
    status_task.abort();
    guide_task.abort();
    Ok(())
}
