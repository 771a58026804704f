//! The planner's search and acceptance (paper section III-B) on synthetic libraries built with the real
//! motion-database build, in process: unit tests on libraries whose geometry is known, and seeded property
//! tests over many random libraries of 2-7 joint reaches.
//!
//! What is checked of every accepted plan: the path goes only through connected nodes (each consecutive
//! pair an edge of the transition graph of the plan's level, eq. 18), every node passes the spread
//! criterion (d_k of eq. 17 within the build's split threshold), no supported path is more probable
//! (Bellman-Ford over the resolved nodes), the level is the deepest one whose plan is accepted (planning at
//! each explicit level), and the synthesized movement runs from the start to the goal. What is checked of
//! every refusal: `no_path`, naming the deepest level tried and a reason that an independent look at that
//! level confirms (one node, not connected, or a node too wide), and that level has no supported path at
//! all (breadth-first over the resolved nodes).

use std::collections::VecDeque;

use motion_db::synthetic::SplitMix64;
use motion_db::{BuildParameters, Demonstration, Level, MotionDatabase, MotionLibrary, TorqueTrajectory};
use planner::plan::unsupported;
use planner::search::Search;
use planner::{PlanError, Planner};
use primitives::{Cmp, CmpRunner};
use protocol::msg::planner::{Endpoint, LevelChoice, Plan, PlanRequest, Synthesis};

const DT: f64 = 0.01;
const KAPPAS: [f64; 2] = [1.0, 2.0];

/// One segment of a reach: from `from` to `to` at rest at both ends, minimum-jerk in time along the
/// path `from + (to − from) s + bend sin(π s)` (straight for a zero bend).
struct Segment<'a> {
    from: &'a [f64],
    to: &'a [f64],
    bend: &'a [f64],
}

