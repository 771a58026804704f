//! Planning one new movement (paper section III-B): resolve the endpoints on a level, find the most
//! probable node path ([`crate::search`]), turn it into a sequence — eq. 19's node means, or the
//! demonstrations' own segments ([`crate::segments`]), as [`Planner::synthesis`] says — and encode that
//! sequence as a new CMP ([`crate::synthesis`]).

use std::collections::BTreeMap;

use motion_db::{Demonstration, Level, MotionDatabase};
use protocol::msg::planner::{
    Endpoint, LevelChoice, PathNode, Plan, PlanRequest, SequencePoint, Switch, Synthesis,
};

use crate::search::Search;
use crate::segments::{Anchor, DemonstrationSamples};
use crate::synthesis::synthesize;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    #[error("{0}")]
    BadRequest(String),
    #[error("unknown demonstration {name:?} (the motion database holds: [{known}])")]
    UnknownDemonstration { name: String, known: String },
    #[error("kappa = {kappa} is not in the motion database (it has torques for: {known:?})")]
    KappaNotInDatabase { kappa: f64, known: Vec<f64> },
    #[error("joint {joint} = {value} rad is outside its limits [{lower}, {upper}]")]
    OutsideLimits { joint: usize, value: f64, lower: f64, upper: f64 },
    #[error("no path from {from} to {to} that the demonstrations support: {reason} (deepest level tried: {deepest})")]
    NoPath { from: String, to: String, deepest: usize, reason: String },
    #[error("no path from {from} to {to} on level {level}: {reason} (try \"level\": \"auto\")")]
    NoPathOnLevel { from: String, to: String, level: usize, reason: String },
    #[error("level {level} does not exist: the motion database has levels 1..={levels}")]
    NoSuchLevel { level: usize, levels: usize },
    #[error("synthesizing the CMP: {0}")]
    Synthesis(String),
    #[error(
        "the synthesis from demonstration segments needs the demonstrations' samples of the build, but {0}: \
         rebuild the motion database, or plan with node means (eq. 19)"
    )]
    SamplesUnavailable(String),
}

impl PlanError {
    /// The error-reply kind.
    pub fn kind(&self) -> &'static str {
        match self {
            PlanError::BadRequest(_) | PlanError::OutsideLimits { .. } | PlanError::NoSuchLevel { .. } => {
                "bad_request"
            }
            PlanError::UnknownDemonstration { .. } => "unknown_id",
            PlanError::KappaNotInDatabase { .. } => "not_learned",
            PlanError::NoPath { .. } | PlanError::NoPathOnLevel { .. } => "no_path",
            PlanError::Synthesis(_) => "failed",
            PlanError::SamplesUnavailable(_) => "unavailable",
        }
    }
}

/// A demonstration's exact first and last state vectors (eq. 16 layout), as the database sampled them.
#[derive(Clone, Debug, PartialEq)]
pub struct DemonstrationEnds {
    pub start: Vec<f64>,
    pub last: Vec<f64>,
}

impl DemonstrationEnds {
    /// The first and last samples of `d`.
    pub fn of(d: &Demonstration) -> Self {
        let n = d.phases.len();
        let dim = d.states.len() / n.max(1);
        Self { start: d.states[..dim].to_vec(), last: d.states[(n.max(1) - 1) * dim..].to_vec() }
    }
}

/// A loaded motion database and what planning needs besides it.
pub struct Planner {
    pub db: MotionDatabase,
    /// Exact endpoints per demonstration name.
    pub ends: BTreeMap<String, DemonstrationEnds>,
    /// Joint limits [rad] (lower, upper), when known.
    pub limits: Option<Vec<(f64, f64)>>,
    /// How a path becomes a movement (default [`Synthesis::DemonstrationSegments`]).
    pub synthesis: Synthesis,
    /// The demonstrations' samples the build was made of, or why the given ones are not.
    samples: Result<DemonstrationSamples, String>,
    search: Search,
}

impl Planner {
    /// The planner over `db` with `demonstrations`: each demonstration of the build as the database sampled
    /// it (`motion_db::sampling::sample_cmp` of its CMP at the build's Δ and κ), which give the exact ends
    /// and, if they are the build's samples, the synthesis from demonstration segments; if they are not
    /// (a CMP changed since the build), that synthesis answers `unavailable` saying why, and node means
    /// still plan.
    pub fn new(
        db: MotionDatabase,
        demonstrations: Vec<Demonstration>,
        limits: Option<Vec<(f64, f64)>>,
    ) -> Self {
        let ends = demonstrations.iter().map(|d| (d.name.clone(), DemonstrationEnds::of(d))).collect();
        let samples = DemonstrationSamples::new(&db, demonstrations);
        Self { db, ends, limits, synthesis: Synthesis::default(), samples, search: Search::default() }
    }

