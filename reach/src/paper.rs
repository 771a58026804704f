//! `reach paper`: the paper's experiment end to end over the running stages — teach the scenario's first
//! two movements (Task1, Task2), learn their torques at every κ, evaluate them with C_high, C_low and
//! C_low + τ_ff (Table I's upper half), build the motion database, plan Task12 and Task21, execute them
//! with C_low + τ_ff at every κ (the lower half), and check the ratios the issues ask for.

use std::path::PathBuf;
use std::time::Duration;

use protocol::client::{DbClient, ExecutorClient, LearnerClient, PlannerClient};
use protocol::msg::db::{BuildRequest, BuildStatus};
use protocol::msg::executor::{Controller, RunJob, RunOptions, RunSamples};
use protocol::msg::learner::{LearnRequest, Target};
use protocol::msg::planner::{Endpoint, LevelChoice, PlanReply, PlanRequest};
use protocol::msg::robot::RobotInfo;
use protocol::query::get_json;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::experiment::{completed, learn, run, teach};
use crate::figures::{self, JointPath, PaperFigures, PathKind, Series, TaskRuns, TimeAxis};
use crate::record::{record, RecordReport};
use crate::report::Row;
use crate::world::World;

/// What `reach paper` does.
#[derive(Clone, Debug)]
pub struct PaperOptions {
    pub scenario: PathBuf,
    pub kappas: Vec<f64>,
    pub out: PathBuf,
    /// The torque the C_low + τ_ff rows feed forward.
    pub feedforward: Target,
    /// The plant configuration the simulator was started with (`None`: its defaults).
    pub plant_config: Option<PathBuf>,
}

/// One acceptance check of the report.
#[derive(Clone, Debug, Serialize)]
pub struct Check {
    pub what: String,
    pub value: f64,
    pub bound: String,
    pub ok: bool,
}

/// Every period of one run the figures show.
pub struct Trace {
    pub task: String,
    /// A movement the planner synthesized (Task12, Task21), not a demonstrated one.
    pub synthesized: bool,
    pub controller: Controller,
    pub kappa: f64,
    pub samples: RunSamples,
}

/// What the experiment produced.
pub struct PaperResult {
    pub rows: Vec<Row>,
    /// The torque the C_low + τ_ff rows fed forward.
    pub feedforward: Target,
    pub checks: Vec<Check>,
    pub plans: Vec<(String, PlanReply)>,
    /// The runs of Figs. 3-6: the demonstrated movements with every controller at κ = 1, the synthesized
    /// ones with C_low + τ_ff at every κ.
    pub traces: Vec<Trace>,
}

/// Where the experiment is: step `step` of `steps`, doing `what`.
#[derive(Clone, Debug)]
pub struct Progress {
    pub step: usize,
    pub steps: usize,
    pub what: String,
}

/// The statistics of a completed run (an executor that sends none is broken: an error, not a panic).
fn tracking(job: &mut RunJob, task: &str) -> Result<protocol::msg::executor::TrackingSummary> {
    job.tracking.take().ok_or_else(|| {
        Error::failed(format!("{task}: executor job {}", job.job), "completed without tracking statistics")
    })
}