/// A demonstration along `segments` (each starting where the previous one ended), sampled every `DT` as
/// eq. 16's states. Every segment's first and last samples are its ends exactly, at zero velocity, so that
/// two demonstrations through the same waypoint hold an identical sample there (the same node on every
/// level) and two that run the same segment hold identical samples all along it. At every waypoint the
/// demonstration rests `hold` more samples (as a taught one keeps 0.1 s of rest at its ends): identical
/// samples, which the build cannot split.
fn demonstration(name: &str, segments: &[Segment<'_>], hold: usize) -> Demonstration {
    let d = segments[0].from.len();
    let mut states = Vec::new();
    let rest = |states: &mut Vec<f64>, q: &[f64]| {
        for _ in 0..hold {
            states.extend(q.iter().flat_map(|&x| [x, 0.0]));
        }
    };
    rest(&mut states, segments[0].from);
    for (k, seg) in segments.iter().enumerate() {
        let span = seg.from.iter().zip(seg.to).map(|(a, b)| (b - a).abs()).fold(0.0, f64::max);
        let bend = seg.bend.iter().fold(0.0f64, |m, c| m.max(c.abs()));
        let duration = 0.6 + 0.8 * (span + bend);
        let steps = (duration / DT).round() as usize;
        for i in usize::from(k > 0)..=steps {
            if i == 0 || i == steps {
                let end = if i == 0 { seg.from } else { seg.to };
                states.extend(end.iter().flat_map(|&q| [q, 0.0]));
                continue;
            }
            let u = i as f64 / steps as f64;
            let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
            let sd = 30.0 * u * u * (1.0 - u) * (1.0 - u) / duration;
            let (sin, cos) = (std::f64::consts::PI * s).sin_cos();
            for j in 0..d {
                let delta = seg.to[j] - seg.from[j];
                let q = seg.from[j] + delta * s + seg.bend[j] * sin;
                let qd = (delta + seg.bend[j] * std::f64::consts::PI * cos) * sd;
                states.extend([q, qd]);
            }
        }
        rest(&mut states, seg.to);
    }
    let n = states.len() / (2 * d);
    let torques = KAPPAS
        .iter()
        .map(|&kappa| TorqueTrajectory {
            time_scale: kappa,
            torques: (0..n)
                .flat_map(|i| {
                    let x = &states[2 * d * i..2 * d * (i + 1)];
                    (0..d).map(move |j| {
                        5.0 / (j + 1) as f64 * (x[2 * j] + 0.3 * x[2 * ((j + 1) % d)]).sin()
                            + 0.8 * x[2 * j + 1] / kappa
                    })
                })
                .collect(),
        })
        .collect();
    Demonstration {
        name: name.into(),
        states,
        phases: (0..n).map(|i| (-2.0 * i as f64 / (n - 1) as f64).exp()).collect(),
        torques,
    }
}

/// A demonstration through `waypoints`, straight between them.
fn straight(name: &str, waypoints: &[Vec<f64>]) -> Demonstration {
    let zero = vec![0.0; waypoints[0].len()];
    let segments: Vec<Segment<'_>> =
        waypoints.windows(2).map(|w| Segment { from: &w[0], to: &w[1], bend: &zero }).collect();
    demonstration(name, &segments, 0)
}

/// The planner over the database built (with `parameters`) from `demos`, each demonstration's ends being
/// its own first and last samples.
fn planner_with(demos: Vec<Demonstration>, parameters: &BuildParameters) -> Planner {
    let db = MotionDatabase::build(&MotionLibrary::new(demos.clone()).unwrap(), parameters).unwrap();
    Planner::new(db, demos, None)
}

fn planner(demos: Vec<Demonstration>) -> Planner {
    planner_with(demos, &BuildParameters::default())
}

fn request(from: Endpoint, to: Endpoint, level: LevelChoice) -> PlanRequest {
    PlanRequest { from, to, kappa: 1.0, level, all_kappas: false, name: None, store: false }
}

fn start(name: &str) -> Endpoint {
    Endpoint::Start(name.into())
}

fn last(name: &str) -> Endpoint {
    Endpoint::Final(name.into())
}

/// The node of `level` an endpoint resolves to, found through the database's own queries (the same rule
/// as the planner's: a demonstration's first/last sample, or the nearest node at rest).
fn endpoint_node(p: &Planner, level: &Level<'_>, e: &Endpoint) -> usize {
    match e {
        Endpoint::Start(n) => level.start_node(p.db.demonstration_index(n).unwrap()).unwrap(),
        Endpoint::Final(n) => level.final_node(p.db.demonstration_index(n).unwrap()).unwrap(),
        Endpoint::Q(q) => {
            let state: Vec<f64> = q.iter().flat_map(|&x| [x, 0.0]).collect();
            level.nearest_node(&state).unwrap().index
        }
    }
}

/// The endpoint's exact joint positions.
fn endpoint_q(p: &Planner, e: &Endpoint) -> Vec<f64> {
    let state = match e {
        Endpoint::Start(n) => p.ends[n].start.clone(),
        Endpoint::Final(n) => p.ends[n].last.clone(),
        Endpoint::Q(q) => return q.clone(),
    };
    state.iter().step_by(2).copied().collect()
}

/// Whether `goal` can be reached from `start` over the level's edges through nodes that `pass`
/// (breadth-first, self-loops and all): the reference for the search and for the acceptance.
fn reachable_through(level: &Level<'_>, start: usize, goal: usize, pass: impl Fn(usize) -> bool) -> bool {
    if !pass(start) {
        return false;
    }
    let mut seen = vec![false; level.node_count()];
    let mut queue = VecDeque::from([start]);
    seen[start] = true;
    while let Some(k) = queue.pop_front() {
        if k == goal {
            return true;
        }
        for t in level.transitions(k) {
            if !seen[t.to] && pass(t.to) {
                seen[t.to] = true;
                queue.push_back(t.to);
            }
        }
    }
    false
}

fn reachable(level: &Level<'_>, start: usize, goal: usize) -> bool {
    reachable_through(level, start, goal, |_| true)
}

/// Whether `level` has a path the acceptance supports from `start` to `goal`: at least two nodes, each
/// with d_k within `threshold`.
fn supported_path_exists(level: &Level<'_>, start: usize, goal: usize, threshold: f64) -> bool {
    start != goal && reachable_through(level, start, goal, |k| level.node(k).mean_distance() <= threshold)
}

/// Least Σ −log P_kl from `start` to every node through nodes that `pass` (Bellman-Ford): the reference
/// for the search's optimality.
fn least_costs_through(level: &Level<'_>, start: usize, pass: impl Fn(usize) -> bool) -> Vec<f64> {
    let n = level.node_count();
    let mut cost = vec![f64::INFINITY; n];
    cost[start] = 0.0;
    for _ in 0..n {
        let mut changed = false;
        for k in 0..n {
            if !cost[k].is_finite() {
                continue;
            }
            for t in level.transitions(k).filter(|t| pass(t.to)) {
                let c = cost[k] - t.probability.ln();
                if c < cost[t.to] {
                    cost[t.to] = c;
                    changed = true;
                }
            }
        }
        if !changed {
            break;
        }
    }
    cost
}

/// Asserts that the path's consecutive nodes are distinct and each pair an edge of `level`, and returns
/// Σ log P along it.
fn assert_edges(level: &Level<'_>, path: &[usize], context: &str) -> f64 {
    path.windows(2)
        .map(|w| {
            assert_ne!(w[0], w[1], "{context}: a self-loop on the path {path:?}");
            let edge = level.transitions(w[0]).find(|t| t.to == w[1]);
            let edge = edge.unwrap_or_else(|| {
                panic!("{context}: {} → {} is no edge of level {}", w[0], w[1], level.number())
            });
            assert!(edge.probability > 0.0, "{context}: edge {} → {} of P = 0", w[0], w[1]);
            edge.probability.ln()
        })
        .sum()
}

/// Every property of an accepted plan of `req` (see the module documentation).
fn check_accepted(p: &mut Planner, req: &PlanRequest, plan: &Plan, context: &str) {
    let threshold = p.db.parameters().split_threshold;
    let deepest = p.db.level_count();
    let level = p.db.level(plan.level).unwrap();
    let path: Vec<usize> = plan.path.iter().map(|n| n.index).collect();
    assert!(path.len() >= 2, "{context}: an accepted path of {} node(s)", path.len());
    assert_eq!(path[0], endpoint_node(p, &level, &req.from), "{context}: the path leaves the start's node");
    assert_eq!(
        *path.last().unwrap(),
        endpoint_node(p, &level, &req.to),
        "{context}: it misses the goal's node"
    );
    let log_p = assert_edges(&level, &path, context);
    assert!(
        (log_p - plan.log_probability).abs() < 1e-9,
        "{context}: log P {log_p} vs {}",
        plan.log_probability
    );
    // The most probable supported path: no path between the two nodes through resolved nodes costs less
    // (eq. 18's −log P).
    let resolved = |k: usize| level.node(k).mean_distance() <= threshold;
    let least = least_costs_through(&level, path[0], resolved)[*path.last().unwrap()];
    assert!(
        -plan.log_probability <= least + 1e-9,
        "{context}: cost {} > least {least}",
        -plan.log_probability
    );
    for n in &plan.path {
        let node = level.node(n.index);
        assert!(
            node.mean_distance() <= threshold,
            "{context}: node {} has d_k = {}",
            n.id,
            node.mean_distance()
        );
        assert_eq!(n.id, node.id().0, "{context}");
        let names: Vec<String> =
            node.demonstrations().iter().map(|&d| p.db.demonstrations()[d as usize].name.clone()).collect();
        assert_eq!(n.demonstrations, names, "{context}: node {}", n.id);
    }
    assert_eq!(unsupported(&level, &path, threshold), None, "{context}");
    // Node means: a switch goes to a demonstration visiting the node, away from one that does not.
    // Demonstration segments: a switch blends across a node both demonstrations visit.
    for s in &plan.switches {
        let at = &plan.path[s.at].demonstrations;
        let ok = match plan.synthesis {
            Synthesis::NodeMeans => at.contains(&s.to) && !at.contains(&s.from),
            Synthesis::DemonstrationSegments => at.contains(&s.to) && at.contains(&s.from),
        };
        assert!(ok, "{context}: switch {s:?} at {at:?} ({:?})", plan.synthesis);
    }

    // The level: under `auto` the deepest whose plan is accepted; every deeper level refuses on its own.
    let expected_tried: Vec<usize> = match req.level {
        LevelChoice::Auto => (plan.level..=deepest).rev().collect(),
        LevelChoice::Number(n) => vec![n],
    };
    assert_eq!(plan.levels_tried, expected_tried, "{context}");
    if req.level == LevelChoice::Auto {
        for l in plan.level + 1..=deepest {
            let e = p.plan(&PlanRequest { level: LevelChoice::Number(l), ..req.clone() }).unwrap_err();
            assert!(
                matches!(e, PlanError::NoPathOnLevel { level, .. } if level == l),
                "{context}: level {l}: {e}"
            );
            check_reason(p, req, l, &e, context);
        }
        let explicit =
            p.plan(&PlanRequest { level: LevelChoice::Number(plan.level), ..req.clone() }).unwrap();
        assert_eq!(explicit.path, plan.path, "{context}: level {} asked for by number", plan.level);
        assert_eq!(explicit.log_probability, plan.log_probability, "{context}");
    }

    // The movement: eq. 19's sequence from the exact start to the exact goal, times increasing, and the
    // synthesized CMP run at κ from the start's joint positions to near the goal's.
    let (q_start, q_goal) = (endpoint_q(p, &req.from), endpoint_q(p, &req.to));
    let q_of = |state: &[f64]| -> Vec<f64> { state.iter().step_by(2).copied().collect() };
    assert_eq!(q_of(&plan.sequence[0].state), q_start, "{context}");
    assert_eq!(q_of(&plan.sequence.last().unwrap().state), q_goal, "{context}");
    assert!(plan.sequence.windows(2).all(|w| w[1].time_s > w[0].time_s), "{context}: times do not increase");
    let cmp = Cmp::from_json(&plan.synthesized.cmp.to_string()).unwrap();
    let mut runner = CmpRunner::new(&cmp, req.kappa).unwrap();
    let start_error = max_abs_difference(runner.position(), &q_start);
    assert!(start_error < 1e-9, "{context}: the movement starts {start_error} rad off the start");
    let dt = 0.002;
    while !runner.is_finished() {
        runner.step(&cmp, dt).unwrap();
    }
    let end_error = max_abs_difference(runner.position(), &q_goal);
    // At κτ the movement is where the kinematic DMP's fit put it (its report covers the last sample; the
    // runner's 2 ms steps add ≤ 1e-4), that fit is within FIT_TOLERANCE, and the DMP's goal g (eq. 3) is
    // the exact goal.
    let fit = plan.synthesized.kinematic_fit.worst_max_error();
    assert!(fit < FIT_TOLERANCE, "{context}: the kinematic fit is {fit} rad off its data");
    assert!(
        end_error <= fit + 1e-4,
        "{context}: the movement ends {end_error} rad off the goal, its fit {fit}"
    );
    assert_eq!(cmp.kinematic().goal(), q_goal.as_slice(), "{context}: the DMP's goal g");
}

/// Bound on the kinematic DMP's reproduction error [rad] (its fit report). The synthesized CMP has the
/// primitives' default 50 basis functions whatever its length: short plans reproduce to < 1 mrad, the
/// longest here (5-8.5 s, 50-90 nodes through rests) to 38-47 mrad.
const FIT_TOLERANCE: f64 = 0.08;

/// Both syntheses, the default first: every test of an accepted plan holds for both.
const SYNTHESES: [Synthesis; 2] = [Synthesis::DemonstrationSegments, Synthesis::NodeMeans];

/// A plan from the start of `d` to its end that never leaves it, synthesized from the demonstrations'
/// segments, is `d` as the database holds it: every sample's state and torque (at the plan's κ, or at
/// every κ) bit for bit, sample i at i Δ κ.
fn assert_reproduces(plan: &Plan, req: &PlanRequest, d: &Demonstration, dt: f64, context: &str) {
    assert_eq!(plan.synthesis, Synthesis::DemonstrationSegments, "{context}");
    assert!(plan.switches.is_empty(), "{context}: {:?}", plan.switches);
    let n = d.phases.len();
    let dim = d.states.len() / n;
    let kappas: Vec<f64> = if req.all_kappas { KAPPAS.to_vec() } else { vec![req.kappa] };
    assert_eq!(plan.sequence.len(), n, "{context}: the sequence against the demonstration's samples");
    for (i, point) in plan.sequence.iter().enumerate() {
        assert_eq!(point.state, d.states[i * dim..(i + 1) * dim], "{context}: sample {i}");
        assert_eq!(point.torques.len(), kappas.len(), "{context}");
        for (torques, &kappa) in point.torques.iter().zip(&kappas) {
            let learned = d.torques.iter().find(|t| t.time_scale == kappa).unwrap();
            assert_eq!(
                torques[..],
                learned.torques[i * dim / 2..(i + 1) * dim / 2],
                "{context}: τ at κ = {kappa}"
            );
        }
        let t = i as f64 * dt * req.kappa;
        assert!((point.time_s - t).abs() <= 1e-9 * (1.0 + t), "{context}: sample {i} at {} s", point.time_s);
    }
}

fn max_abs_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// The refusal of `req` on `level` names the reason an independent look at that level gives: start and
/// goal in one node, no path between their nodes, or a path the search finds through a node wider than
/// the split threshold.
fn check_reason(p: &Planner, req: &PlanRequest, level: usize, e: &PlanError, context: &str) {
    let text = e.to_string();
    let l = p.db.level(level).unwrap();
    let (s, g) = (endpoint_node(p, &l, &req.from), endpoint_node(p, &l, &req.to));
    let expected = if s == g {
        "fall in one node"
    } else if !reachable(&l, s, g) {
        "has no path between their nodes"
    } else {
        "exceeds the split threshold"
    };
    assert!(text.contains(&format!("level {level}")), "{context}: {text}");
    assert!(text.contains(expected), "{context}: level {level} should say {expected:?}: {text}");
    // A refusal means the level has no supported path at all, not only that its most probable one is not.
    let threshold = p.db.parameters().split_threshold;
    assert!(
        !supported_path_exists(&l, s, g, threshold),
        "{context}: level {level} has a supported path: {text}"
    );
}

// ---------------------------------------------------------------------------------------------------------
// Unit tests on libraries of known geometry.

/// Two 4-joint demonstrations that run the same stretch `p → r` (waypoints at rest, the same segment)
/// from different starts to different goals.
fn overlapping() -> Planner {
    let (a, c) = (vec![-0.9, 0.4, 0.2, -0.3], vec![-0.6, -0.8, 0.5, 0.4]);
    let (p, r) = (vec![0.0, 0.0, 0.0, 0.0], vec![0.5, 0.3, -0.2, 0.1]);
    let (b, d) = (vec![1.1, 0.9, 0.3, -0.5], vec![0.9, -0.4, -0.9, 0.8]);
    planner(vec![straight("a", &[a, p.clone(), r.clone(), b]), straight("c", &[c, p, r, d])])
}

#[test]
fn overlapping_demonstrations_plan_at_the_deepest_level_through_edges_and_switch() {
    let mut p = overlapping();
    let deepest = p.db.level_count();
    for synthesis in SYNTHESES {
        p.synthesis = synthesis;
        for (from, to, first) in [("a", "c", "a"), ("c", "a", "c")] {
            let context = format!("{from} → {to} ({synthesis:?})");
            let req = request(start(from), last(to), LevelChoice::Auto);
            let plan = p.plan(&req).unwrap_or_else(|e| panic!("{context}: {e}"));
            assert_eq!(plan.synthesis, synthesis);
            assert_eq!(plan.level, deepest, "a fully built tree connects them at its deepest level");
            assert_eq!(plan.levels_tried, [deepest]);
            assert_eq!(
                plan.switches.len(),
                1,
                "{context}: one switch, on the shared stretch: {:?}",
                plan.switches
            );
            assert_eq!(plan.demonstrations, [first, to]);
            check_accepted(&mut p, &req, &plan, &context);
        }
    }
}

#[test]
fn a_path_along_one_demonstration_is_that_demonstration_sample_for_sample() {
    let (a, c) = (vec![-0.9, 0.4, 0.2, -0.3], vec![-0.6, -0.8, 0.5, 0.4]);
    let (q, r) = (vec![0.0, 0.0, 0.0, 0.0], vec![0.5, 0.3, -0.2, 0.1]);
    let (b, d) = (vec![1.1, 0.9, 0.3, -0.5], vec![0.9, -0.4, -0.9, 0.8]);
    let demos = vec![straight("a", &[a, q.clone(), r.clone(), b]), straight("c", &[c, q, r, d])];
    let mut p = planner(demos.clone());
    for demo in &demos {
        for (kappa, all_kappas) in [(1.0, false), (2.0, false), (2.0, true)] {
            let context = format!("{} at κ = {kappa} (all κ: {all_kappas})", demo.name);
            let req = PlanRequest {
                kappa,
                all_kappas,
                ..request(start(&demo.name), last(&demo.name), LevelChoice::Auto)
            };
            let plan = p.plan(&req).unwrap_or_else(|e| panic!("{context}: {e}"));
            assert_reproduces(&plan, &req, demo, DT, &context);
            check_accepted(&mut p, &req, &plan, &context);
        }
    }
}

/// Samples that are not the build's (a demonstration's torques learned again after it) make the synthesis
/// from demonstration segments `unavailable`, saying why, and leave node means planning.
#[test]
fn samples_that_are_not_the_builds_are_refused_by_the_segments_and_node_means_still_plan() {
    let (a, c) = (vec![-0.9, 0.4, 0.2, -0.3], vec![-0.6, -0.8, 0.5, 0.4]);
    let (q, r) = (vec![0.0, 0.0, 0.0, 0.0], vec![0.5, 0.3, -0.2, 0.1]);
    let (b, d) = (vec![1.1, 0.9, 0.3, -0.5], vec![0.9, -0.4, -0.9, 0.8]);
    let demos = vec![straight("a", &[a, q.clone(), r.clone(), b]), straight("c", &[c, q, r, d])];
    let db = MotionDatabase::build(&MotionLibrary::new(demos.clone()).unwrap(), &BuildParameters::default())
        .unwrap();
    let mut relearned = demos.clone();
    for t in &mut relearned[1].torques[1].torques {
        *t *= 1.01;
    }
    let mut p = Planner::new(db, relearned, None);
    let why = p.samples_unavailable().expect("torques changed since the build").to_string();
    assert!(why.contains("torque") && why.contains("κ = 2"), "{why}");
    let req = request(start("a"), last("c"), LevelChoice::Auto);
    let e = p.plan(&req).unwrap_err();
    assert_eq!(e.kind(), "unavailable", "{e}");
    assert!(e.to_string().contains(&why), "{e}");
    p.synthesis = Synthesis::NodeMeans;
    let plan = p.plan(&req).unwrap();
    check_accepted(&mut p, &req, &plan, "node means over changed samples");

    // A demonstration of the build whose samples are not given at all.
    let db = MotionDatabase::build(&MotionLibrary::new(demos.clone()).unwrap(), &BuildParameters::default())
        .unwrap();
    let p = Planner::new(db, demos[..1].to_vec(), None);
    let why = p.samples_unavailable().expect("c's samples missing");
    assert!(why.contains("c is in the build"), "{why}");
}

#[test]
fn reaches_crossing_at_an_angle_connect_where_they_share_a_node() {
    // As motion-db's crossing test: velocities 0.28 rad/s apart mid-movement, one node at s = 0.125 s.
    let mut p = planner(vec![
        straight("a", &[vec![-0.5, -0.075], vec![0.5, 0.075]]),
        straight("b", &[vec![-0.5, 0.075], vec![0.5, -0.075]]),
    ]);
    let req = request(start("a"), last("b"), LevelChoice::Auto);
    let plan = p.plan(&req).unwrap();
    assert_eq!(plan.level, p.db.level_count());
    assert_eq!(plan.switches.len(), 1, "{:?}", plan.switches);
    check_accepted(&mut p, &req, &plan, "a → b");
}

/// Two 3-joint demonstrations 3 rad apart in every joint.
fn disjoint() -> Planner {
    let far = |q: &[f64]| q.iter().map(|x| x + 3.0).collect::<Vec<f64>>();
    let (a0, a1, a2) = (vec![-0.4, 0.2, 0.0], vec![0.0, 0.0, 0.3], vec![0.4, -0.3, 0.1]);
    planner(vec![
        straight("a", &[a0.clone(), a1.clone(), a2.clone()]),
        straight("b", &[far(&a2), far(&a1), far(&a0)]),
    ])
}

#[test]
fn disjoint_corridors_are_no_path_naming_the_reason_and_the_deepest_level() {
    let mut p = disjoint();
    let deepest = p.db.level_count();
    assert!(deepest > 2, "the build splits the corridors over several levels");
    let q_a = endpoint_q(&p, &start("a"));
    let q_b = endpoint_q(&p, &last("b"));
    for (from, to) in [
        (start("a"), last("b")),
        (start("b"), last("a")),
        (last("a"), start("b")),
        (Endpoint::Q(q_a), Endpoint::Q(q_b)),
    ] {
        let req = request(from.clone(), to.clone(), LevelChoice::Auto);
        let e = p.plan(&req).unwrap_err();
        assert_eq!(e.kind(), "no_path", "{e}");
        let PlanError::NoPath { deepest: named, ref reason, .. } = e else { panic!("{e:?}") };
        assert_eq!(named, deepest, "{e}");
        assert!(reason.contains(&format!("level {deepest} has no path between their nodes")), "{e}");
        let all: Vec<usize> = (1..=deepest).rev().collect();
        assert!(reason.contains(&format!("nor has any coarser level (tried {all:?})")), "{e}");
        assert!(e.to_string().contains(&format!("deepest level tried: {deepest}")), "{e}");
        // Asked for by number, each level refuses with its own reason.
        for l in 1..=deepest {
            let e = p.plan(&request(from.clone(), to.clone(), LevelChoice::Number(l))).unwrap_err();
            assert!(matches!(e, PlanError::NoPathOnLevel { level, .. } if level == l), "{e}");
            assert_eq!(e.kind(), "no_path");
            check_reason(&p, &req, l, &e, &format!("{from:?} → {to:?}"));
        }
    }
    // Each corridor on its own is a movement.
    for name in ["a", "b"] {
        let req = request(start(name), last(name), LevelChoice::Auto);
        let plan = p.plan(&req).unwrap();
        assert!(plan.switches.is_empty());
        check_accepted(&mut p, &req, &plan, name);
    }
}

#[test]
fn auto_takes_the_deepest_accepted_level_and_an_explicit_level_is_kept() {
    let mut p = overlapping();
    let deepest = p.db.level_count();
    let auto = p.plan(&request(start("a"), last("c"), LevelChoice::Auto)).unwrap();
    assert_eq!((auto.level, auto.levels_tried.as_slice()), (deepest, [deepest].as_slice()));
    let mut accepted = Vec::new();
    for l in 1..=deepest {
        let req = request(start("a"), last("c"), LevelChoice::Number(l));
        match p.plan(&req) {
            Ok(plan) => {
                assert_eq!((plan.level, plan.levels_tried.as_slice()), (l, [l].as_slice()));
                check_accepted(&mut p, &req, &plan, &format!("level {l}"));
                accepted.push(l);
            }
            Err(e) => {
                assert!(matches!(e, PlanError::NoPathOnLevel { level, .. } if level == l), "{e}");
                check_reason(&p, &req, l, &e, &format!("level {l}"));
            }
        }
    }
    assert_eq!(accepted.last(), Some(&deepest), "{accepted:?}");
    assert!(!accepted.contains(&1), "the root is one node");
    assert!(accepted.len() < deepest, "the coarse levels refuse: {accepted:?}");
}

#[test]
fn a_one_node_path_between_different_endpoints_is_refused() {
    let mut p = overlapping();
    let deepest = p.db.level_count();
    // Two configurations 1 mrad apart at a's goal: different endpoints, one node on every level.
    let goal = endpoint_q(&p, &last("a"));
    let near: Vec<f64> = goal.iter().map(|q| q + 1e-3).collect();
    for l in 1..=deepest {
        let level = p.db.level(l).unwrap();
        let state = |q: &[f64]| q.iter().flat_map(|&x| [x, 0.0]).collect::<Vec<f64>>();
        let (i, j) = (level.nearest_node(&state(&goal)).unwrap(), level.nearest_node(&state(&near)).unwrap());
        assert_eq!(i.index, j.index, "level {l}");
        let why = unsupported(&level, &[i.index], p.db.parameters().split_threshold).expect("one node");
        assert!(why.contains("fall in one node"), "{why}");
    }
    let e = p.plan(&request(Endpoint::Q(goal.clone()), Endpoint::Q(near), LevelChoice::Auto)).unwrap_err();
    assert_eq!(e.kind(), "no_path");
    assert!(matches!(e, PlanError::NoPath { deepest: d, .. } if d == deepest), "{e}");
    assert!(e.to_string().contains(&format!("on level {deepest} start and goal fall in one node")), "{e}");
    // The root holds both demonstrations' ends: one node.
    let e = p.plan(&request(start("a"), last("c"), LevelChoice::Number(1))).unwrap_err();
    assert!(e.to_string().contains("on level 1 start and goal fall in one node"), "{e}");
    assert!(unsupported(&p.db.level(1).unwrap(), &[], 1.0).is_some(), "an empty path is no movement either");
}

#[test]
fn a_node_too_wide_is_refused() {
    let mut p = overlapping();
    let threshold = p.db.parameters().split_threshold;
    // Level 2: the root's two halves, both far wider than the threshold.
    let level = p.db.level(2).unwrap();
    assert_eq!(level.node_count(), 2);
    let wide: Vec<usize> = (0..2).filter(|&i| level.node(i).mean_distance() > threshold).collect();
    assert_eq!(wide, [0, 1]);
    let edge = (0..2).find_map(|k| level.transitions(k).find(|t| t.to != k).map(|t| [k, t.to])).unwrap();
    let why = unsupported(&level, &edge, threshold).expect("too wide");
    assert!(why.contains("exceeds the split threshold") && why.contains("on level 2"), "{why}");
    // The criterion is the threshold: the same path passes once the threshold covers both spreads.
    let widest = edge.iter().map(|&i| level.node(i).mean_distance()).fold(0.0, f64::max);
    assert_eq!(unsupported(&level, &edge, widest), None);
    // The split nodes are gone from the deepest level, where the plan passes.
    let wide_id = level.node_id(0);
    let plan = p.plan(&request(start("a"), last("c"), LevelChoice::Auto)).unwrap();
    let deepest = p.db.deepest_level();
    assert!(deepest.index_of(wide_id).is_none(), "a split node is not on the deepest level");
    let path: Vec<usize> = plan.path.iter().map(|n| n.index).collect();
    assert_eq!(unsupported(&deepest, &path, threshold), None);
    // A build capped at 3 levels keeps wide nodes on its deepest level: a path through them is refused.
    let mut capped = planner_with(
        vec![
            straight("a", &[vec![-0.9, 0.4], vec![0.0, 0.0], vec![0.5, 0.3]]),
            straight("c", &[vec![-0.6, -0.8], vec![0.0, 0.0], vec![0.9, -0.4]]),
        ],
        &BuildParameters { max_levels: 3, ..BuildParameters::default() },
    );
    assert_eq!(capped.db.level_count(), 3);
    let req = request(start("a"), last("c"), LevelChoice::Auto);
    let e = capped.plan(&req).unwrap_err();
    assert_eq!(e.kind(), "no_path");
    assert!(e.to_string().contains("exceeds the split threshold"), "{e}");
    assert!(matches!(e, PlanError::NoPath { deepest: 3, .. }), "{e}");
    check_reason(&capped, &req, 3, &e, "capped a → c");
}

/// 2 joints, built with at most 6 levels of the 7 its tree needs: `own` rests at `b` on its way from `a`
/// to `c`, `shortcut` goes from `a` to `c` directly (library 56 of the mixed property, rounded).
fn wide_shortcut() -> Planner {
    let (a, b, c) = (vec![-0.018, -1.083], vec![-0.403, -0.171], vec![-0.829, 0.853]);
    let (bend_ab, bend_ac, zero) = (vec![0.072, -0.112], vec![-0.065, -0.242], vec![0.0; 2]);
    let own = demonstration(
        "own",
        &[Segment { from: &a, to: &b, bend: &bend_ab }, Segment { from: &b, to: &c, bend: &zero }],
        5,
    );
    let shortcut = demonstration("shortcut", &[Segment { from: &a, to: &c, bend: &bend_ac }], 10);
    planner_with(vec![own, shortcut], &BuildParameters { max_levels: 6, ..BuildParameters::default() })
}

/// In a build stopped at `max_levels` the most probable path from a demonstration's start to its own
/// goal takes another demonstration's shortcut through a node wider than the split threshold, while its
/// own path passes only resolved nodes: the plan is the most probable supported path, not `no_path`.
#[test]
fn a_wide_shortcut_does_not_hide_a_supported_path() {
    let mut p = wide_shortcut();
    let threshold = p.db.parameters().split_threshold;
    let deepest = p.db.deepest_level();
    assert_eq!(deepest.number(), 6);
    assert!(
        deepest.nodes().any(|n| n.mean_distance() > threshold),
        "the capped build keeps wide nodes on its deepest level"
    );
    let req = request(start("own"), last("own"), LevelChoice::Auto);
    let (s, g) = (endpoint_node(&p, &deepest, &req.from), endpoint_node(&p, &deepest, &req.to));
    // What the case is: the most probable path is not supported, a less probable one is.
    let most_probable = Search::default().shortest_path(&deepest, s, g).unwrap();
    let why = unsupported(&deepest, &most_probable.nodes, threshold).expect("a wide node on the shortcut");
    assert!(why.contains("exceeds the split threshold"), "{why}");
    assert!(supported_path_exists(&deepest, s, g, threshold));
    let plan = p.plan(&req).unwrap_or_else(|e| panic!("a demonstration's own movement refused: {e}"));
    assert_eq!(plan.level, 6);
    assert!(-plan.log_probability > most_probable.cost, "the plan is the less probable, supported path");
    check_accepted(&mut p, &req, &plan, "own");
}

/// The search against references, on every level and every pair of nodes: the disjoint corridors (two
/// components) and the capped build of the wide shortcut (wide nodes), over all nodes and over the
/// resolved ones only.
#[test]
fn the_search_finds_the_most_probable_path_or_none_across_components() {
    let mut search = Search::default();
    for p in [disjoint(), wide_shortcut()] {
        let threshold = p.db.parameters().split_threshold;
        for level in p.db.levels() {
            let resolved = |k: usize| level.node(k).mean_distance() <= threshold;
            for only_resolved in [false, true] {
                let pass = |k: usize| !only_resolved || resolved(k);
                for s in 0..level.node_count() {
                    for (g, &least) in least_costs_through(&level, s, pass).iter().enumerate() {
                        let context =
                            format!("level {} {s} → {g} (resolved only: {only_resolved})", level.number());
                        let found = search.shortest_path_through(&level, s, g, pass);
                        if !only_resolved {
                            assert_eq!(found, search.shortest_path(&level, s, g), "{context}");
                        }
                        match found {
                            Some(path) => {
                                assert_eq!((path.nodes[0], *path.nodes.last().unwrap()), (s, g), "{context}");
                                assert!(path.nodes.iter().all(|&k| pass(k)), "{context}: {:?}", path.nodes);
                                let log_p = assert_edges(&level, &path.nodes, &context);
                                assert!((path.cost + log_p).abs() < 1e-9, "{context}");
                                assert!(
                                    (path.cost - least).abs() < 1e-9,
                                    "{context}: {} vs {least}",
                                    path.cost
                                );
                            }
                            None => {
                                assert!(
                                    !(pass(s) && reachable_through(&level, s, g, pass)),
                                    "{context}: reachable but not found"
                                );
                                assert!(least.is_infinite() || !pass(s) || !pass(g), "{context}");
                            }
                        }
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// Property tests: seeded random libraries.

/// Random libraries of the mixed property (each plans three requests per ordered pair of its
/// demonstrations, ≈ 30 plans in all, ≈ 45 ms in release) and of the disjoint one (≈ 15 ms each).
const CASES: u64 = 100;
const DISJOINT_CASES: u64 = 150;

fn uniform_vec(rng: &mut SplitMix64, d: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..d).map(|_| rng.uniform(lo, hi)).collect()
}

/// `count` configurations uniform in [lo, hi)^d, each at least `min` rad (Euclidean) from the others, so
/// that two of them at rest never fall in one deepest-level node (≈ 4 d_k ≤ 0.2 across).
fn points_apart(rng: &mut SplitMix64, d: usize, count: usize, lo: f64, hi: f64, min: f64) -> Vec<Vec<f64>> {
    let mut points: Vec<Vec<f64>> = Vec::new();
    while points.len() < count {
        let p = uniform_vec(rng, d, lo, hi);
        let distance = |o: &Vec<f64>| o.iter().zip(&p).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt();
        if points.iter().all(|o| distance(o) >= min) {
            points.push(p);
        }
    }
    points
}

/// A random library of 2-4 demonstrations of 2-7 joints over a few shared waypoints ("hubs", at least 0.6
/// rad apart): each demonstration runs 1-2 segments between distinct hubs, straight or bent (one bend per
/// pair of hubs, so that demonstrations between the same two hubs share the stretch, or run it in opposite
/// directions), resting 0-10 samples at each hub; some take an earlier route backwards; a few are free
/// straight reaches between two random configurations. Returns the demonstrations and each one's hubs
/// (empty for a free reach).
fn random_library(rng: &mut SplitMix64) -> (Vec<Demonstration>, Vec<Vec<usize>>) {
    let d = 2 + rng.below(6);
    let hub_count = 4 + rng.below(2);
    let hubs = points_apart(rng, d, hub_count, -1.2, 1.2, 0.6);
    let bends: Vec<Vec<Vec<f64>>> = (0..hub_count)
        .map(|_| {
            (0..hub_count)
                .map(|_| if rng.below(2) == 0 { vec![0.0; d] } else { uniform_vec(rng, d, -0.3, 0.3) })
                .collect()
        })
        .collect();
    let count = 2 + rng.below(3);
    let (mut demos, mut routes) = (Vec::new(), Vec::new());
    for k in 0..count {
        let name = format!("d{k}");
        if rng.below(4) == 0 {
            demos.push(straight(&name, &points_apart(rng, d, 2, -1.2, 1.2, 0.6)));
            routes.push(Vec::new());
            continue;
        }
        let hold = rng.below(11);
        let route = match routes.iter().rev().find(|r: &&Vec<usize>| !r.is_empty()) {
            Some(earlier) if rng.below(4) == 0 => earlier.iter().rev().copied().collect(),
            _ => {
                let mut route = vec![rng.below(hub_count)];
                for _ in 0..1 + rng.below(2) {
                    let next = loop {
                        let h = rng.below(hub_count);
                        if !route.contains(&h) {
                            break h;
                        }
                    };
                    route.push(next);
                }
                route
            }
        };
        // One bend per pair of hubs: a route and its reverse run one corridor in opposite directions.
        let segments: Vec<Segment<'_>> = route
            .windows(2)
            .map(|w| Segment {
                from: &hubs[w[0]],
                to: &hubs[w[1]],
                bend: &bends[w[0].min(w[1])][w[0].max(w[1])],
            })
            .collect();
        demos.push(demonstration(&name, &segments, hold));
        routes.push(route);
    }
    (demos, routes)
}

/// A random library whose demonstrations lie in boxes 3 rad apart in every joint (each within ±0.5 rad of
/// its box's centre, bends up to 0.2 rad): corridors at least 1.6 rad apart in every joint.
fn random_disjoint_library(rng: &mut SplitMix64) -> Vec<Demonstration> {
    let d = 2 + rng.below(6);
    let count = 2 + rng.below(3);
    (0..count)
        .map(|k| {
            let centre = 3.0 * k as f64 - 3.0;
            let count = 2 + rng.below(2);
            let points = points_apart(rng, d, count, centre - 0.5, centre + 0.5, 0.3);
            let bends: Vec<Vec<f64>> = (1..points.len())
                .map(|_| if rng.below(2) == 0 { vec![0.0; d] } else { uniform_vec(rng, d, -0.2, 0.2) })
                .collect();
            let segments: Vec<Segment<'_>> = points
                .windows(2)
                .zip(&bends)
                .map(|(w, bend)| Segment { from: &w[0], to: &w[1], bend })
                .collect();
            let hold = rng.below(11);
            demonstration(&format!("box{k}"), &segments, hold)
        })
        .collect()
}

/// A random request's κ settings.
fn random_request(rng: &mut SplitMix64, from: Endpoint, to: Endpoint) -> PlanRequest {
    PlanRequest {
        kappa: KAPPAS[rng.below(KAPPAS.len())],
        all_kappas: rng.below(2) == 0,
        ..request(from, to, LevelChoice::Auto)
    }
}

/// Plans `req`: an accepted plan must have every property of [`check_accepted`], a refusal must be
/// `no_path` naming the deepest level and a reason the deepest level confirms.
fn plan_and_check(p: &mut Planner, req: &PlanRequest, context: &str) -> Result<Plan, PlanError> {
    match p.plan(req) {
        Ok(plan) => {
            check_accepted(p, req, &plan, context);
            Ok(plan)
        }
        Err(e) => {
            let deepest = p.db.level_count();
            assert!(matches!(e, PlanError::NoPath { deepest: d, .. } if d == deepest), "{context}: {e}");
            check_reason(p, req, deepest, &e, context);
            Err(e)
        }
    }
}

/// Mixed library number `case`: [`random_library`] from a seed of its own, one configuration sampled
/// on each demonstration, and for every third case a build with fewer levels than its tree needs (so
/// that its deepest level keeps nodes wider than the split threshold, stopped at the level limit). The
/// generator goes on to draw the case's requests.
struct MixedCase {
    p: Planner,
    demos: Vec<Demonstration>,
    names: Vec<String>,
    routes: Vec<Vec<usize>>,
    q_samples: Vec<Vec<f64>>,
    capped: bool,
    /// Levels of the fully built tree.
    full: usize,
    rng: SplitMix64,
}

fn mixed_case(case: u64) -> MixedCase {
    let mut rng = SplitMix64(0xacce_97ed ^ case.wrapping_mul(0x9e37_79b9));
    let (demos, routes) = random_library(&mut rng);
    let names: Vec<String> = demos.iter().map(|d| d.name.clone()).collect();
    let q_samples: Vec<Vec<f64>> = demos
        .iter()
        .map(|d| {
            let dim = d.states.len() / d.phases.len();
            let i = rng.below(d.phases.len());
            d.states[dim * i..dim * (i + 1)].iter().step_by(2).copied().collect()
        })
        .collect();
    let mut p = planner(demos.clone());
    let full = p.db.level_count();
    let capped = case % 3 == 2 && full > 3;
    if capped {
        let max_levels = 2 + rng.below(full - 2) as u32;
        p = planner_with(demos.clone(), &BuildParameters { max_levels, ..BuildParameters::default() });
    }
    MixedCase { p, demos, names, routes, q_samples, capped, full, rng }
}

#[test]
fn property_every_accepted_plan_is_connected_resolved_deepest_and_reaches_the_goal() {
    let (mut plans, mut accepted, mut shared_hub_pairs, mut coarser) = (0, 0, 0, 0);
    let (mut own, mut reproduced) = (0, 0);
    for case in 0..CASES {
        let MixedCase { mut p, demos, names, routes, q_samples, capped, full, mut rng } = mixed_case(case);
        let deepest = p.db.level_count();
        let mut tally = |outcome: &Result<Plan, PlanError>| {
            plans += 1;
            accepted += usize::from(outcome.is_ok());
            coarser += usize::from(outcome.as_ref().is_ok_and(|plan| plan.level < deepest));
        };
        for synthesis in SYNTHESES {
            p.synthesis = synthesis;
            for (i, a) in names.iter().enumerate() {
                for (j, b) in names.iter().enumerate() {
                    let context = format!(
                        "case {case} ({} joints, {deepest} levels of {full}, routes {routes:?}, {synthesis:?}): \
                         start {a} → final {b}",
                        p.db.dof()
                    );
                    let req = random_request(&mut rng, start(a), last(b));
                    let outcome = plan_and_check(&mut p, &req, &context);
                    tally(&outcome);
                    // In a fully built tree a demonstration is a movement the database supports; so is a
                    // path over a hub two demonstrations share (their samples there are identical: one node
                    // on every level), unless the first starts where the second ends (one node).
                    let shares = routes[i].iter().any(|h| routes[j].contains(h))
                        && routes[i].first() != routes[j].last();
                    if !capped && (i == j || shares) {
                        if let Err(e) = &outcome {
                            panic!("{context}: refused: {e}");
                        }
                        shared_hub_pairs += usize::from(i != j);
                    }
                    // A demonstration's own movement that never leaves it (the cover with the fewest
                    // switches has none) is that demonstration, sample for sample.
                    if let (true, Synthesis::DemonstrationSegments, Ok(plan)) = (i == j, synthesis, &outcome)
                    {
                        own += 1;
                        if plan.switches.is_empty() {
                            assert_reproduces(plan, &req, &demos[i], DT, &context);
                            reproduced += 1;
                        }
                    }
                    let context = format!("case {case} ({synthesis:?}): final {a} → start {b}");
                    let req = random_request(&mut rng, last(a), start(b));
                    tally(&plan_and_check(&mut p, &req, &context));
                    let context = format!("case {case} ({synthesis:?}): q on {a} → q on {b}");
                    let req = random_request(
                        &mut rng,
                        Endpoint::Q(q_samples[i].clone()),
                        Endpoint::Q(q_samples[j].clone()),
                    );
                    tally(&plan_and_check(&mut p, &req, &context));
                }
            }
        }
    }
    eprintln!(
        "{CASES} libraries, {plans} plans, {accepted} accepted ({coarser} on a level above the deepest), \
         {shared_hub_pairs} across a shared hub; {reproduced} of {own} demonstrations' own movements \
         reproduced sample for sample"
    );
    // The generator must exercise both outcomes, switches between demonstrations, and reproductions.
    assert!(accepted > plans / 5 && accepted < plans, "{accepted} of {plans} accepted");
    assert!(shared_hub_pairs >= 2 * CASES as usize, "{shared_hub_pairs} plans across a shared hub");
    assert!(reproduced >= CASES as usize, "{reproduced} of {own} reproduced");
}

#[test]
fn property_disjoint_corridors_are_no_path() {
    let mut refused = 0;
    for case in 0..DISJOINT_CASES {
        let mut rng = SplitMix64(0xd15_0147u64.wrapping_add(case));
        let demos = random_disjoint_library(&mut rng);
        let names: Vec<String> = demos.iter().map(|d| d.name.clone()).collect();
        let mut p = planner(demos);
        let deepest = p.db.level_count();
        for (a, b, synthesis) in
            names.iter().flat_map(|a| names.iter().flat_map(move |b| SYNTHESES.map(|s| (a, b, s))))
        {
            p.synthesis = synthesis;
            {
                let context = format!("case {case} ({} joints, {synthesis:?}): {a} → {b}", p.db.dof());
                if a == b {
                    let req = random_request(&mut rng, start(a), last(b));
                    if let Err(e) = plan_and_check(&mut p, &req, &context) {
                        panic!("{context}: a demonstration refused: {e}");
                    }
                    continue;
                }
                for (from, to) in [(start(a), last(b)), (last(a), start(b)), (start(a), start(b))] {
                    let req = random_request(&mut rng, from, to);
                    let e = p.plan(&req).unwrap_err();
                    assert_eq!(e.kind(), "no_path", "{context}: {e}");
                    assert!(
                        matches!(e, PlanError::NoPath { deepest: d, .. } if d == deepest),
                        "{context}: {e}"
                    );
                    check_reason(&p, &req, deepest, &e, &context);
                    refused += 1;
                }
            }
        }
    }
    eprintln!("{DISJOINT_CASES} disjoint libraries, {refused} refusals");
}

/// In a build stopped at the level limit, a configuration at rest can be nearest to a node of the deepest
/// level that no supported path reaches, while a coarser level resolves it to a node that one does: `auto`
/// then plans on that coarser level, the deepest with a supported path (library 146 of the mixed
/// property, whose d2 and d3 share a stretch).
#[test]
fn auto_falls_back_to_the_deepest_level_that_has_a_supported_path() {
    let MixedCase { mut p, q_samples, capped, full, .. } = mixed_case(146);
    let deepest = p.db.level_count();
    assert!(
        capped && deepest < full,
        "library 146 is built with fewer levels ({deepest}) than its tree needs"
    );
    let req =
        request(Endpoint::Q(q_samples[2].clone()), Endpoint::Q(q_samples[3].clone()), LevelChoice::Auto);
    let plan = p.plan(&req).unwrap();
    assert_eq!(plan.level, deepest - 1);
    assert_eq!(plan.levels_tried, [deepest, deepest - 1]);
    // On the deepest level the goal is nearest to another node, which no supported path reaches.
    let level = p.db.deepest_level();
    let (s, g) = (endpoint_node(&p, &level, &req.from), endpoint_node(&p, &level, &req.to));
    assert_ne!(level.node_id(g).0, plan.path.last().unwrap().id);
    assert!(!supported_path_exists(&level, s, g, p.db.parameters().split_threshold));
    let e = p.plan(&PlanRequest { level: LevelChoice::Number(deepest), ..req.clone() }).unwrap_err();
    assert!(matches!(e, PlanError::NoPathOnLevel { level, .. } if level == deepest), "{e}");
    check_accepted(&mut p, &req, &plan, "q on d2 → q on d3");
}
