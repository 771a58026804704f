//! The whole library in `reach paper`, beyond the paper's two tasks: every ordered pair of distinct
//! demonstrations synthesized from the start of one to the end of the other and run with C_low + τ_ff at
//! every κ, and start and goal configurations drawn near the library, planned and run at κ = 1.
//!
//! The report gets `synthesis.csv` (one row per pair and κ, [`SYNTHESIS_HEADER`]), `configurations.csv`
//! (one row per drawn configuration pair, [`CONFIGURATIONS_HEADER`]), a summary in `table1.md`
//! ([`summary`]: the pairs found, those not found and why, the distribution of the error ratio) and
//! `fig_library.png` (every demonstration beside the paths synthesized from them).

use std::collections::BTreeMap;

use protocol::client::{ExecutorClient, PlannerClient};
use protocol::msg::executor::{Controller, RunOptions, RunSamples};
use protocol::msg::kind;
use protocol::msg::planner::{Endpoint, LevelChoice, PlanReply, PlanRequest, Synthesis};
use protocol::msg::JobStatus;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::error::{Error, Result};
use crate::figures::{JointPath, PathKind};

/// The columns of `synthesis.csv`.
/// `synthesis` names how the planner made the movement (`protocol::msg::planner::Synthesis::label`:
/// `demonstration_segments`, or `node_means` for eq. 19).
pub const SYNTHESIS_HEADER: &str =
    "from,to,kappa,status,level,nodes,switches,sum_mean,demo_sum_mean,synthesis";
/// The columns of `configurations.csv` (`start` and `goal` are joint angles [rad] separated by spaces).
pub const CONFIGURATIONS_HEADER: &str =
    "index,near_start,near_goal,status,level,nodes,switches,sum_mean,demo_sum_mean,start,goal";
/// At most this many synthesized paths are drawn on the library figure (its legend's size); the pairs of
/// Table I first, then one pair from each further demonstration in the library's order.
pub const DRAWN_SYNTHESIZED: usize = 8;
/// At most this many demonstrations are drawn on the library figure (its legend's size): the first ones.
pub const DRAWN_DEMONSTRATED: usize = 40;
/// The standard deviation of the offset of a drawn configuration from the demonstrated position it is
/// drawn near, per joint [rad]: the via-point imprecision of the simulated human (±0.02 rad), so that a
/// configuration is as near the library as the demonstrations are to their own via points.
pub const CONFIGURATION_SPREAD: f64 = 0.02;

/// What became of one pair, one κ, or one drawn configuration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// Planned and run to its end.
    Ok,
    /// The planner found no path the demonstrations support (the reason is the planner's).
    NoPath,
    /// The executor refused the synthesized movement (outside the robot's limits at that κ).
    Refused,
    /// The run did not complete (it left the error bound, or the robot went silent).
    Aborted,
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::NoPath => "no_path",
            Status::Refused => "refused",
            Status::Aborted => "aborted",
        }
    }
}

/// The plan a pair got: its level, how many nodes and switches, and how it was synthesized.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Planned {
    pub level: usize,
    pub nodes: usize,
    pub switches: usize,
    pub synthesis: Synthesis,
}

impl Planned {
    pub fn of(reply: &PlanReply) -> Self {
        let p = &reply.plan;
        Planned { level: p.level, nodes: p.path.len(), switches: p.switches.len(), synthesis: p.synthesis }
    }
}

/// One row of `synthesis.csv`: a pair at one κ, or a pair that was not planned (no κ).
#[derive(Clone, Debug, PartialEq)]
pub struct PairRow {
    pub from: String,
    pub to: String,
    pub kappa: Option<f64>,
    pub status: Status,
    pub plan: Option<Planned>,
    /// Σ of the means of the synthesized movement with C_low + τ_ff [1e-5 rad²].
    pub sum_mean: Option<f64>,
    /// The mean Σ of its two demonstrations at the same κ and method, run just before and just after it
    /// ([`BesideRun`]) [1e-5 rad²].
    pub demo_sum_mean: Option<f64>,
    /// Why it was not planned or not run.
    pub reason: Option<String>,
}

impl PairRow {
    /// Σ synthesized / Σ demonstrated, for a row that ran.
    pub fn ratio(&self) -> Option<f64> {
        Some(self.sum_mean? / self.demo_sum_mean?)
    }
}

