//! `reach paper`: the paper's experiment end to end over the running stages — teach every movement of the
//! scenario (its first two are Task1 and Task2), run Task1 and Task2 with C_high and C_low, then for each
//! feed-forward torque (the paper's commanded one and our compensated one, learned from the same C_high
//! runs) learn every movement's torques at every κ, run Task1 and Task2 with C_low + τ_ff (Table I's upper
//! half), build the motion database from the whole library, plan Task12 and Task21 and execute them with
//! C_low + τ_ff at every κ (the lower half), and check the targets. With the last torque, the library part
//! ([`crate::library`]): every other demonstration run at every κ, every ordered pair of demonstrations
//! synthesized and run at every κ, and start/goal configurations drawn near the library.

use std::collections::{BTreeMap, BTreeSet};
use std::path::PathBuf;
use std::time::Duration;

use protocol::client::{DbClient, ExecutorClient, LearnerClient, PlannerClient};
use protocol::msg::db::{BuildRequest, BuildStatus};
use protocol::msg::executor::{Controller, RunJob, RunOptions, RunSamples};
use protocol::msg::kind;
use protocol::msg::learner::{LearnRequest, Target};
use protocol::msg::planner::{Endpoint, LevelChoice, PlanReply, PlanRequest};
use protocol::msg::robot::RobotInfo;
use protocol::query::get_json;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::experiment::{completed, learn, run, teach};
use crate::figures::{self, JointPath, PaperFigures, PathKind, Series, TaskRuns, TimeAxis};
use crate::library::{self, Library, LibraryResult};
use crate::record::{record, RecordReport};
use crate::report::Row;
use crate::world::World;

/// What `reach paper` does.
#[derive(Clone, Debug)]
pub struct PaperOptions {
    pub scenario: PathBuf,
    /// The scenario's movements to teach, in this order (the first two are Task1 and Task2); `None`: all
    /// of them in the file's order.
    pub movements: Option<Vec<String>>,
    pub kappas: Vec<f64>,
    pub out: PathBuf,
    /// The torques learned from the one set of C_high runs and fed forward in the C_low + τ_ff rows, in
    /// the order they are learned and executed (the store keeps the last one's).
    pub feedforward: Vec<Target>,
    /// The plant configuration the simulator was started with (`None`: its defaults).
    pub plant_config: Option<PathBuf>,
    /// How many start/goal configurations drawn near the library are planned and run at κ = 1.
    pub configurations: usize,
    /// Seeds the draw of those configurations.
    pub seed: u64,
}

/// The default of `--configurations`.
pub const DEFAULT_CONFIGURATIONS: usize = 6;

/// The default of `--feedforward`: ours, then the paper's, so that the store ends with the learner's
/// default (the paper's commanded torque).
pub fn default_feedforward() -> Vec<Target> {
    vec![Target::LowGainCompensated, Target::Commanded]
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
    /// The torque fed forward (C_low + τ_ff only).
    pub feedforward: Option<Target>,
    pub kappa: f64,
    pub samples: RunSamples,
}

/// What the experiment produced.
pub struct PaperResult {
    /// Table I's rows in the paper's order (task, controller, then the commanded torque before the
    /// compensated one, κ).
    pub rows: Vec<Row>,
    /// The torques the C_low + τ_ff rows fed forward, in the order they ran.
    pub feedforward: Vec<Target>,
    pub checks: Vec<Check>,
    /// Each method's plans of Task12 and Task21 (the same kinematics: the database is rebuilt from the
    /// same demonstrations with the other torques).
    pub plans: Vec<(String, Target, PlanReply)>,
    /// Task12 or Task21 of a method without a path (the planner's reason): a library whose first two
    /// movements share nothing.
    pub unplanned: Vec<(String, Target, String)>,
    /// The runs of Figs. 3-6: the demonstrated movements with every controller at κ = 1, the synthesized
    /// ones with C_low + τ_ff at every κ.
    pub traces: Vec<Trace>,
    pub repeat: Repeat,
    /// The robot keys were served by `fri-bridge` with plant-sim as the KUKA controller behind it.
    pub behind_fri: bool,
    /// Every pair of the library and the configurations drawn near it, with the last torque.
    pub library: LibraryResult,
}

/// One row of Table I run a second time at the end of the experiment.
#[derive(Clone, Debug)]
pub struct Repeat {
    pub what: String,
    /// Σ of the means of the row and of the repeat [1e-5 rad²].
    pub first: f64,
    pub again: f64,
}