    /// Why the synthesis from demonstration segments is not available, if it is not.
    pub fn samples_unavailable(&self) -> Option<&str> {
        self.samples.as_ref().err().map(String::as_str)
    }

    fn known(&self) -> String {
        self.db.demonstrations().iter().map(|d| d.name.clone()).collect::<Vec<_>>().join(", ")
    }

    /// Check an endpoint once (names, joint count, limits): (exact state, demonstration index).
    fn check(&self, e: &Endpoint) -> Result<(Vec<f64>, Option<usize>), PlanError> {
        match e {
            Endpoint::Start(n) | Endpoint::Final(n) => {
                let d = self
                    .db
                    .demonstration_index(n)
                    .map_err(|_| PlanError::UnknownDemonstration { name: n.clone(), known: self.known() })?;
                let ends = self.ends.get(n).ok_or_else(|| PlanError::UnknownDemonstration {
                    name: n.clone(),
                    known: self.known(),
                })?;
                let state = if matches!(e, Endpoint::Start(_)) { &ends.start } else { &ends.last };
                Ok((state.clone(), Some(d)))
            }
            Endpoint::Q(q) => {
                let dof = self.db.dof();
                if q.len() != dof {
                    return Err(PlanError::BadRequest(format!(
                        "q has {} joints, the database {dof}",
                        q.len()
                    )));
                }
                if let Some(j) = q.iter().position(|x| !x.is_finite()) {
                    return Err(PlanError::BadRequest(format!("q[{j}] = {} is not a finite number", q[j])));
                }
                if let Some(limits) = &self.limits {
                    for (j, (&v, &(lower, upper))) in q.iter().zip(limits).enumerate() {
                        if !(lower..=upper).contains(&v) {
                            return Err(PlanError::OutsideLimits { joint: j, value: v, lower, upper });
                        }
                    }
                }
                Ok((q.iter().flat_map(|&x| [x, 0.0]).collect(), None))
            }
        }
    }

    fn node_on(
        level: &Level<'_>,
        e: &Endpoint,
        state: &[f64],
        demo: Option<usize>,
    ) -> Result<usize, PlanError> {
        let r = match (e, demo) {
            (Endpoint::Start(_), Some(d)) => level.start_node(d),
            (Endpoint::Final(_), Some(d)) => level.final_node(d),
            _ => level.nearest_node(state).map(|n| n.index),
        };
        r.map_err(|e| PlanError::BadRequest(e.to_string()))
    }