/// Run the experiment on `world`; `progress` is told each step as it starts.
pub async fn run_paper(
    world: &World,
    o: &PaperOptions,
    mut progress: impl FnMut(&Progress),
) -> Result<PaperResult> {
    let scenario = o.scenario.to_str().ok_or_else(|| Error::Scenario {
        path: o.scenario.clone(),
        reason: "the path is not UTF-8".into(),
    })?;
    let movements = crate::scenario::movements(&o.scenario)?;
    if movements.len() < 2 {
        return Err(Error::Scenario {
            path: o.scenario.clone(),
            reason: format!("it has {} movements; the experiment needs two", movements.len()),
        });
    }
    let movements = &movements[..2];
    let tasks = ["Task1", "Task2"];
    let exec = ExecutorClient::new(&world.session, &world.keys);
    let learner = LearnerClient::new(&world.session, &world.keys);
    let planner = PlannerClient::new(&world.session, &world.keys);
    let db = DbClient::new(&world.session, &world.keys);
    let opts = RunOptions::default();
    let steps = 2 * 2 + 2 * (2 + o.kappas.len()) + 1 + 2 * (1 + o.kappas.len());
    let mut step = 0;
    let mut tell = |what: String| {
        step += 1;
        progress(&Progress { step, steps, what });
    };
    let mut traces = Vec::new();
    let mut keep = |task: &str, synthesized, controller, kappa, job: &mut RunJob| {
        if let Some(samples) = job.samples.take() {
            traces.push(Trace { task: task.into(), synthesized, controller, kappa, samples });
        }
    };
    for m in movements {
        tell(format!("teaching {} (simulated human guiding the arm)", m.name));
        teach(&world.session, &world.keys, scenario, &m.name, &m.start).await?;
    }
    for m in movements {
        tell(format!("learning the torques of {} at κ = {:?} (C_high runs)", m.name, o.kappas));
        let mut req = LearnRequest::new(m.name.clone(), o.kappas.clone());
        req.target = o.feedforward;
        req.options.reset_to_start = true;
        learn(&learner, &req).await?;
    }
    let mut rows = Vec::new();
    let mut checks = Vec::new();
    let mut demonstrated_ff = Vec::new();
    for (m, task) in movements.iter().zip(tasks) {
        let mut sums = [0.0; 3];
        for (i, c) in [Controller::High, Controller::Low].into_iter().enumerate() {
            tell(format!("{task} ({}) with {} at κ = 1", m.name, c.as_str()));
            let mut job = completed(run(&exec, &m.name, 1.0, c, &opts, true).await?)?;
            keep(task, false, c, 1.0, &mut job);
            let t = tracking(&mut job, task)?;
            sums[i] = t.sum_mean;
            rows.push(Row::new(task, c, None, 1.0, t));
        }
        for &kappa in &o.kappas {
            tell(format!("{task} ({}) with C_low+tau_ff at κ = {kappa}", m.name));
            let c = Controller::LowWithFeedForward;
            let mut job = completed(run(&exec, &m.name, kappa, c, &opts, kappa == 1.0).await?)?;
            keep(task, false, c, kappa, &mut job);
            let t = tracking(&mut job, task)?;
            if kappa == 1.0 {
                sums[2] = t.sum_mean;
                demonstrated_ff.push(t.sum_mean);
            }
            rows.push(Row::new(task, c, Some(o.feedforward), kappa, t));
        }
        checks.push(Check {
            what: format!("{task}: Σ C_low / Σ C_high"),
            value: sums[1] / sums[0],
            bound: "≥ 20".into(),
            ok: sums[1] >= 20.0 * sums[0],
        });
        checks.push(Check {
            what: format!("{task}: Σ C_low / Σ (C_low + τ_ff) at κ = 1"),
            value: sums[1] / sums[2],
            bound: "≥ 8".into(),
            ok: sums[1] >= 8.0 * sums[2],
        });
    }
    tell("building the motion database".into());
    let build = db
        .build_and_wait(&BuildRequest::default(), Duration::from_secs(600))
        .await
        .map_err(Error::query("building the motion database"))?;
    if build.status != BuildStatus::Ready {
        return Err(Error::failed("building the motion database", build.error.unwrap_or_default()));
    }
    let reference = demonstrated_ff.iter().sum::<f64>() / demonstrated_ff.len().max(1) as f64;
    let mut plans = Vec::new();
    for (task, from, to) in
        [("Task12", &movements[0], &movements[1]), ("Task21", &movements[1], &movements[0])]
    {
        tell(format!("planning {task}: start of {} → end of {}", from.name, to.name));
        let req = PlanRequest {
            from: Endpoint::Start(from.name.clone()),
            to: Endpoint::Final(to.name.clone()),
            kappa: 1.0,
            level: LevelChoice::Auto,
            all_kappas: true,
            name: Some(task.to_lowercase()),
            store: true,
        };
        let reply = planner.plan(&req).await.map_err(Error::query(format!("planning {task}")))?;
        let mut sums = Vec::new();
        for &kappa in &o.kappas {
            tell(format!("{task} with C_low+tau_ff at κ = {kappa}"));
            let c = Controller::LowWithFeedForward;
            let mut job = completed(run(&exec, &task.to_lowercase(), kappa, c, &opts, true).await?)?;
            keep(task, true, c, kappa, &mut job);
            let t = tracking(&mut job, task)?;
            sums.push(t.sum_mean);
            rows.push(Row::new(task, c, Some(o.feedforward), kappa, t));
        }
        let worst = sums.iter().copied().fold(0.0, f64::max);
        let least = sums.iter().copied().fold(f64::INFINITY, f64::min);
        checks.push(Check {
            what: format!("{task}: worst Σ / Σ of the demonstrated movements (C_low + τ_ff, κ = 1)"),
            value: worst / reference,
            bound: "≤ 2.5".into(),
            ok: worst <= 2.5 * reference,
        });
        checks.push(Check {
            what: format!("{task}: largest / smallest Σ over κ"),
            value: worst / least,
            bound: "≤ 1.5".into(),
            ok: worst <= 1.5 * least,
        });
        plans.push((task.to_string(), reply));
    }
    Ok(PaperResult { rows, feedforward: o.feedforward, checks, plans, traces })
}

