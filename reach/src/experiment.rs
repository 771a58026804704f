//! The steps of the paper's experiment, each a conversation with the stages over zenoh: teach a movement
//! (simulated human + teach recorder), learn its torques (the torque learner, as its own process), run a
//! CMP with a controller (executor).

use std::process::{Command, Stdio};
use std::time::Duration;

use executor::api::{RunJob, RunRequest};
use executor::controller::Controller;
use executor::run::RunOptions;
use executor::ExecutorClient;
use protocol::query::get_json;
use protocol::zenoh::Session;
use protocol::Keys;
use serde_json::{json, Value};
use torque_learner::LearnReport;

use crate::stages::binary;

/// Teach `movement` of the scenario file: put the arm at its start, record while the simulated human
/// guides it, stop (the recorder trims, fits and stores the demonstration). Returns the recorder's
/// statistics.
pub async fn teach(
    session: &Session,
    keys: &Keys,
    scenario: &str,
    movement: &str,
    start: &[f64],
) -> Result<Value, String> {
    let reset = json!({"reset": {"q": start}});
    let _: Value =
        get_json(session, &keys.mode(), Some(("reach/ModeRequest", &reset)), Duration::from_secs(10))
            .await
            .map_err(|e| format!("reset the arm to the start of {movement}: {e}"))?;
    let _: Value = get_json(
        session,
        &keys.teach("start"),
        Some(("reach/TeachStart", &json!({"name": movement, "overwrite": true}))),
        Duration::from_secs(30),
    )
    .await
    .map_err(|e| format!("start recording {movement}: {e}"))?;
    let guided: Result<Value, _> = get_json(
        session,
        &keys.human("guide"),
        Some(("reach/GuideRequest", &json!({"scenario": scenario, "movement": movement}))),
        Duration::from_secs(300),
    )
    .await;
    let stats: Value = get_json::<(), _>(session, &keys.teach("stop"), None, Duration::from_secs(120))
        .await
        .map_err(|e| format!("stop recording {movement}: {e}"))?;
    guided.map_err(|e| format!("the simulated human guiding {movement}: {e}"))?;
    Ok(stats)
}

/// Learn `cmp`'s torques at `kappas` with the torque learner as a separate process with the zenoh flags
/// `zenoh` (`World::zenoh_flags`).
pub fn learn(zenoh: &[String], cmp: &str, kappas: &[f64], extra: &[&str]) -> Result<LearnReport, String> {
    let mut cmd = Command::new(binary("torque-learner")?);
    let k = kappas.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(",");
    cmd.args(["learn", "--cmp", cmp, "--kappa", &k]).args(zenoh).args(extra);
    let out = cmd
        .env("RUST_LOG", "warn")
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot start the torque learner: {e}"))?;
    if !out.status.success() {
        return Err(format!(
            "the torque learner failed for {cmp}: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        ));
    }
    serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("the torque learner's report does not parse: {e}"))
}

/// Run `cmp` at κ with `controller` through the executor and wait for the end.
pub async fn run(
    executor: &ExecutorClient,
    cmp: &str,
    kappa: f64,
    controller: Controller,
    options: &RunOptions,
    samples: bool,
) -> Result<RunJob, String> {
    let req = RunRequest { cmp: cmp.into(), kappa, controller, options: options.clone(), record: true };
    executor
        .run(&req, samples, Duration::from_secs(600))
        .await
        .map_err(|e| format!("{cmp} with {} at kappa {kappa}: {e}", controller.as_str()))
}