impl Repeat {
    /// How far the two differ: max / min.
    pub fn spread(&self) -> f64 {
        self.first.max(self.again) / self.first.min(self.again)
    }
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

/// The row order of Table I: the paper's tasks and controllers, the paper's method first.
fn row_order(r: &Row) -> (usize, usize, usize, u64) {
    let task = ["Task1", "Task2", "Task12", "Task21"].iter().position(|t| *t == r.task).unwrap_or(4);
    let controller = [Controller::High, Controller::Low, Controller::LowWithFeedForward]
        .iter()
        .position(|c| c.as_str() == r.controller)
        .unwrap_or(3);
    let method = ["none", Target::Commanded.label(), Target::LowGainCompensated.label()]
        .iter()
        .position(|m| *m == r.feedforward)
        .unwrap_or(3);
    (task, controller, method, r.kappa.to_bits())
}

/// Run the experiment on `world`; `progress` is told each step as it starts.
///
/// Teach every movement; run Task1 and Task2 with C_high and C_low at κ = 1; then for each method of
/// `o.feedforward`: learn every movement's torques at every κ (the first method runs the C_high runs, the
/// others learn again from the same runs), run Task1 and Task2 with C_low + τ_ff at every κ, build the
/// motion database, plan Task12 and Task21 and run them with C_low + τ_ff at every κ. The last method's
/// database is the library's: every other demonstration runs at every κ, every other ordered pair is
/// synthesized and run at every κ, and `o.configurations` drawn configurations are planned and run.
pub async fn run_paper(
    world: &World,
    o: &PaperOptions,
    mut progress: impl FnMut(&Progress),
) -> Result<PaperResult> {
    let scenario = o.scenario.to_str().ok_or_else(|| Error::Scenario {
        path: o.scenario.clone(),
        reason: "the path is not UTF-8".into(),
    })?;
    let Some(&last) = o.feedforward.last() else {
        return Err(Error::failed("reach paper", "no feed-forward method to run (give --feedforward)"));
    };
    let all = crate::scenario::select(crate::scenario::movements(&o.scenario)?, o.movements.as_deref())
        .map_err(|reason| Error::Scenario { path: o.scenario.clone(), reason })?;
    if all.len() < 2 {
        return Err(Error::Scenario {
            path: o.scenario.clone(),
            reason: format!("it has {} movements; the experiment needs two", all.len()),
        });
    }
    let movements = &all[..2];
    let tasks = ["Task1", "Task2"];
    let exec = ExecutorClient::new(&world.session, &world.keys);
    let learner = LearnerClient::new(&world.session, &world.keys);
    let planner = PlannerClient::new(&world.session, &world.keys);
    let db = DbClient::new(&world.session, &world.keys);
    let opts = RunOptions::default();
    // The library's runs put the simulated arm at each start instead of approaching it (no approach
    // between pairs): the learner's C_high runs do the same.
    let lib = Library {
        executor: &exec,
        planner: &planner,
        kappas: &o.kappas,
        options: RunOptions { reset_to_start: true, ..RunOptions::default() },
    };
    let (n, nk, nm) = (all.len(), o.kappas.len(), o.feedforward.len());
    let steps =
        n + 2 * 2 + nm * (n + 2 * nk + 1 + 2 * (1 + nk)) + (n - 2) + n * (n - 1) + o.configurations + 1;
    // Grows by the synthesized runs once the pairs are planned (which are found is known only then).
    let steps = std::cell::Cell::new(steps);
    let mut step = 0;
    let mut tell = |what: String| {
        step += 1;
        progress(&Progress { step, steps: steps.get(), what });
    };
    let mut traces = Vec::new();
    let mut keep = |task: &str, synthesized, controller, feedforward, kappa, job: &mut RunJob| {
        if let Some(samples) = job.samples.take() {
            traces.push(Trace { task: task.into(), synthesized, controller, feedforward, kappa, samples });
        }
    };
    for (i, m) in all.iter().enumerate() {
        tell(format!("teaching {} ({} of {n}; simulated human guiding the arm)", m.name, i + 1));
        teach(&world.session, &world.keys, scenario, &m.name, &m.start).await?;
    }
    let mut rows = Vec::new();
    let mut checks = Vec::new();
    let mut plans = Vec::new();
    let mut unplanned = Vec::new();
    let mut high_low = Vec::new();
    for (m, task) in movements.iter().zip(tasks) {
        let mut sums = [0.0; 2];
        for (i, c) in [Controller::High, Controller::Low].into_iter().enumerate() {
            tell(format!("{task} ({}) with {} at κ = 1", m.name, c.as_str()));
            let mut job = completed(run(&exec, &m.name, 1.0, c, &opts, true).await?)?;
            keep(task, false, c, None, 1.0, &mut job);
            let t = tracking(&mut job, task)?;
            sums[i] = t.sum_mean;
            rows.push(Row::new(task, c, None, 1.0, t));
        }
        checks.push(Check {
            what: format!("{task}: Σ C_high (calibration)"),
            value: sums[0],
            bound: "≤ 20".into(),
            ok: sums[0] <= 20.0,
        });
        checks.push(Check {
            what: format!("{task}: Σ C_low / Σ C_high (calibration)"),
            value: sums[1] / sums[0],
            bound: "≥ 40".into(),
            ok: sums[1] >= 40.0 * sums[0],
        });
        high_low.push(sums);
    }
    let c = Controller::LowWithFeedForward;
    // The last method's κ = 1 desired path of every demonstration (the library figure's bands, and where
    // its configurations are drawn).
    let mut demo_paths: BTreeMap<String, JointPath> = BTreeMap::new();
    for (mi, &method) in o.feedforward.iter().enumerate() {
        let label = method.label();
        let library_method = mi + 1 == nm;
        for m in &all {
            tell(if mi == 0 {
                format!("learning the {label} torques of {} at κ = {:?} (C_high runs)", m.name, o.kappas)
            } else {
                format!(
                    "learning the {label} torques of {} at κ = {:?} from the same C_high runs",
                    m.name, o.kappas
                )
            });
            let mut req = LearnRequest::new(m.name.clone(), o.kappas.clone());
            req.target = method;
            req.options.reset_to_start = true;
            req.reuse_runs = mi > 0;
            learn(&learner, &req).await?;
        }
        let mut demonstrated = Vec::new();
        for ((m, task), sums) in movements.iter().zip(tasks).zip(&high_low) {
            for &kappa in &o.kappas {
                tell(format!("{task} ({}) with C_low+tau_ff ({label}) at κ = {kappa}", m.name));
                let mut job = completed(run(&exec, &m.name, kappa, c, &opts, kappa == 1.0).await?)?;
                if library_method && kappa == 1.0 {
                    if let Some(samples) = &job.samples {
                        demo_paths.insert(
                            m.name.clone(),
                            JointPath::desired(&m.name, PathKind::Demonstrated, samples),
                        );
                    }
                }
                keep(task, false, c, Some(method), kappa, &mut job);
                let t = tracking(&mut job, task)?;
                if kappa == 1.0 {
                    demonstrated.push(t.sum_mean);
                    checks.push(Check {
                        what: format!("{task}: Σ C_low / Σ (C_low + τ_ff, {label}) at κ = 1"),
                        value: sums[1] / t.sum_mean,
                        bound: "≥ 5".into(),
                        ok: sums[1] >= 5.0 * t.sum_mean,
                    });
                }
                rows.push(Row::new(task, c, Some(method), kappa, t));
            }
        }
        if library_method {
            for m in &all[2..] {
                tell(format!("{} with C_low+tau_ff ({label}) at κ = 1 (its path, for the library)", m.name));
                let job = completed(run(&exec, &m.name, 1.0, c, &lib.options, true).await?)?;
                if let Some(samples) = &job.samples {
                    demo_paths
                        .insert(m.name.clone(), JointPath::desired(&m.name, PathKind::Demonstrated, samples));
                }
            }
        }
        tell(format!("building the motion database ({label} torques, {n} demonstrations)"));
        let build = db
            .build_and_wait(&BuildRequest::default(), Duration::from_secs(600))
            .await
            .map_err(Error::query("building the motion database"))?;
        if build.status != BuildStatus::Ready {
            return Err(Error::failed("building the motion database", build.error.unwrap_or_default()));
        }
        let reference = demonstrated.iter().sum::<f64>() / demonstrated.len().max(1) as f64;
        for (task, (i, j)) in [("Task12", (0, 1)), ("Task21", (1, 0))] {
            let (from, to) = (&movements[i], &movements[j]);
            tell(format!("planning {task} ({label} torques): start of {} → end of {}", from.name, to.name));
            let req = PlanRequest {
                from: Endpoint::Start(from.name.clone()),
                to: Endpoint::Final(to.name.clone()),
                kappa: 1.0,
                level: LevelChoice::Auto,
                all_kappas: true,
                name: Some(task.to_lowercase()),
                store: true,
            };
            let reply = match planner.plan(&req).await {
                Ok(reply) => reply,
                // A library whose first two movements share nothing: Table I's synthesized rows are
                // missing and say why; the rest of the experiment goes on.
                Err(e) if e.remote().is_some_and(|r| r.kind == kind::NO_PATH) => {
                    let why = e.remote().map(|r| r.error.clone()).unwrap_or_default();
                    checks.push(Check {
                        what: format!("{task}: planned ({label})"),
                        value: f64::NAN,
                        bound: "a path".into(),
                        ok: false,
                    });
                    for &kappa in &o.kappas {
                        tell(format!("{task} with C_low+tau_ff ({label}) at κ = {kappa}: not run (no path)"));
                    }
                    unplanned.push((task.to_string(), method, why));
                    continue;
                }
                Err(e) => return Err(Error::query(format!("planning {task}"))(e)),
            };
            let mut sums = Vec::new();
            for &kappa in &o.kappas {
                tell(format!("{task} with C_low+tau_ff ({label}) at κ = {kappa}"));
                let mut job = completed(run(&exec, &task.to_lowercase(), kappa, c, &opts, true).await?)?;
                keep(task, true, c, Some(method), kappa, &mut job);
                let t = tracking(&mut job, task)?;
                sums.push(t.sum_mean);
                rows.push(Row::new(task, c, Some(method), kappa, t));
            }
            let worst = sums.iter().copied().fold(0.0, f64::max);
            let least = sums.iter().copied().fold(f64::INFINITY, f64::min);
            checks.push(Check {
                what: format!(
                    "{task}: worst Σ / Σ of the demonstrated movements (C_low + τ_ff, {label}, κ = 1)"
                ),
                value: worst / reference,
                bound: "≤ 2.5".into(),
                ok: worst <= 2.5 * reference,
            });
            checks.push(Check {
                what: format!("{task}: largest / smallest Σ over κ ({label})"),
                value: worst / least,
                bound: "≤ 1.5".into(),
                ok: worst <= 1.5 * least,
            });
            plans.push((task.to_string(), method, reply));
        }
    }
    // The library: every ordered pair with the last method's database, each run beside its
    // demonstrations, every demonstration synthesized from its own nodes, then the configurations drawn
    // near it.
    let mut library = LibraryResult {
        method: last.label().into(),
        demonstrations: all.iter().map(|m| m.name.clone()).collect(),
        kappas: o.kappas.clone(),
        demonstrated_paths: all.iter().filter_map(|m| demo_paths.remove(&m.name)).collect(),
        ..LibraryResult::default()
    };
    let mut pair_plans = Vec::with_capacity(n * (n - 1));
    for i in 0..n {
        for j in (0..n).filter(|&j| j != i) {
            let (from, to) = (&all[i].name, &all[j].name);
            tell(format!("planning {from} → {to} (pair {} of {})", pair_plans.len() + 1, n * (n - 1)));
            pair_plans.push((i, j, lib.plan_pair(from, to).await?));
        }
    }
    // Drawn on the library figure: Table I's two pairs, then the first found pair from each further
    // demonstration, at most `DRAWN_SYNTHESIZED`.
    let mut labels: BTreeMap<usize, String> = BTreeMap::new();
    for (task, (i, j)) in [("Task12", (0, 1)), ("Task21", (1, 0))] {
        if let Some(k) = pair_plans.iter().position(|p| (p.0, p.1) == (i, j) && p.2.plan.is_ok()) {
            labels.insert(k, format!("{} → {} ({task})", all[i].name, all[j].name));
        }
    }
    let mut drawn_from: BTreeSet<usize> = [0, 1].into();
    for (k, (i, j, p)) in pair_plans.iter().enumerate() {
        if labels.len() < library::DRAWN_SYNTHESIZED && p.plan.is_ok() && drawn_from.insert(*i) {
            labels.insert(k, format!("{} → {}", all[*i].name, all[*j].name));
        }
    }
    let pair_plans: Vec<library::PairPlan> = pair_plans.into_iter().map(|(_, _, p)| p).collect();
    let found = pair_plans.iter().filter(|p| p.plan.is_ok()).count();
    steps.set(steps.get() + found * nk);
    let beside = |r: &library::BesideRun, k: usize, of: usize| {
        format!(
            "running {} at κ = {} (synthesized run {k} of {of}), beside {} before and {} after",
            r.cmp, r.kappa, r.before, r.after
        )
    };
    let (pairs, paths) =
        lib.run_pairs(&pair_plans, |k| labels.get(&k).cloned(), |r, k, of| tell(beside(r, k, of))).await?;
    library.pairs = pairs;
    library.synthesized_paths = paths;
    let mut own = Vec::with_capacity(n);
    for m in &all {
        own.push(lib.plan_pair(&m.name, &m.name).await?);
    }
    steps.set(steps.get() + own.iter().filter(|p| p.plan.is_ok()).count());
    library.resynthesized = lib.run_pairs(&own, |_| None, |r, k, of| tell(beside(r, k, of))).await?.0;
    library.configurations =
        lib.configurations(o.configurations, o.seed, &library.demonstrated_paths, &mut tell).await?;
    // The same row once more, at the end: how far the simulated arm repeats itself over the experiment
    // (friction drift, sensor noise) — the scale on which two rows' difference means anything.
    tell(format!("Task1 ({}) with C_low+tau_ff ({}) at κ = 1 again", movements[0].name, last.label()));
    let mut job = completed(run(&exec, &movements[0].name, 1.0, c, &opts, false).await?)?;
    let again = tracking(&mut job, "Task1")?.sum_mean;
    let first = rows
        .iter()
        .find(|r| r.task == "Task1" && r.feedforward == last.label() && r.kappa == 1.0)
        .map_or(f64::NAN, |r| r.tracking.sum_mean);
    let repeat = Repeat { what: format!("Task1, C_low + τ_ff ({}), κ = 1", last.label()), first, again };
    rows.sort_by_key(row_order);
    Ok(PaperResult {
        rows,
        feedforward: o.feedforward.clone(),
        checks,
        plans,
        unplanned,
        traces,
        repeat,
        behind_fri: world.bridge.is_some(),
        library,
    })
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
    let text = format!(
        "{}\n{}\n{}",
        summary(&result),
        library::summary(&result.library),
        method_and_departures(&result)
    );
    let mut files = crate::report::write(&o.out, &result.rows, &text).map_err(|source| Error::Io {
        what: "writing the report to",
        path: o.out.clone(),
        source,
    })?;
    for (name, text) in [
        ("synthesis.csv", library::synthesis_csv(&result.library.pairs)),
        ("resynthesis.csv", library::synthesis_csv(&result.library.resynthesized)),
        ("configurations.csv", library::configurations_csv(&result.library.configurations)),
    ] {
        let path = o.out.join(name);
        std::fs::write(&path, text).map_err(|source| Error::Io {
            what: "writing the report to",
            path: path.clone(),
            source,
        })?;
        files.push(path);
    }
    files.push(write_plant_config(&o.out, o.plant_config.as_deref())?);
    // The figures draw the robot the experiment ran on: the URDF its info serves.
    let info: RobotInfo =
        get_json::<(), _>(&world.session, &world.keys.info(), None, Duration::from_secs(10))
            .await
            .map_err(Error::query("the robot's info (for the figures' kinematics)"))?;
    let model = robot_model::RobotModel::from_urdf_str(&info.urdf)?;
    files.extend(figures::write_paper_figures(&o.out, &model, &paper_figures(&result.traces))?);
    let fig = o.out.join("fig_library.png");
    let lib = &result.library;
    let drawn = lib.demonstrated_paths.len().min(library::DRAWN_DEMONSTRATED);
    figures::library_figure(&fig, &model, &lib.demonstrated_paths[..drawn], &lib.synthesized_paths)?;
    files.push(fig);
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
/// (κ = 1, once: every method's plan has the same kinematics). The C_low + τ_ff legends name the torque
/// fed forward (`commanded` is the paper's).
pub fn paper_figures(traces: &[Trace]) -> PaperFigures {
    let mut demonstrated: Vec<TaskRuns> = Vec::new();
    let mut synthesized: Vec<TaskRuns> = Vec::new();
    let mut paths: Vec<JointPath> = Vec::new();
    // The paper's method before ours, so that Fig. 3 keeps the paper's green, red, blue for C_high, C_low
    // and its C_low + τ_ff.
    let mut ordered: Vec<&Trace> = traces.iter().collect();
    ordered.sort_by_key(|t| t.feedforward.is_some_and(|m| m != Target::Commanded));
    for t in ordered {
        let method = match t.feedforward {
            Some(Target::Commanded) => "commanded (the paper's)",
            Some(m) => m.label(),
            None => "",
        };
        // Fig. 6 has a panel per synthesized task and method, κ in the paper's colours.
        let (panels, label, panel) = if t.synthesized {
            (&mut synthesized, format!("κ = {}", t.kappa), format!("{}, τ_{{ff}} {method}", t.task))
        } else if t.kappa == 1.0 && t.controller.uses_feedforward() {
            (
                &mut demonstrated,
                format!("{}, {method}", figures::controller_label(t.controller)),
                t.task.clone(),
            )
        } else if t.kappa == 1.0 {
            (&mut demonstrated, figures::controller_label(t.controller).to_string(), t.task.clone())
        } else {
            continue;
        };
        let series = Series::tracking_error(label, &t.samples);
        match panels.iter_mut().find(|p| p.task == panel) {
            Some(p) => p.runs.push(series),
            None => panels.push(TaskRuns::new(panel, vec![series])),
        }
        if t.kappa == 1.0 && (t.synthesized || t.controller == Controller::High) {
            let (kind, what) = if t.synthesized {
                (PathKind::Synthesized, "synthesized")
            } else {
                (PathKind::Demonstrated, "demonstrated")
            };
            let name = format!("{} ({what})", t.task);
            if !paths.iter().any(|p| p.label == name) {
                paths.push(JointPath::desired(name, kind, &t.samples));
            }
        }
    }
    PaperFigures {
        demonstrated_runs: demonstrated,
        synthesized_runs: synthesized,
        paths,
        time_axis: TimeAxis::Seconds,
    }
}

/// Σ of the means of `task` under `controller` feeding forward `method` (`none`, or a [`Target::label`])
/// at κ in `rows`.
fn row_sum(rows: &[Row], task: &str, controller: &str, method: &str, kappa: f64) -> Option<f64> {
    rows.iter()
        .find(|r| {
            r.task == task
                && r.controller == controller
                && r.feedforward == method
                && (r.kappa - kappa).abs() < 1e-9
        })
        .map(|r| r.tracking.sum_mean)
}

/// The paper's Σ of the means of `task` under `controller` at κ.
fn paper_sum(task: &str, controller: &str, kappa: f64) -> Option<f64> {
    crate::report::paper_value(task, controller, kappa, "mean").map(|(_, s)| s)
}

/// How the rows were made and, in words, where their numbers depart from the paper's and why.
pub fn method_and_departures(result: &PaperResult) -> String {
    let (high, low, ff) = ("C_high", "C_low", "C_low+tau_ff");
    let rows = &result.rows;
    let methods: Vec<&str> = result.feedforward.iter().map(|m| m.label()).collect();
    let mut s = String::from("## How the rows were made\n\n");
    for m in &result.feedforward {
        s += match m {
            Target::Commanded => {
                "- `commanded`: the C_low + τ_ff rows feed forward the torque the C_high runs commanded, \
                 learned as a torque DMP per κ: **the paper's method** (section II-B, eq. 13).\n"
            }
            Target::LowGainCompensated => {
                "- `compensated`: the commanded torque plus the damping torque C_low applies along the C_high \
                 run's motion (docs/feedforward.md): **ours**, not the paper's.\n"
            }
        };
    }
    if methods.len() > 1 {
        s += "- Both torques are learned from **the same C_high runs** (one run per movement and κ; the \
              second learning reuses them), so their rows differ only in the torque fed forward.\n";
    }
    s += "- The robot is plant-sim (its settings in `plant.toml` beside this file, their sources in \
          docs/plant.md). Its unpublished settings were chosen on the **calibration rows** only (C_high and \
          C_low of Task1 and Task2: `plant-calibrate`); every other row is a prediction.\n";
    if result.behind_fri {
        s += "- The robot keys were served by **fri-bridge**, with plant-sim as the KUKA controller behind it \
              (FRI 1.x over UDP, as a real LWR 4+ is run): every value crossed FRI's float32 fields, q̇ is the \
              bridge's finite difference of the measured positions and τ_commanded the measured joint torque \
              less the controller's gravity, torque-sensor noise included (docs/real-robot.md).\n";
    }
    s += "\n";
    s += "## Where the numbers depart from the paper's\n\n";
    let mut line = |what: &str, ours: Vec<String>, paper: Vec<String>, why: &str| {
        s += &format!("- {what}: ours {}, the paper's {}. {why}\n", ours.join(" / "), paper.join(" / "));
    };
    let tasks = ["Task1", "Task2"];
    let fmt = |v: Vec<f64>, digits: usize| -> Vec<String> {
        v.into_iter().map(|v| format!("{v:.digits$}")).collect()
    };
    let ours =
        |c: &str, m: &str| -> Vec<f64> { tasks.iter().filter_map(|t| row_sum(rows, t, c, m, 1.0)).collect() };
    let papers = |c: &str| -> Vec<f64> { tasks.iter().filter_map(|t| paper_sum(t, c, 1.0)).collect() };
    let ratio = |a: Vec<f64>, b: Vec<f64>| -> Vec<f64> { a.iter().zip(&b).map(|(a, b)| a / b).collect() };
    line(
        "Σ C_high (Task1 / Task2)",
        fmt(ours(high, "none"), 2),
        fmt(papers(high), 2),
        "Calibration rows: the two arms track alike under the stiff controller, movements that are not the \
         paper's (its joint paths are not published) set the per-joint split.",
    );
    line(
        "Σ C_low / Σ C_high",
        fmt(ratio(ours(low, "none"), ours(high, "none")), 1),
        fmt(ratio(papers(low), papers(high)), 1),
        "Calibration rows. In the simulated arm every joint's error is of the torque type (friction, \
         inertia: e ≈ Δτ/K, which grows 20² = 400x from C_high to C_low); the paper's joint 1 behaves so \
         (366x), but its joints 2-7 keep under C_high a floor that does not scale with the gain (q4: 1.89 \
         under C_high, 41.9 under C_low, 22x), for which the model has no physical source (docs/plant.md).",
    );
    for m in &methods {
        line(
            &format!("Σ C_low / Σ (C_low + τ_ff, {m}) at κ = 1"),
            fmt(ratio(ours(low, "none"), ours(ff, m)), 1),
            fmt(ratio(papers(low), papers(ff)), 1),
            "A prediction. The simulated arm repeats itself closely from run to run (friction drifting by \
             5 %, near-exact sensors), so the learned torque removes nearly all of C_low's error; the real \
             arm's C_low + τ_ff rows are 7-13x its own C_high rows, a run-to-run variation the model does not \
             have.",
        );
    }
    let paper_demo = papers(ff).iter().sum::<f64>() / 2.0;
    let synthesized = ["Task12", "Task21"];
    for m in &methods {
        let demo = ours(ff, m);
        let demo = demo.iter().sum::<f64>() / demo.len().max(1) as f64;
        line(
            &format!("Synthesized / demonstrated Σ at κ = 1 (Task12 / Task21, C_low + τ_ff, {m})"),
            fmt(
                synthesized.iter().filter_map(|t| row_sum(rows, t, ff, m, 1.0)).map(|v| v / demo).collect(),
                2,
            ),
            fmt(
                synthesized.iter().filter_map(|t| paper_sum(t, ff, 1.0)).map(|v| v / paper_demo).collect(),
                2,
            ),
            &format!(
                "A prediction. The synthesized movement's torque is stitched from the demonstrations' at the \
                 switch (the peak of Fig. 6); beside demonstrations that the simulated arm repeats almost \
                 exactly, that stitch is the largest error left. In absolute terms the synthesized Σ are ours \
                 {}, the paper's {}: the ratio is large because the denominator, the demonstrations' Σ (ours \
                 {demo:.2}, the paper's {paper_demo:.2}), has no run-to-run floor in the model.",
                fmt(synthesized.iter().filter_map(|t| row_sum(rows, t, ff, m, 1.0)).collect(), 2).join(" / "),
                fmt(synthesized.iter().filter_map(|t| paper_sum(t, ff, 1.0)).collect(), 2).join(" / "),
            ),
        );
    }
    let spread = |v: Vec<f64>| -> Option<f64> {
        (!v.is_empty())
            .then(|| v.iter().copied().fold(0.0, f64::max) / v.iter().copied().fold(f64::INFINITY, f64::min))
    };
    let kappas: Vec<f64> = {
        let mut k: Vec<f64> = rows.iter().filter(|r| r.task == "Task12").map(|r| r.kappa).collect();
        k.sort_by(f64::total_cmp);
        k.dedup();
        k
    };
    for m in &methods {
        let ours: Vec<f64> = synthesized
            .iter()
            .filter_map(|t| spread(kappas.iter().filter_map(|&k| row_sum(rows, t, ff, m, k)).collect()))
            .collect();
        let paper: Vec<f64> = synthesized
            .iter()
            .filter_map(|t| spread(kappas.iter().filter_map(|&k| paper_sum(t, ff, k)).collect()))
            .collect();
        line(
            &format!("Largest / smallest Σ over κ (Task12 / Task21, C_low + τ_ff, {m})"),
            fmt(ours, 2),
            fmt(paper, 2),
            &format!(
                "A prediction. Σ over κ = {kappas:?}: ours {}, the paper's {}. In the simulated arm the error \
                 left under C_low + τ_ff is the torque the feed-forward misses, mostly dynamic (inertia and \
                 velocity-dependent friction), which shrinks as the movement slows; the paper's rows stay flat \
                 over κ at a higher level, like its C_high floor that does not scale with the gain: a source the \
                 model does not have, and none was added to imitate it (docs/plant.md).",
                synthesized
                    .iter()
                    .map(|t| format!(
                        "{t} {}",
                        fmt(kappas.iter().filter_map(|&k| row_sum(rows, t, ff, m, k)).collect(), 1).join(" / ")
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
                synthesized
                    .iter()
                    .map(|t| format!(
                        "{t} {}",
                        fmt(kappas.iter().filter_map(|&k| paper_sum(t, ff, k)).collect(), 1).join(" / ")
                    ))
                    .collect::<Vec<_>>()
                    .join(", "),
            ),
        );
    }
    s += &ours_beside_the_papers(rows, &result.repeat);
    s
}

/// Every C_low + τ_ff row of the compensated torque beside the same row of the paper's commanded one, and
/// why ours is worse where it is, against how far one row repeats itself (empty unless both ran).
fn ours_beside_the_papers(rows: &[Row], repeat: &Repeat) -> String {
    let (ff, paper, ours) = ("C_low+tau_ff", Target::Commanded.label(), Target::LowGainCompensated.label());
    let pairs: Vec<(String, f64, f64, f64)> = rows
        .iter()
        .filter(|r| r.controller == ff && r.feedforward == paper)
        .filter_map(|r| {
            let o = row_sum(rows, &r.task, ff, ours, r.kappa)?;
            Some((r.task.clone(), r.kappa, r.tracking.sum_mean, o))
        })
        .collect();
    if pairs.is_empty() {
        return String::new();
    }
    let mut s = String::from(
        "\n## Ours beside the paper's method\n\n| task | κ | Σ commanded (paper's) | Σ compensated (ours) | ours / paper's |\n|---|---|---|---|---|\n",
    );
    for (task, kappa, p, o) in &pairs {
        s += &format!("| {task} | {kappa} | {p:.2} | {o:.2} | {:.2} |\n", o / p);
    }
    let worse: Vec<String> = pairs
        .iter()
        .filter(|(_, _, p, o)| o > p)
        .map(|(t, k, p, o)| format!("{t} κ = {k} ({:.2}x)", o / p))
        .collect();
    let noise = repeat.spread();
    s += &format!(
        "\nOurs is better on {} of {} rows{}. The same row run again at the end of the experiment ({}) gave \
         Σ {:.2} and {:.2}: {noise:.2}x apart, the simulated arm's own run-to-run variation (friction drift, \
         sensor noise); ratios within that say nothing about the method.",
        pairs.len() - worse.len(),
        pairs.len(),
        if worse.is_empty() { String::new() } else { format!(" and worse on {}", worse.join(", ")) },
        repeat.what,
        repeat.first,
        repeat.again,
    );
    let beyond = pairs.iter().filter(|(_, _, p, o)| o / p > noise).count();
    if beyond > 0 {
        s += &format!(
            " On {beyond} row(s) ours is worse by more than that. Why: the compensation adds D_low (q̇ − q̇_d) \
             of the C_high run, the damping torque C_low would apply if it lagged like C_high. On a robot that \
             damps the measured velocity that torque acts along the whole motion and the addition removes it \
             (docs/feedforward.md); the calibrated plant damps the velocity error, whose C_low + τ_ff value is \
             not C_high's, so there the addition anticipates a lag the fed-forward torque already removes."
        );
    }
    s += "\n";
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
    for (task, method, r) in &result.plans {
        let p = &r.plan;
        s += &format!(
            "- {task} ({} torques): level {} (tried {:?}), {} nodes, log P = {:.2}, follows {:?}, switches {}, {:.1} s at κ = 1\n",
            method.label(),
            p.level,
            p.levels_tried,
            p.path.len(),
            p.log_probability,
            p.demonstrations,
            p.switches.iter().map(|w| format!("{} → {} at node {}", w.from, w.to, w.at)).collect::<Vec<_>>().join(", "),
            p.synthesized.duration_s
        );
    }
    for (task, method, why) in &result.unplanned {
        s += &format!("- {task} ({} torques): not planned: {why}\n", method.label());
    }
    s
}