/// What `reach paper` wrote.
#[derive(Clone, Debug, Serialize)]
pub struct ReportFiles {
    pub dir: PathBuf,
    pub files: Vec<PathBuf>,
    /// The recording of every publication during the experiment.
    pub traffic: RecordReport,
}

/// `reach paper`: the experiment with every `reach/**` publication recorded to `<out>/traffic.mcap`,
/// then the report in `out`: Table I as CSV and markdown beside the paper's values, Figs. 3-6 as PNG.
pub async fn run_and_report(
    world: &World,
    o: &PaperOptions,
    progress: impl FnMut(&Progress),
) -> Result<(PaperResult, ReportFiles)> {
    std::fs::create_dir_all(&o.out).map_err(|source| Error::Io {
        what: "cannot create the report directory",
        path: o.out.clone(),
        source,
    })?;
    let traffic = o.out.join("traffic.mcap");
    let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
    let everything = world.keys.everything();
    let recording = record(&world.session, &everything, &traffic, async {
        let _ = stopped.await;
    });
    let experiment = async {
        let result = run_paper(world, o, progress).await;
        let _ = stop.send(());
        result
    };
    let (recorded, result) = tokio::join!(recording, experiment);
    let result = result?;
    let traffic = recorded?;
    let text = format!("{}\n{}", summary(&result), method_and_departures(&result));
    let mut files = crate::report::write(&o.out, &result.rows, &text).map_err(|source| Error::Io {
        what: "writing the report to",
        path: o.out.clone(),
        source,
    })?;
    files.push(write_plant_config(&o.out, o.plant_config.as_deref())?);
    // The figures draw the robot the experiment ran on: the URDF its info serves.
    let info: RobotInfo =
        get_json::<(), _>(&world.session, &world.keys.info(), None, Duration::from_secs(10))
            .await
            .map_err(Error::query("the robot's info (for the figures' kinematics)"))?;
    let model = robot_model::RobotModel::from_urdf_str(&info.urdf)?;
    files.extend(figures::write_paper_figures(
        &o.out,
        &model,
        &paper_figures(&result.traces, result.feedforward),
    )?);
    files.push(traffic.path.clone());
    Ok((result, ReportFiles { dir: o.out.clone(), files, traffic }))
}

/// `plant.toml` in `out`: the simulator's settings in full, as `plant-sim config` resolves the
/// configuration it was started with (its defaults without one).
fn write_plant_config(out: &std::path::Path, config: Option<&std::path::Path>) -> Result<PathBuf> {
    let what = "the plant configuration (plant-sim config)";
    let mut cmd = std::process::Command::new(crate::stages::binary("plant-sim")?);
    cmd.arg("config");
    if let Some(c) = config {
        cmd.arg("--config").arg(c);
    }
    let run = cmd.output().map_err(|e| Error::failed(what, e.to_string()))?;
    if !run.status.success() {
        return Err(Error::failed(what, String::from_utf8_lossy(&run.stderr).trim().to_string()));
    }
    let path = out.join("plant.toml");
    std::fs::write(&path, &run.stdout).map_err(|source| Error::Io {
        what: "writing the plant configuration to",
        path: path.clone(),
        source,
    })?;
    Ok(path)
}