/// One start and goal configuration drawn near the library, planned and run at κ = 1.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigurationRow {
    pub index: usize,
    /// The demonstrations the start and the goal were drawn near.
    pub near: (String, String),
    pub start: Vec<f64>,
    pub goal: Vec<f64>,
    pub status: Status,
    pub plan: Option<Planned>,
    pub sum_mean: Option<f64>,
    /// The mean Σ of the two demonstrations it was drawn near, at κ = 1, run just before and just after it.
    pub demo_sum_mean: Option<f64>,
    pub reason: Option<String>,
}

/// What the library part produced.
#[derive(Clone, Debug, Default)]
pub struct LibraryResult {
    /// The torque the library's C_low + τ_ff runs fed forward ([`protocol::msg::learner::Target::label`]).
    pub method: String,
    pub demonstrations: Vec<String>,
    pub kappas: Vec<f64>,
    pub pairs: Vec<PairRow>,
    /// Every demonstration synthesized from its own start to its own end (its own nodes, no switch) at
    /// κ = 1: how far eq. 19's synthesis alone is from the demonstration it is made of.
    pub resynthesized: Vec<PairRow>,
    pub configurations: Vec<ConfigurationRow>,
    /// The library figure's paths: every demonstration's desired path at κ = 1, and the drawn synthesized
    /// ones with their switches.
    pub demonstrated_paths: Vec<JointPath>,
    pub synthesized_paths: Vec<JointPath>,
}

/// A value or an empty CSV field.
fn field<T: std::fmt::Display>(v: Option<T>) -> String {
    v.map_or(String::new(), |v| v.to_string())
}

/// `synthesis.csv`: [`SYNTHESIS_HEADER`], then one row per pair and κ (a pair that was not planned has one
/// row with only from, to and status).
pub fn synthesis_csv(rows: &[PairRow]) -> String {
    let mut s = format!("{SYNTHESIS_HEADER}\n");
    for r in rows {
        let p = r.plan;
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            r.from,
            r.to,
            field(r.kappa),
            r.status.as_str(),
            field(p.map(|p| p.level)),
            field(p.map(|p| p.nodes)),
            field(p.map(|p| p.switches)),
            field(r.sum_mean.map(|v| format!("{v:.4}"))),
            field(r.demo_sum_mean.map(|v| format!("{v:.4}"))),
            field(p.map(|p| p.synthesis.label())),
        );
    }
    s
}

/// `configurations.csv`: [`CONFIGURATIONS_HEADER`], then one row per drawn configuration pair.
pub fn configurations_csv(rows: &[ConfigurationRow]) -> String {
    let q = |v: &[f64]| v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(" ");
    let mut s = format!("{CONFIGURATIONS_HEADER}\n");
    for r in rows {
        let p = r.plan;
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            r.index,
            r.near.0,
            r.near.1,
            r.status.as_str(),
            field(p.map(|p| p.level)),
            field(p.map(|p| p.nodes)),
            field(p.map(|p| p.switches)),
            field(r.sum_mean.map(|v| format!("{v:.4}"))),
            field(r.demo_sum_mean.map(|v| format!("{v:.4}"))),
            q(&r.start),
            q(&r.goal),
        );
    }
    s
}

