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
    /// The mean Σ of its two demonstrations at the same κ and method [1e-5 rad²].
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
    /// The mean Σ of the two demonstrations it was drawn near, at κ = 1.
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

/// The mean Σ of two demonstrations at κ (`demo_sums` keyed by name and κ's bits).
fn demo_mean(demo_sums: &BTreeMap<(String, u64), f64>, a: &str, b: &str, kappa: f64) -> Option<f64> {
    let get = |n: &str| demo_sums.get(&(n.to_string(), kappa.to_bits())).copied();
    Some(0.5 * (get(a)? + get(b)?))
}

impl Library<'_> {
    /// Synthesize and run the pair `from` → `to` at every κ (a demonstration to itself, `from == to`: at
    /// κ = 1 only); `done` are pairs already planned and run (Table I's Task12 and Task21: their plan and
    /// Σ per κ), reused instead of run again. Returns the rows and, when `draw`, the κ = 1 desired path
    /// with its switches.
    pub async fn pair(
        &self,
        from: &str,
        to: &str,
        demo_sums: &BTreeMap<(String, u64), f64>,
        done: Option<(&PlanReply, &[f64])>,
        draw: bool,
    ) -> Result<(Vec<PairRow>, Option<JointPath>)> {
        let row = |kappa: Option<f64>, status, plan, sum_mean, reason| PairRow {
            from: from.into(),
            to: to.into(),
            kappa,
            status,
            plan,
            sum_mean,
            demo_sum_mean: kappa.and_then(|k| demo_mean(demo_sums, from, to, k)),
            reason,
        };
        if let Some((reply, sums)) = done {
            let plan = Some(Planned::of(reply));
            let rows =
                self.kappas.iter().zip(sums).map(|(&k, &s)| row(Some(k), Status::Ok, plan, Some(s), None));
            return Ok((rows.collect(), None));
        }
        let name = pair_name(from, to);
        let req = PlanRequest {
            from: Endpoint::Start(from.into()),
            to: Endpoint::Final(to.into()),
            kappa: 1.0,
            level: LevelChoice::Auto,
            all_kappas: true,
            name: Some(name.clone()),
            store: true,
        };
        let reply = match plan_or_no_path(self.planner, &req).await? {
            Ok(reply) => reply,
            Err(reason) => return Ok((vec![row(None, Status::NoPath, None, None, Some(reason))], None)),
        };
        let plan = Some(Planned::of(&reply));
        let mut rows = Vec::new();
        let mut path = None;
        let kappas = if from == to { &[1.0][..] } else { self.kappas };
        for &kappa in kappas {
            match run_synthesized(self, &name, kappa, draw && kappa == 1.0).await? {
                Ok((sum, samples)) => {
                    if let Some(samples) = samples {
                        path = Some(synthesized_path(format!("{from} → {to}"), &reply, &samples));
                    }
                    rows.push(row(Some(kappa), Status::Ok, plan, Some(sum), None));
                }
                Err((status, why)) => rows.push(row(Some(kappa), status, plan, None, Some(why))),
            }
        }
        Ok((rows, path))
    }

    /// Plan and run `count` start/goal configurations drawn near the library (seeded by `seed`): each a
    /// demonstrated position (`paths`: the demonstrations' desired paths at κ = 1, labelled with their
    /// names) at a random time of a random demonstration — the start in the first half of one, the goal in
    /// the second half of one — offset per joint by N(0, [`CONFIGURATION_SPREAD`]).
    pub async fn configurations(
        &self,
        count: usize,
        seed: u64,
        paths: &[JointPath],
        demo_sums: &BTreeMap<(String, u64), f64>,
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
                demo_sum_mean: demo_mean(demo_sums, &near_start, &near_goal, 1.0),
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
                    match run_synthesized(self, &name, 1.0, false).await? {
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

    #[test]
    fn quantiles_are_nearest_rank() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert_eq!(quantile(&v, 0.9), 4.0);
        assert_eq!(quantile(&v, 0.0), 1.0);
        assert_eq!(quantile(&[7.0], 0.9), 7.0);
    }
}
