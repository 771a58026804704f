//! The planner's search and plan in process, without zenoh, on small synthetic libraries whose geometry is
//! known: two demonstrations that share a stretch (the paper's intersecting reaches), and one far from both.

use motion_db::{BuildParameters, Demonstration, MotionDatabase, MotionLibrary, TorqueTrajectory};
use planner::search::Search;
use planner::Planner;
use protocol::msg::planner::{Endpoint, LevelChoice, PlanRequest};

const DT: f64 = 0.01;
const KAPPAS: [f64; 2] = [1.0, 2.0];

/// A 2-DoF demonstration along the straight segments through `points`, at 0.5 rad/s, with a
/// position-dependent torque (so that node means differ) at each κ.
fn demonstration(name: &str, points: &[[f64; 2]]) -> Demonstration {
    let speed = 0.5;
    let (mut states, mut phases) = (Vec::new(), Vec::new());
    let mut t: f64 = 0.0;
    for w in points.windows(2) {
        let (a, b) = (w[0], w[1]);
        let length = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let steps = (length / speed / DT).round() as usize;
        let v = [(b[0] - a[0]) / (steps as f64 * DT), (b[1] - a[1]) / (steps as f64 * DT)];
        for k in 0..steps {
            let s = k as f64 / steps as f64;
            states.extend([a[0] + s * (b[0] - a[0]), v[0], a[1] + s * (b[1] - a[1]), v[1]]);
            phases.push((-t).exp());
            t += DT;
        }
    }
    let last = points[points.len() - 1];
    states.extend([last[0], 0.0, last[1], 0.0]);
    phases.push((-t).exp());
    let n = phases.len();
    let torques = KAPPAS
        .iter()
        .map(|&k| TorqueTrajectory {
            time_scale: k,
            torques: (0..n).flat_map(|i| [states[4 * i] / k, 1.0 + states[4 * i + 2]]).collect(),
        })
        .collect();
    Demonstration { name: name.into(), states, phases, torques }
}

/// `a` and `b` cross and share the stretch x ∈ [0.4, 0.8] at y = 0 (same direction, same speed); `far`
/// shares nothing with either.
fn planner() -> Planner {
    let demos = vec![
        demonstration("a", &[[0.0, -0.6], [0.4, 0.0], [0.8, 0.0], [1.2, -0.6]]),
        demonstration("b", &[[0.0, 0.6], [0.4, 0.0], [0.8, 0.0], [1.2, 0.6]]),
        demonstration("far", &[[3.0, 3.0], [4.0, 3.0]]),
    ];
    let db = MotionDatabase::build(&MotionLibrary::new(demos.clone()).unwrap(), &BuildParameters::default())
        .unwrap();
    Planner::new(db, demos, Some(vec![(-5.0, 5.0); 2]))
}

fn request(from: Endpoint, to: Endpoint) -> PlanRequest {
    PlanRequest { from, to, kappa: 1.0, level: LevelChoice::Auto, all_kappas: true, name: None, store: false }
}

#[test]
fn a_plan_between_crossing_demonstrations_follows_edges_and_switches() {
    let mut p = planner();
    let plan = p.plan(&request(Endpoint::Start("a".into()), Endpoint::Final("b".into()))).unwrap();
    eprintln!(
        "level {} of {} ({:?} tried), {} nodes, log P {:.2}, switches {:?}",
        plan.level,
        p.db.level_count(),
        plan.levels_tried,
        plan.path.len(),
        plan.log_probability,
        plan.switches
    );
    assert_eq!(plan.demonstrations, ["a", "b"]);
    assert_eq!(plan.switches.len(), 1, "{:?}", plan.switches);
    // Every consecutive pair of path nodes is an edge of the level's transition graph (eq. 18).
    let level = p.db.level(plan.level).unwrap();
    let mut log_p = 0.0;
    for w in plan.path.windows(2) {
        let edge = level.transitions(w[0].index).find(|t| t.to == w[1].index);
        let edge = edge.unwrap_or_else(|| panic!("no edge {} → {}", w[0].index, w[1].index));
        log_p += edge.probability.ln();
    }
    assert!((log_p - plan.log_probability).abs() < 1e-9, "{log_p} vs {}", plan.log_probability);
    // The sequence of eq. 19 starts and ends at the demonstrations' exact samples, its times increase.
    let first = &plan.sequence[0];
    assert_eq!((first.state[0], first.state[2]), (0.0, -0.6));
    assert_eq!(plan.sequence.last().unwrap().state[0], 1.2);
    assert!(plan.sequence.windows(2).all(|w| w[1].time_s > w[0].time_s));
    assert_eq!(plan.sequence[0].torques.len(), KAPPAS.len());
}