    /// Plan `req` (see the module documentation). Deterministic.
    pub fn plan(&mut self, req: &PlanRequest) -> Result<Plan, PlanError> {
        protocol::msg::bounds::check_kappa(req.kappa).map_err(|e| PlanError::BadRequest(e.to_string()))?;
        let kappa_index = self.db.time_scale_index(req.kappa).map_err(|_| PlanError::KappaNotInDatabase {
            kappa: req.kappa,
            known: self.db.time_scales().to_vec(),
        })?;
        let (from_state, from_demo) = self.check(&req.from)?;
        let (to_state, to_demo) = self.check(&req.to)?;
        let levels: Vec<usize> = match req.level {
            LevelChoice::Auto => (1..=self.db.level_count()).rev().collect(),
            LevelChoice::Number(n) if n >= 1 && n <= self.db.level_count() => vec![n],
            LevelChoice::Number(n) => {
                return Err(PlanError::NoSuchLevel { level: n, levels: self.db.level_count() })
            }
        };
        let threshold = self.db.parameters().split_threshold;
        let mut tried = Vec::new();
        let mut found = None;
        // Why the deepest level tried gave no plan: the reason a refusal names.
        let mut refused: Option<String> = None;
        for &l in &levels {
            tried.push(l);
            let level = self.db.level(l).expect("level in range");
            let start = Self::node_on(&level, &req.from, &from_state, from_demo)?;
            let goal = Self::node_on(&level, &req.to, &to_state, to_demo)?;
            let why = match self.search.shortest_path(&level, start, goal) {
                Some(path) => match unsupported(&level, &path.nodes, threshold) {
                    None => {
                        found = Some((l, path));
                        break;
                    }
                    Some(why) => {
                        // The most probable path (least Σ −log P_kl, eq. 18) crosses a node too wide, but
                        // a less probable one through resolved nodes only can remain (in a build stopped
                        // at `max_levels`: a demonstration's own movement beside another's unresolved
                        // shortcut). Plan the most probable supported path, so that a refusal means the
                        // level has none; the reason names the wide node of the most probable one.
                        let resolved = |k: usize| level.node(k).mean_distance() <= threshold;
                        match self.search.shortest_path_through(&level, start, goal, resolved) {
                            Some(path) if path.nodes.len() >= 2 => {
                                found = Some((l, path));
                                break;
                            }
                            _ => why,
                        }
                    }
                },
                None => format!("level {l} has no path between their nodes"),
            };
            refused.get_or_insert(why);
        }
        let Some((level_number, path)) = found else {
            let (from, to) = (req.from.describe(), req.to.describe());
            let mut reason = refused.unwrap_or_default();
            return Err(match req.level {
                LevelChoice::Auto => {
                    if tried.len() > 1 {
                        reason += &format!(", nor has any coarser level (tried {tried:?})");
                    }
                    PlanError::NoPath { from, to, deepest: tried[0], reason }
                }
                LevelChoice::Number(level) => PlanError::NoPathOnLevel { from, to, level, reason },
            });
        };
        let level = self.db.level(level_number).expect("level in range");
        let names = |idx: &[u32]| -> Vec<String> {
            idx.iter().map(|&d| self.db.demonstrations()[d as usize].name.clone()).collect()
        };
        let nodes: Vec<PathNode> = path
            .nodes
            .iter()
            .map(|&i| {
                let n = level.node(i);
                PathNode { index: i, id: n.id().0, demonstrations: names(n.demonstrations()) }
            })
            .collect();
        let kappas: Vec<(usize, f64)> = if req.all_kappas {
            self.db.time_scales().iter().copied().enumerate().collect()
        } else {
            vec![(kappa_index, self.db.time_scales()[kappa_index])]
        };
        let kappa_indices: Vec<usize> = kappas.iter().map(|&(k, _)| k).collect();
        let (sequence, demonstrations, switches) = match self.synthesis {
            Synthesis::NodeMeans => {
                let (demonstrations, mut switches) = follow(&nodes, &req.from, &req.to);
                let sequence =
                    node_means(&level, &path.nodes, &from_state, &to_state, &kappa_indices, kappa_index);
                for w in &mut switches {
                    w.time_s = sequence[w.at + 1].time_s;
                }
                (sequence, demonstrations, switches)
            }
            Synthesis::DemonstrationSegments => {
                let samples =
                    self.samples.as_ref().map_err(|why| PlanError::SamplesUnavailable(why.clone()))?;
                let anchor = |e: &Endpoint, d: Option<usize>| match e {
                    Endpoint::Start(_) => d.map(Anchor::First),
                    Endpoint::Final(_) => d.map(Anchor::Last),
                    Endpoint::Q(_) => None,
                };
                let (from, to) = (anchor(&req.from, from_demo), anchor(&req.to, to_demo));
                let stretches = samples.cover(&level, &path.nodes, from, to).ok_or_else(|| {
                    PlanError::Synthesis(format!(
                        "no demonstration passes the path's nodes {:?} on level {level_number} in turn",
                        path.nodes
                    ))
                })?;
                let (sequence, times) =
                    samples.sequence(&stretches, from, to, &from_state, &to_state, &kappa_indices, req.kappa);
                let name =
                    |s: &crate::segments::Stretch| self.db.demonstrations()[s.demonstration()].name.clone();
                let mut order: Vec<String> = Vec::new();
                for s in &stretches {
                    if !order.contains(&name(s)) {
                        order.push(name(s));
                    }
                }
                let switches = stretches
                    .windows(2)
                    .zip(times)
                    .map(|(w, time_s)| Switch { at: w[1].at, from: name(&w[0]), to: name(&w[1]), time_s })
                    .collect();
                (sequence, order, switches)
            }
        };
        let kappa_values: Vec<f64> = kappas.iter().map(|&(_, k)| k).collect();
        let synthesized = synthesize(&sequence, req.kappa, &kappa_values)
            .map_err(|e| PlanError::Synthesis(e.to_string()))?;
        Ok(Plan {
            name: req
                .name
                .clone()
                .unwrap_or_else(|| format!("synth-{}-{}", req.from.short(), req.to.short())),
            level: level_number,
            levels_tried: tried,
            kappa: req.kappa,
            path: nodes,
            log_probability: -path.cost,
            demonstrations,
            switches,
            synthesis: self.synthesis,
            sequence,
            synthesized,
        })
    }
}