/// Figs. 3-6 from the experiment's runs: e(t) of Task1 and Task2 with each controller at κ = 1 (Fig. 3),
/// of Task12 and Task21 at every κ (Fig. 6), and the paths in task space (Figs. 4-5): the demonstrated
/// movements as the executor ran them (their DMPs' desired q, C_high at κ = 1) and the synthesized ones
/// (κ = 1). The C_low + τ_ff legends name the torque fed forward (`feedforward`'s label: `commanded` is the
/// paper's).
pub fn paper_figures(traces: &[Trace], feedforward: Target) -> PaperFigures {
    let mut demonstrated: Vec<TaskRuns> = Vec::new();
    let mut synthesized: Vec<TaskRuns> = Vec::new();
    let mut paths = Vec::new();
    for t in traces {
        let (panels, label) = if t.synthesized {
            (&mut synthesized, format!("κ = {}, {} τ_{{ff}}", t.kappa, feedforward.label()))
        } else if t.kappa == 1.0 && t.controller.uses_feedforward() {
            (
                &mut demonstrated,
                format!("{} ({})", figures::controller_label(t.controller), feedforward.label()),
            )
        } else if t.kappa == 1.0 {
            (&mut demonstrated, figures::controller_label(t.controller).to_string())
        } else {
            continue;
        };
        let series = Series::tracking_error(label, &t.samples);
        match panels.iter_mut().find(|p| p.task == t.task) {
            Some(p) => p.runs.push(series),
            None => panels.push(TaskRuns::new(t.task.clone(), vec![series])),
        }
        if t.kappa == 1.0 && (t.synthesized || t.controller == Controller::High) {
            let (kind, what) = if t.synthesized {
                (PathKind::Synthesized, "synthesized")
            } else {
                (PathKind::Demonstrated, "demonstrated")
            };
            paths.push(JointPath::desired(format!("{} ({what})", t.task), kind, &t.samples));
        }
    }
    PaperFigures {
        demonstrated_runs: demonstrated,
        synthesized_runs: synthesized,
        paths,
        time_axis: TimeAxis::Seconds,
    }
}

/// Σ of the means of `task` under `controller` at κ in `rows`.
fn row_sum(rows: &[Row], task: &str, controller: &str, kappa: f64) -> Option<f64> {
    rows.iter()
        .find(|r| r.task == task && r.controller == controller && (r.kappa - kappa).abs() < 1e-9)
        .map(|r| r.tracking.sum_mean)
}

/// The paper's Σ of the means of `task` under `controller` at κ.
fn paper_sum(task: &str, controller: &str, kappa: f64) -> Option<f64> {
    crate::report::paper_value(task, controller, kappa, "mean").map(|(_, s)| s)
}