/// The `p`-quantile of sorted `v` (nearest rank).
fn quantile(v: &[f64], p: f64) -> f64 {
    let k = ((p * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[k - 1]
}

/// The library's section of `table1.md`.
pub fn summary(r: &LibraryResult) -> String {
    let n = r.demonstrations.len();
    let mut pairs: BTreeMap<(&str, &str), Vec<&PairRow>> = BTreeMap::new();
    for row in &r.pairs {
        pairs.entry((row.from.as_str(), row.to.as_str())).or_default().push(row);
    }
    let found: Vec<&Vec<&PairRow>> = pairs.values().filter(|rows| rows[0].plan.is_some()).collect();
    let mut syntheses: Vec<&str> =
        r.pairs.iter().chain(&r.resynthesized).filter_map(|p| Some(p.plan?.synthesis.label())).collect();
    syntheses.sort_unstable();
    syntheses.dedup();
    let mut s = format!(
        "## The library: every pair synthesized\n\n{n} demonstrations ({}), {} ordered pairs (start of one → end \
         of another), synthesized by {}, C_low + τ_ff ({}) at κ = {:?}; every row in `synthesis.csv`, the \
         paths in `fig_library.png`.\n\n",
        r.demonstrations.join(", "),
        pairs.len(),
        if syntheses.is_empty() { "(none planned)".to_string() } else { syntheses.join(" and ") },
        r.method,
        r.kappas,
    );
    let levels: Vec<usize> = found.iter().filter_map(|rows| rows[0].plan.map(|p| p.level)).collect();
    let switches: Vec<usize> = found.iter().filter_map(|rows| rows[0].plan.map(|p| p.switches)).collect();
    s += &format!(
        "- **Found: {} of {} pairs**{}.\n",
        found.len(),
        pairs.len(),
        if found.is_empty() {
            String::new()
        } else {
            format!(
                ", at levels {}-{}, with {}-{} switches ({} with none)",
                levels.iter().min().unwrap_or(&0),
                levels.iter().max().unwrap_or(&0),
                switches.iter().min().unwrap_or(&0),
                switches.iter().max().unwrap_or(&0),
                switches.iter().filter(|&&w| w == 0).count()
            )
        }
    );
    let mut why: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for rows in pairs.values().filter(|rows| rows[0].status == Status::NoPath) {
        let reason = rows[0].reason.clone().unwrap_or_default();
        // The planner's reason names the endpoints first; the pairs are listed beside it instead.
        let reason = reason.split_once(": ").map_or(reason.clone(), |(_, why)| why.to_string());
        why.entry(reason).or_default().push(format!("{} → {}", rows[0].from, rows[0].to));
    }
    let refused: usize = why.values().map(Vec::len).sum();
    s += &format!("- **Not found: {refused} pairs**{}\n", if refused == 0 { "." } else { ":" });
    for (reason, which) in &why {
        s += &format!("  - {} pair(s): {reason} ({})\n", which.len(), which.join(", "));
    }
    for row in r.pairs.iter().filter(|p| matches!(p.status, Status::Refused | Status::Aborted)) {
        s += &format!(
            "- {} → {} at κ = {}: {} ({})\n",
            row.from,
            row.to,
            field(row.kappa),
            row.status.as_str(),
            row.reason.clone().unwrap_or_default()
        );
    }
    let mut ratios: Vec<f64> = r.pairs.iter().filter_map(PairRow::ratio).collect();
    ratios.sort_by(f64::total_cmp);
    if !ratios.is_empty() {
        let within = |b: f64| ratios.iter().filter(|&&x| x <= b).count();
        s += &format!(
            "- **Σ synthesized / Σ of its two demonstrations** over the {} `ok` rows: min {:.2}, median {:.2}, \
             90th percentile {:.2}, max {:.2}; ≤ 2.5 on {} rows ({:.0} %), ≤ 4 on {} ({:.0} %).\n",
            ratios.len(),
            ratios[0],
            quantile(&ratios, 0.5),
            quantile(&ratios, 0.9),
            ratios[ratios.len() - 1],
            within(2.5),
            100.0 * within(2.5) as f64 / ratios.len() as f64,
            within(4.0),
            100.0 * within(4.0) as f64 / ratios.len() as f64,
        );
    }
    let mut floor: Vec<f64> = r.resynthesized.iter().filter_map(PairRow::ratio).collect();
    floor.sort_by(f64::total_cmp);
    if !floor.is_empty() {
        s += &format!(
            "- **The synthesis's own error**: each demonstration synthesized from its own start to its own end \
             (its own nodes; `resynthesis.csv`) at κ = 1, Σ / the demonstration's Σ over {} of {}: min {:.2}, \
             median {:.2}, max {:.2}. What the pairs add to it is the switch.\n",
            floor.len(),
            r.resynthesized.len(),
            floor[0],
            quantile(&floor, 0.5),
            floor[floor.len() - 1],
        );
    }
    if !r.configurations.is_empty() {
        let ok: Vec<&ConfigurationRow> = r.configurations.iter().filter(|c| c.status == Status::Ok).collect();
        let mut ratios: Vec<f64> = ok.iter().filter_map(|c| Some(c.sum_mean? / c.demo_sum_mean?)).collect();
        ratios.sort_by(f64::total_cmp);
        s += &format!(
            "- **Any configuration**: {} start/goal pairs drawn near the library (a demonstrated position at a \
             random time of a random demonstration, the start in the first half of one and the goal in the \
             second half of one, each joint offset by N(0, {CONFIGURATION_SPREAD} rad)), \
             planned from and to those configurations at rest and run at κ = 1: **{} of {} ok ({:.0} %)**{}; \
             every one in `configurations.csv`.\n",
            r.configurations.len(),
            ok.len(),
            r.configurations.len(),
            100.0 * ok.len() as f64 / r.configurations.len() as f64,
            if ratios.is_empty() {
                String::new()
            } else {
                format!(
                    ", Σ / the mean Σ of the two demonstrations they were drawn near: median {:.2}, max {:.2}",
                    quantile(&ratios, 0.5),
                    ratios[ratios.len() - 1]
                )
            },
        );
        // Whether the demonstrations each configuration was drawn near are joined at all: a configuration
        // pair can only be found where its demonstrations' pair is (or they are one demonstration).
        let joined = |c: &&ConfigurationRow| {
            c.near.0 == c.near.1
                || pairs
                    .get(&(c.near.0.as_str(), c.near.1.as_str()))
                    .is_some_and(|rows| rows[0].plan.is_some())
        };
        let near_joined: Vec<&ConfigurationRow> = r.configurations.iter().filter(joined).collect();
        s += &format!(
            "  - {} of them were drawn near one demonstration or a pair found above; {} of those ok.\n",
            near_joined.len(),
            near_joined.iter().filter(|c| c.status == Status::Ok).count()
        );
        let mut why: BTreeMap<String, usize> = BTreeMap::new();
        for c in r.configurations.iter().filter(|c| c.status != Status::Ok) {
            let reason = c.reason.clone().unwrap_or_default();
            let reason = reason.split_once(": ").map_or(reason.clone(), |(_, why)| why.to_string());
            *why.entry(format!("{}: {reason}", c.status.as_str())).or_default() += 1;
        }
        for (reason, count) in why {
            s += &format!("  - {count}: {reason}\n");
        }
    }
    s
}

/// The stages the library part talks to, and how its runs go.
pub struct Library<'a> {
    pub executor: &'a ExecutorClient,
    pub planner: &'a PlannerClient,
    pub kappas: &'a [f64],
    /// The runs' options: a simulated arm is put at each movement's start (`reset_to_start`), which saves
    /// the approach between pairs (a real arm would approach instead).
    pub options: RunOptions,
}

/// A plan that was refused as `no_path` (`Ok(Err(reason))`), or another error.
async fn plan_or_no_path(
    planner: &PlannerClient,
    req: &PlanRequest,
) -> Result<std::result::Result<PlanReply, String>> {
    match planner.plan(req).await {
        Ok(reply) => Ok(Ok(reply)),
        Err(e) if e.remote().is_some_and(|r| r.kind == kind::NO_PATH) => {
            Ok(Err(e.remote().map(|r| r.error.clone()).unwrap_or_default()))
        }
        Err(e) => Err(Error::query(format!("planning {} → {}", req.from.describe(), req.to.describe()))(e)),
    }
}

/// One run's Σ of the means, `Err` with the status and why when the executor refused it or it did not
/// complete (every other error is the experiment's).
async fn run_synthesized(
    lib: &Library<'_>,
    cmp: &str,
    kappa: f64,
    samples: bool,
) -> Result<std::result::Result<(f64, Option<RunSamples>), (Status, String)>> {
    let c = Controller::LowWithFeedForward;
    match crate::experiment::run(lib.executor, cmp, kappa, c, &lib.options, samples).await {
        Ok(mut job) if job.status == JobStatus::Completed => {
            let t = job.tracking.take().ok_or_else(|| {
                Error::failed(format!("{cmp} at κ = {kappa}"), "completed without tracking statistics")
            })?;
            Ok(Ok((t.sum_mean, job.samples.take())))
        }
        Ok(job) => Ok(Err((Status::Aborted, format!("{:?} {}", job.outcome, job.error.unwrap_or_default())))),
        Err(Error::Query { source, .. })
            if source
                .remote()
                .is_some_and(|r| r.kind == kind::BAD_REQUEST && r.error.contains("cannot be run")) =>
        {
            Ok(Err((Status::Refused, source.remote().map(|r| r.error.clone()).unwrap_or_default())))
        }
        Err(e) => Err(e),
    }
}

/// A synthesized run's desired path at κ = 1 for the library figure, with its switches: the first sample
/// at or after the time of each switch (`Switch::time_s`, the plan's κ = 1).
pub fn synthesized_path(label: String, reply: &PlanReply, samples: &RunSamples) -> JointPath {
    let switches =
        reply.plan.switches.iter().filter_map(|w| samples.time.iter().position(|&s| s >= w.time_s));
    JointPath::desired(label, PathKind::Synthesized, samples).with_switches(switches.collect::<Vec<_>>())
}

/// The name under which the planner stores the movement synthesized from the start of `from` to the end
/// of `to`.
pub fn pair_name(from: &str, to: &str) -> String {
    format!("{from}-to-{to}")
}

/// A synthesized movement's run and its references: the demonstration the movement starts on, run just
/// before it, and the one it ends on, run just after it, at the same κ with C_low + τ_ff (the last method).
///
/// The references are run beside the movement, not once for the whole library, because the plant's
/// friction drifts (`friction_variation`: 5 %, Ornstein–Uhlenbeck with a 30 s correlation time in robot
/// time, docs/plant.md): one movement run again minutes later, with the same desired path and torque, errs
/// up to ~3x more or less. Runs next to each other meet nearly the same friction, so their ratio measures
/// the synthesis, not the drift.
#[derive(Clone, Debug, PartialEq)]
pub struct BesideRun {
    /// The synthesized CMP's name.
    pub cmp: String,
    pub kappa: f64,
    /// The demonstrations run before and after it.
    pub before: String,
    pub after: String,
    /// Keep the run's samples (a path of the library figure).
    pub samples: bool,
}

/// What a [`BesideRun`] gave.
#[derive(Clone, Debug)]
pub struct Ran {
    /// The movement's Σ (and its samples if asked), or why it did not run.
    pub outcome: std::result::Result<(f64, Option<RunSamples>), (Status, String)>,
    /// The mean Σ of the runs before and after it [1e-5 rad²] (`None` when the movement did not run).
    pub reference: Option<f64>,
}

/// An order of `pairs` (from, to) in which, wherever the data allows, each pair starts on the
/// demonstration the one before it ended on, so that one reference run serves as the "after" of one pair
/// and the "before" of the next: a greedy walk taking at each step the first remaining pair that leaves
/// where the walk stands, else the first remaining pair. Returns indices into `pairs`.
pub fn chained(pairs: &[(&str, &str)]) -> Vec<usize> {
    let mut left: Vec<usize> = (0..pairs.len()).collect();
    let mut order = Vec::with_capacity(pairs.len());
    let mut at: Option<&str> = None;
    while !left.is_empty() {
        let k = left.iter().position(|&p| Some(pairs[p].0) == at).unwrap_or(0);
        let p = left.remove(k);
        at = Some(pairs[p].1);
        order.push(p);
    }
    order
}

/// A pair's plan, or why it has none.
pub struct PairPlan {
    pub from: String,
    pub to: String,
    pub plan: std::result::Result<PlanReply, String>,
}

impl Library<'_> {
    /// Plan the movement from the start of `from` to the end of `to`, stored as [`pair_name`] (`Err`:
    /// the planner's `no_path` reason).
    pub async fn plan_pair(&self, from: &str, to: &str) -> Result<PairPlan> {
        let req = PlanRequest {
            from: Endpoint::Start(from.into()),
            to: Endpoint::Final(to.into()),
            kappa: 1.0,
            level: LevelChoice::Auto,
            all_kappas: true,
            name: Some(pair_name(from, to)),
            store: true,
        };
        Ok(PairPlan { from: from.into(), to: to.into(), plan: plan_or_no_path(self.planner, &req).await? })
    }

    /// Σ of demonstration `name` run with C_low + τ_ff at κ: a reference (a demonstration that ran before
    /// and now does not complete is the experiment's error).
    async fn reference(&self, name: &str, kappa: f64) -> Result<f64> {
        match run_synthesized(self, name, kappa, false).await? {
            Ok((sum, _)) => Ok(sum),
            Err((status, why)) => Err(Error::failed(
                format!("{name} at κ = {kappa} (a reference)"),
                format!("{}: {why}", status.as_str()),
            )),
        }
    }

    /// Run `runs` in turn, each between its references ([`BesideRun`]); a reference run just made for the
    /// same demonstration and κ (the previous run's "after") is the next one's "before".
    pub async fn run_beside(&self, runs: &[BesideRun], mut tell: impl FnMut(&BesideRun)) -> Result<Vec<Ran>> {
        let mut out = Vec::with_capacity(runs.len());
        let mut last: Option<(String, u64, f64)> = None;
        for r in runs {
            let before = match &last {
                Some((name, kappa, sum)) if *name == r.before && *kappa == r.kappa.to_bits() => *sum,
                _ => self.reference(&r.before, r.kappa).await?,
            };
            tell(r);
            let outcome = run_synthesized(self, &r.cmp, r.kappa, r.samples).await?;
            last = None;
            let mut reference = None;
            if outcome.is_ok() {
                let after = self.reference(&r.after, r.kappa).await?;
                reference = Some(0.5 * (before + after));
                last = Some((r.after.clone(), r.kappa.to_bits(), after));
            }
            out.push(Ran { outcome, reference });
        }
        Ok(out)
    }

    /// The rows of planned pairs at every κ (`plans`; a demonstration to itself, `from == to`, at κ = 1
    /// only): the found ones run beside their demonstrations, the κ passes in turn and within each the
    /// pairs [`chained`]; the rows in the order of `plans`, then κ. `drawn(i)`: the label under which the
    /// κ = 1 path of `plans[i]` is returned for the library figure (with its switches), if it is drawn.
    /// `tell(run, k, of)` before the k-th synthesized run of `of`.
    pub async fn run_pairs(
        &self,
        plans: &[PairPlan],
        drawn: impl Fn(usize) -> Option<String>,
        mut tell: impl FnMut(&BesideRun, usize, usize),
    ) -> Result<(Vec<PairRow>, Vec<JointPath>)> {
        let found: Vec<usize> = (0..plans.len()).filter(|&i| plans[i].plan.is_ok()).collect();
        let ends: Vec<(&str, &str)> =
            found.iter().map(|&i| (plans[i].from.as_str(), plans[i].to.as_str())).collect();
        let order: Vec<usize> = chained(&ends).into_iter().map(|k| found[k]).collect();
        let mut runs = Vec::new();
        let mut which = Vec::new();
        for &kappa in self.kappas {
            for &i in &order {
                let p = &plans[i];
                if p.from == p.to && kappa != 1.0 {
                    continue;
                }
                runs.push(BesideRun {
                    cmp: pair_name(&p.from, &p.to),
                    kappa,
                    before: p.from.clone(),
                    after: p.to.clone(),
                    samples: kappa == 1.0 && drawn(i).is_some(),
                });
                which.push(i);
            }
        }
        let total = runs.len();
        let mut done = 0;
        let ran = self
            .run_beside(&runs, |r| {
                done += 1;
                tell(r, done, total)
            })
            .await?;
        // The κ passes run in turn, so each plan's rows arrive in κ order.
        let mut rows: Vec<Vec<PairRow>> = vec![Vec::new(); plans.len()];
        let mut paths: Vec<(usize, JointPath)> = Vec::new();
        for ((r, ran), &i) in runs.iter().zip(ran).zip(&which) {
            let p = &plans[i];
            let reply = p.plan.as_ref().expect("only found pairs run");
            let mut row = PairRow {
                from: p.from.clone(),
                to: p.to.clone(),
                kappa: Some(r.kappa),
                status: Status::Ok,
                plan: Some(Planned::of(reply)),
                sum_mean: None,
                demo_sum_mean: ran.reference,
                reason: None,
            };
            match ran.outcome {
                Ok((sum, samples)) => {
                    row.sum_mean = Some(sum);
                    if let (Some(samples), Some(label)) = (samples, drawn(i)) {
                        paths.push((i, synthesized_path(label, reply, &samples)));
                    }
                }
                Err((status, why)) => (row.status, row.reason) = (status, Some(why)),
            }
            rows[i].push(row);
        }
        let mut out = Vec::new();
        for (i, p) in plans.iter().enumerate() {
            match &p.plan {
                Err(reason) => out.push(PairRow {
                    from: p.from.clone(),
                    to: p.to.clone(),
                    kappa: None,
                    status: Status::NoPath,
                    plan: None,
                    sum_mean: None,
                    demo_sum_mean: None,
                    reason: Some(reason.clone()),
                }),
                Ok(_) => out.append(&mut rows[i]),
            }
        }
        paths.sort_by_key(|(i, _)| *i);
        Ok((out, paths.into_iter().map(|(_, p)| p).collect()))
    }

    /// Plan and run `count` start/goal configurations drawn near the library (seeded by `seed`): each a
    /// demonstrated position (`paths`: the demonstrations' desired paths at κ = 1, labelled with their
    /// names) at a random time of a random demonstration — the start in the first half of one, the goal in
    /// the second half of one — offset per joint by N(0, [`CONFIGURATION_SPREAD`]); a found one runs beside
    /// the two demonstrations it was drawn near ([`BesideRun`]).
    pub async fn configurations(
        &self,
        count: usize,
        seed: u64,
        paths: &[JointPath],
        mut tell: impl FnMut(String),
    ) -> Result<Vec<ConfigurationRow>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let normal = rand_distr::Normal::new(0.0, CONFIGURATION_SPREAD).expect("a finite positive spread");
        // A start on the first half of a demonstration, a goal on the second half of one: a reach goes
        // forward, and a goal drawn before its start on the same demonstration would ask for the
        // demonstration backwards, which no data supports.
        let draw = |rng: &mut ChaCha8Rng, second_half: bool| -> Option<(String, Vec<f64>)> {
            let p = &paths[rng.random_range(0..paths.len())];
            let rows = p.q.len() / p.dof.max(1);
            if rows < 2 {
                return None;
            }
            let k =
                if second_half { rng.random_range(rows / 2..rows) } else { rng.random_range(0..rows / 2) };
            let q = p.q[k * p.dof..(k + 1) * p.dof].iter().map(|x| x + rng.sample(normal)).collect();
            Some((p.label.clone(), q))
        };
        let mut out = Vec::new();
        for index in 0..count {
            let (Some((near_start, start)), Some((near_goal, goal))) =
                (draw(&mut rng, false), draw(&mut rng, true))
            else {
                break;
            };
            tell(format!("configuration {} of {count}: near {near_start} → near {near_goal}", index + 1));
            let name = format!("configuration-{index}");
            let req = PlanRequest {
                from: Endpoint::Q(start.clone()),
                to: Endpoint::Q(goal.clone()),
                kappa: 1.0,
                level: LevelChoice::Auto,
                all_kappas: false,
                name: Some(name.clone()),
                store: true,
            };
            let mut row = ConfigurationRow {
                index,
                demo_sum_mean: None,
                near: (near_start, near_goal),
                start,
                goal,
                status: Status::NoPath,
                plan: None,
                sum_mean: None,
                reason: None,
            };
            match plan_or_no_path(self.planner, &req).await? {
                Err(reason) => row.reason = Some(reason),
                Ok(reply) => {
                    row.plan = Some(Planned::of(&reply));
                    let run = BesideRun {
                        cmp: name,
                        kappa: 1.0,
                        before: row.near.0.clone(),
                        after: row.near.1.clone(),
                        samples: false,
                    };
                    let ran = self.run_beside(std::slice::from_ref(&run), |_| ()).await?;
                    let ran = ran.into_iter().next().expect("one run, one result");
                    row.demo_sum_mean = ran.reference;
                    match ran.outcome {
                        Ok((sum, _)) => (row.status, row.sum_mean) = (Status::Ok, Some(sum)),
                        Err((status, why)) => (row.status, row.reason) = (status, Some(why)),
                    }
                }
            }
            out.push(row);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(from: &str, to: &str, kappa: Option<f64>, status: Status, ratio: Option<f64>) -> PairRow {
        PairRow {
            from: from.into(),
            to: to.into(),
            kappa,
            status,
            plan: (status != Status::NoPath).then_some(Planned {
                level: 7,
                nodes: 19,
                switches: 1,
                synthesis: Synthesis::DemonstrationSegments,
            }),
            sum_mean: ratio.map(|r| 2.0 * r),
            demo_sum_mean: ratio.map(|_| 2.0),
            reason: (status == Status::NoPath).then(|| {
                "no path from start of a to end of e that the demonstrations support: level 9 has no path \
                 between their nodes (deepest level tried: 9)"
                    .to_string()
            }),
        }
    }

    fn configuration(near_start: &str, near_goal: &str, status: Status) -> ConfigurationRow {
        let ok = status == Status::Ok;
        ConfigurationRow {
            index: 0,
            near: (near_start.into(), near_goal.into()),
            start: vec![0.0; 2],
            goal: vec![1.0; 2],
            status,
            plan: ok.then_some(Planned { level: 7, nodes: 9, switches: 1, synthesis: Synthesis::DemonstrationSegments }),
            sum_mean: ok.then_some(4.0),
            demo_sum_mean: Some(2.0),
            reason: (!ok).then(|| "no path from q = [0.0, 0.0] to q = [1.0, 1.0] that the demonstrations support: level 9 has no path between their nodes".into()),
        }
    }

    #[test]
    fn the_csv_has_one_row_per_pair_and_kappa_and_one_for_a_pair_without_a_path() {
        let rows = vec![
            row("a", "b", Some(1.0), Status::Ok, Some(1.5)),
            row("a", "b", Some(2.0), Status::Ok, Some(3.0)),
            row("a", "e", None, Status::NoPath, None),
        ];
        let csv = synthesis_csv(&rows);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], SYNTHESIS_HEADER);
        assert_eq!(lines[1], "a,b,1,ok,7,19,1,3.0000,2.0000,demonstration_segments");
        assert_eq!(lines[3], "a,e,,no_path,,,,,,");
        assert!(lines.iter().all(|l| l.split(',').count() == SYNTHESIS_HEADER.split(',').count()));
    }

    #[test]
    fn the_summary_counts_pairs_names_why_and_gives_the_ratio_distribution() {
        let mut pairs = Vec::new();
        for (i, r) in [1.0, 1.2, 1.4, 2.0, 2.4, 2.6, 3.0, 1.1, 1.3, 5.0].into_iter().enumerate() {
            pairs.push(row("a", &format!("x{i}"), Some(1.0), Status::Ok, Some(r)));
        }
        pairs.push(row("a", "e", None, Status::NoPath, None));
        pairs.push(row("e", "a", None, Status::NoPath, None));
        let r = LibraryResult {
            method: "commanded".into(),
            demonstrations: vec!["a".into(), "e".into()],
            kappas: vec![1.0],
            pairs,
            configurations: vec![
                configuration("a", "x0", Status::Ok),
                configuration("e", "a", Status::NoPath),
            ],
            ..Default::default()
        };
        let s = summary(&r);
        assert!(s.contains("**1 of 2 ok (50 %)**, Σ / the mean Σ of the two demonstrations they were drawn near: median 2.00, max 2.00"), "{s}");
        assert!(
            s.contains("1 of them were drawn near one demonstration or a pair found above; 1 of those ok"),
            "{s}"
        );
        assert!(s.contains("  - 1: no_path: level 9 has no path"), "{s}");
        assert!(
            s.contains("**Found: 10 of 12 pairs**, at levels 7-7, with 1-1 switches (0 with none)"),
            "{s}"
        );
        assert!(s.contains("**Not found: 2 pairs**:"), "{s}");
        assert!(s.contains("synthesized by demonstration_segments, C_low"), "{s}");
        assert!(
            s.contains(
                "2 pair(s): level 9 has no path between their nodes (deepest level tried: 9) (a → e, e → a)"
            ),
            "{s}"
        );
        assert!(s.contains("min 1.00, median 1.40, 90th percentile 3.00, max 5.00; ≤ 2.5 on 7 rows (70 %), ≤ 4 on 9 (90 %)"), "{s}");
    }

    /// The reference runs a walk in `order` needs: one before each pair that does not start where the
    /// previous one ended, and one after every pair.
    fn references(pairs: &[(&str, &str)], order: &[usize]) -> usize {
        let breaks = order.windows(2).filter(|w| pairs[w[0]].1 != pairs[w[1]].0).count();
        2 * order.len() - (order.len().saturating_sub(1) - breaks)
    }

    #[test]
    fn chained_pairs_share_their_reference_runs_and_each_pair_is_run_once() {
        // Three demonstrations of one corridor (every ordered pair found) and two of another.
        let pairs =
            [("a", "b"), ("a", "c"), ("b", "a"), ("b", "c"), ("c", "a"), ("c", "b"), ("e", "f"), ("f", "e")];
        let order = chained(&pairs);
        let mut sorted = order.clone();
        sorted.sort_unstable();
        assert_eq!(sorted, (0..pairs.len()).collect::<Vec<_>>(), "{order:?}");
        // In the given order every pair needs its own two references (16) but for the 2 that happen to
        // chain; walked (a → b → a → c → a, b → c → b, e → f → e), the 8 runs need 8 + 3: one after
        // each, one before each walk.
        assert_eq!(references(&pairs, &(0..pairs.len()).collect::<Vec<_>>()), 14);
        assert_eq!(references(&pairs, &order), 11, "{order:?}");
        assert_eq!(order[..2], [0, 2], "a → b, then b → a: the first pair leaving b");
        assert!(chained(&[]).is_empty());
    }

    #[test]
    fn quantiles_are_nearest_rank() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert_eq!(quantile(&v, 0.9), 4.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&[7.0], 0.9), 7.0);
    }
}