/// Why `path` on `level` is not a movement the demonstrations support, or `None` if it is.
///
/// The acceptance criterion: every node of the path must be resolved as finely as the database resolves the
/// demonstrations themselves, d_k (eq. 17) ≤ the build's split threshold, the spread below which a node is
/// not split. A node above it merges states the demonstrations keep apart (a coarse level's node spanning
/// two corridors), so a path through it would join movements no demonstration joins. A path of one node is
/// no movement at all (start and goal inside one node). Consecutive nodes need no test of their own: the
/// search only follows transitions a demonstration made (eq. 18). A level whose most probable path fails
/// on a wide node is searched again through the nodes that pass ([`Search::shortest_path_through`]).
pub fn unsupported(level: &Level<'_>, path: &[usize], threshold: f64) -> Option<String> {
    let l = level.number();
    if path.len() < 2 {
        return Some(format!(
            "on level {l} start and goal fall in one node ({}): that is no movement",
            path.first().map_or(String::from("none"), |&i| level.node(i).id().0.to_string())
        ));
    }
    path.iter().map(|&i| level.node(i)).find(|n| n.mean_distance() > threshold).map(|n| {
        format!(
            "the path on level {l} passes node {} whose spread d_k = {:.3} exceeds the split threshold {threshold} \
             (the demonstrations are not resolved there)",
            n.id().0,
            n.mean_distance()
        )
    })
}

/// Eq. 19 — (x̄_i, τ̄_i) of every node of the path at the centre of its visit, t_i = t_{i-1} +
/// (t_d(i-1) + t_d(i)) / 2 — between the exact ends: the start state at t = 0, where a demonstration enters
/// the first node (t_1 = t_d(1) / 2), and the goal state where it leaves the last one (t_n + t_d(n) / 2),
/// each with its node's mean torque. Torques at the build's κ indices `kappas`, durations (and so times) at
/// `kappa_index`. A path along one demonstration of the default scenario timed with its ends in place of
/// the first and last means (at t_1 = 0) came out 2.10 s against the demonstration's 2.44 s, its start and
/// end squeezed; timed so, 2.49 s.
fn node_means(
    level: &Level<'_>,
    path: &[usize],
    from_state: &[f64],
    to_state: &[f64],
    kappas: &[usize],
    kappa_index: usize,
) -> Vec<SequencePoint> {
    let torques = |i: usize| -> Vec<Vec<f64>> {
        let node = level.node(path[i]);
        kappas.iter().map(|&k| node.mean_torque_at(k).to_vec()).collect()
    };
    let duration = |i: usize| level.node(path[i]).mean_duration_s_at(kappa_index);
    let last = path.len() - 1;
    let mut sequence = Vec::with_capacity(path.len() + 2);
    sequence.push(SequencePoint { state: from_state.to_vec(), torques: torques(0), time_s: 0.0 });
    let mut t = 0.5 * duration(0);
    for (i, &idx) in path.iter().enumerate() {
        if i > 0 {
            t += 0.5 * (duration(i - 1) + duration(i));
        }
        sequence.push(SequencePoint {
            state: level.node(idx).representative(),
            torques: torques(i),
            time_s: t,
        });
    }
    sequence.push(SequencePoint {
        state: to_state.to_vec(),
        torques: torques(last),
        time_s: t + 0.5 * duration(last),
    });
    sequence
}

/// Which demonstrations the path follows and where it switches (with [`Synthesis::NodeMeans`]): stay on the current demonstration while
/// the nodes are visited by it; at a node it does not visit, switch to one that does (preferring the goal's
/// demonstration).
fn follow(nodes: &[PathNode], from: &Endpoint, to: &Endpoint) -> (Vec<String>, Vec<Switch>) {
    let goal_demo = match to {
        Endpoint::Start(n) | Endpoint::Final(n) => Some(n.clone()),
        Endpoint::Q(_) => None,
    };
    let pick = |n: &PathNode| -> Option<String> {
        goal_demo
            .clone()
            .filter(|g| n.demonstrations.contains(g))
            .or_else(|| n.demonstrations.first().cloned())
    };
    let mut current = match from {
        Endpoint::Start(n) | Endpoint::Final(n) => Some(n.clone()),
        Endpoint::Q(_) => nodes.first().and_then(pick),
    };
    let mut order: Vec<String> = current.iter().cloned().collect();
    let mut switches = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        if current.as_ref().is_some_and(|c| n.demonstrations.contains(c)) {
            continue;
        }
        if let Some(next) = pick(n) {
            if let Some(c) = &current {
                switches.push(Switch { at: i, from: c.clone(), to: next.clone(), time_s: 0.0 });
            }
            if !order.contains(&next) {
                order.push(next.clone());
            }
            current = Some(next);
        }
    }
    (order, switches)
}