/// How the rows were made and, in words, where their numbers depart from the paper's and why.
pub fn method_and_departures(result: &PaperResult) -> String {
    let (high, low, ff) = ("C_high", "C_low", "C_low+tau_ff");
    let mut s = String::from("## How the rows were made\n\n");
    s += match result.feedforward {
        Target::Commanded => {
            "- The C_low + τ_ff rows feed forward the torque the C_high runs **commanded**, learned as a \
             torque DMP per κ: **the paper's method** (section II-B, eq. 13).\n"
        }
        Target::LowGainCompensated => {
            "- The C_low + τ_ff rows feed forward the **compensated** torque (the commanded torque plus \
             C_low's damping along the motion, docs/feedforward.md): ours, not the paper's; `reach paper \
             --feedforward commanded` runs the paper's.\n"
        }
    };
    s += "- The robot is plant-sim (its settings in `plant.toml` beside this file, their sources in \
          docs/plant.md). Its unpublished settings were chosen on the **calibration rows** only (C_high and \
          C_low of Task1 and Task2: `plant-calibrate`); every other row is a prediction.\n\n";
    s += "## Where the numbers depart from the paper's\n\n";
    let pair = |task: &str, a: &str, b: &str| -> Option<(f64, f64)> {
        Some((
            row_sum(&result.rows, task, a, 1.0)? / row_sum(&result.rows, task, b, 1.0)?,
            paper_sum(task, a, 1.0)? / paper_sum(task, b, 1.0)?,
        ))
    };
    let mut line = |what: &str, ours: Vec<String>, paper: Vec<String>, why: &str| {
        s += &format!("- {what}: ours {}, the paper's {}. {why}\n", ours.join(" / "), paper.join(" / "));
    };
    let tasks = ["Task1", "Task2"];
    let sums = |c: &str| -> Vec<String> {
        tasks.iter().filter_map(|t| row_sum(&result.rows, t, c, 1.0)).map(|v| format!("{v:.2}")).collect()
    };
    let papers = |c: &str| -> Vec<String> {
        tasks.iter().filter_map(|t| paper_sum(t, c, 1.0)).map(|v| format!("{v}")).collect()
    };
    let ratios = |a: &str, b: &str, paper: bool| -> Vec<String> {
        tasks
            .iter()
            .filter_map(|t| pair(t, a, b))
            .map(|(o, p)| format!("{:.1}", if paper { p } else { o }))
            .collect()
    };
    line(
        "Σ C_high (Task1 / Task2)",
        sums(high),
        papers(high),
        "Calibration rows: the two arms track alike under the stiff controller, movements that are not the \
         paper's (its joint paths are not published) set the per-joint split.",
    );
    line(
        "Σ C_low / Σ C_high",
        ratios(low, high, false),
        ratios(low, high, true),
        "Calibration rows. In the simulated arm every joint's error is of the torque type (friction, \
         inertia: e ≈ Δτ/K, which grows 20² = 400x from C_high to C_low); the paper's joint 1 behaves so \
         (366x), but its joints 2-7 keep under C_high a floor that does not scale with the gain (q4: 1.89 \
         under C_high, 41.9 under C_low, 22x), for which the model has no physical source (docs/plant.md).",
    );
    line(
        "Σ C_low / Σ (C_low + τ_ff) at κ = 1",
        ratios(low, ff, false),
        ratios(low, ff, true),
        "A prediction. The simulated arm repeats itself closely from run to run (friction drifting by 5 %, \
         near-exact sensors), so the learned torque removes nearly all of C_low's error; the real arm's C_low + \
         τ_ff rows are 7-13x its own C_high rows, a run-to-run variation the model does not have.",
    );
    let demo: Vec<f64> = tasks.iter().filter_map(|t| row_sum(&result.rows, t, ff, 1.0)).collect();
    let demo = demo.iter().sum::<f64>() / demo.len().max(1) as f64;
    let paper_demo = tasks.iter().filter_map(|t| paper_sum(t, ff, 1.0)).sum::<f64>() / 2.0;
    let synth = |paper: bool| -> Vec<String> {
        ["Task12", "Task21"]
            .iter()
            .filter_map(|t| {
                if paper {
                    paper_sum(t, ff, 1.0).map(|v| v / paper_demo)
                } else {
                    row_sum(&result.rows, t, ff, 1.0).map(|v| v / demo)
                }
            })
            .map(|v| format!("{v:.2}"))
            .collect()
    };
    line(
        "Synthesized / demonstrated Σ at κ = 1 (Task12 / Task21, C_low + τ_ff)",
        synth(false),
        synth(true),
        "A prediction. The synthesized movement's torque is stitched from the demonstrations' at the switch; \
         beside demonstrations that the simulated arm repeats almost exactly, that stitch is the largest error \
         left.",
    );
    s
}

/// The summary above Table I in the report (and on the terminal).
pub fn summary(result: &PaperResult) -> String {
    let mut s = String::from("| check | value | bound | |\n|---|---|---|---|\n");
    for c in &result.checks {
        s += &format!(
            "| {} | {:.2} | {} | {} |\n",
            c.what,
            c.value,
            c.bound,
            if c.ok { "ok" } else { "**not met**" }
        );
    }
    s += "\n";
    for (task, r) in &result.plans {
        let p = &r.plan;
        s += &format!(
            "- {task}: level {} (tried {:?}), {} nodes, log P = {:.2}, follows {:?}, switches {}, {:.1} s at κ = 1\n",
            p.level,
            p.levels_tried,
            p.path.len(),
            p.log_probability,
            p.demonstrations,
            p.switches.iter().map(|w| format!("{} → {} at node {}", w.from, w.to, w.at)).collect::<Vec<_>>().join(", "),
            p.synthesized.duration_s
        );
    }
    s
}