#[test]
fn bad_requests_name_what_is_wrong() {
    let mut p = planner();
    let levels = p.db.level_count();
    let cases: Vec<(PlanRequest, &str)> = vec![
        (
            PlanRequest {
                level: LevelChoice::Number(levels + 1),
                ..request(Endpoint::Start("a".into()), Endpoint::Final("b".into()))
            },
            "bad_request",
        ),
        (
            PlanRequest { kappa: 3.0, ..request(Endpoint::Start("a".into()), Endpoint::Final("b".into())) },
            "not_learned",
        ),
        (request(Endpoint::Start("ghost".into()), Endpoint::Final("b".into())), "unknown_id"),
        (request(Endpoint::Q(vec![0.0, 9.0]), Endpoint::Final("b".into())), "bad_request"),
        (request(Endpoint::Q(vec![0.0]), Endpoint::Final("b".into())), "bad_request"),
        (request(Endpoint::Q(vec![f64::NAN, 0.0]), Endpoint::Final("b".into())), "bad_request"),
    ];
    for (req, kind) in cases {
        let e = p.plan(&req).unwrap_err();
        assert_eq!(e.kind(), kind, "{req:?}: {e}");
    }
}

#[test]
fn the_search_finds_the_most_probable_path_and_nothing_across_components() {
    let p = planner();
    let level = p.db.deepest_level();
    let mut search = Search::default();
    let a = p.db.demonstration_index("a").unwrap();
    let far = p.db.demonstration_index("far").unwrap();
    let (start, goal) = (level.start_node(a).unwrap(), level.final_node(a).unwrap());
    let path = search.shortest_path(&level, start, goal).unwrap();
    assert_eq!((path.nodes[0], *path.nodes.last().unwrap()), (start, goal));
    assert!(path.cost >= 0.0);
    // Along its own demonstration every transition is one the demonstration made.
    let own: Vec<usize> = level.demonstration_path(a).unwrap().map(|v| v.node).collect();
    assert!(path.nodes.iter().all(|n| own.contains(n)), "{:?} leaves {:?}", path.nodes, own);
    assert!(search.shortest_path(&level, start, level.final_node(far).unwrap()).is_none());
    assert_eq!(search.shortest_path(&level, start, start).unwrap().nodes, [start]);
}

#[test]
fn no_plan_joins_what_no_demonstration_joins() {
    let mut p = planner();
    let deepest = p.db.level_count();
    // `far` shares nothing with `a`: every level refuses, the coarse ones because their nodes merge the
    // corridors (the root holds everything), and the reply names the deepest level.
    let e = p.plan(&request(Endpoint::Start("a".into()), Endpoint::Final("far".into()))).unwrap_err();
    assert_eq!(e.kind(), "no_path", "{e}");
    let text = e.to_string();
    assert!(text.contains(&format!("deepest level tried: {deepest}")), "{text}");
    assert!(text.contains(&format!("level {deepest} has no path")), "{text}");
    // On the root level, asked for by number, start and goal are one node: no movement.
    let root = PlanRequest {
        level: LevelChoice::Number(1),
        ..request(Endpoint::Start("a".into()), Endpoint::Final("b".into()))
    };
    let e = p.plan(&root).unwrap_err();
    assert_eq!(e.kind(), "no_path", "{e}");
    assert!(e.to_string().contains("one node"), "{e}");
    // A level whose path crosses a node wider than the split threshold is refused with that node.
    let threshold = p.db.parameters().split_threshold;
    let coarse = (1..deepest)
        .find(|&l| {
            let level = p.db.level(l).unwrap();
            let a = p.db.demonstration_index("a").unwrap();
            let b = p.db.demonstration_index("b").unwrap();
            let (s, g) = (level.start_node(a).unwrap(), level.final_node(b).unwrap());
            Search::default().shortest_path(&level, s, g).is_some_and(|path| {
                path.nodes.len() > 1 && path.nodes.iter().any(|&n| level.node(n).mean_distance() > threshold)
            })
        })
        .expect("a coarse level connects a and b through a wide node");
    let e = p
        .plan(&PlanRequest {
            level: LevelChoice::Number(coarse),
            ..request(Endpoint::Start("a".into()), Endpoint::Final("b".into()))
        })
        .unwrap_err();
    assert!(e.to_string().contains("exceeds the split threshold"), "{e}");
    // Every accepted plan's nodes are resolved like the demonstrations.
    let plan = p.plan(&request(Endpoint::Start("a".into()), Endpoint::Final("b".into()))).unwrap();
    let level = p.db.level(plan.level).unwrap();
    assert!(plan.path.len() > 1);
    assert!(plan.path.iter().all(|n| level.node(n.index).mean_distance() <= threshold));
}
