//! Motion database: a hand-computed example, structural invariants on synthetic libraries, nearest-node
//! against brute force, determinism, persistence and input errors.

use std::collections::HashMap;

use motion_db::synthetic::{SplitMix64, SyntheticLibrary};
use motion_db::{
    BuildParameters, Demonstration, Error, MotionDatabase, MotionLibrary, Representative, StopReason,
    TorqueTrajectory,
};

fn demo(name: &str, states: &[f64], torques: &[(f64, &[f64])]) -> Demonstration {
    let n = states.len() / 2;
    Demonstration {
        name: name.into(),
        states: states.to_vec(),
        phases: (0..n).map(|i| 1.0 - i as f64 / n as f64).collect(),
        torques: torques
            .iter()
            .map(|(k, t)| TorqueTrajectory { time_scale: *k, torques: t.to_vec() })
            .collect(),
    }
}

/// Two 1-joint demonstrations, states [q, q̇]:
/// a: (0,1) (0.5,1) (1,1) (10,1) (11,0)   b: (10.2,1) (10.4,0);  Δ = 0.1 s, κ ∈ {1, 2}.
fn tiny() -> MotionDatabase {
    tiny_with_velocity_scale(1.0)
}

/// [`tiny`] with the velocities weighted by `s` in the clustering state (1: eq. 16 as printed, which the hand
/// computation below uses).
fn tiny_with_velocity_scale(s: f64) -> MotionDatabase {
    let a = demo(
        "a",
        &[0.0, 1.0, 0.5, 1.0, 1.0, 1.0, 10.0, 1.0, 11.0, 0.0],
        &[(1.0, &[1.0, 2.0, 3.0, 4.0, 5.0]), (2.0, &[10.0, 20.0, 30.0, 40.0, 50.0])],
    );
    let b = demo("b", &[10.2, 1.0, 10.4, 0.0], &[(2.0, &[60.0, 70.0]), (1.0, &[6.0, 7.0])]);
    let library = MotionLibrary::new(vec![a, b]).unwrap();
    let parameters = BuildParameters {
        sampling_interval_s: 0.1,
        split_threshold: 1.0,
        velocity_scale_s: s,
        ..Default::default()
    };
    MotionDatabase::build(&library, &parameters).unwrap()
}

/// With s = 2⁻³ s every distance of the tree weighs velocities by s, while the states it gives back stay in
/// rad and rad/s (exactly: s is a power of two): d_k of node B in the weighted metric, and a nearest-node
/// query that the weight decides.
#[test]
fn the_velocity_scale_weighs_velocities_in_every_distance() {
    let s = 0.125;
    let db = tiny_with_velocity_scale(s);
    let level = db.deepest_level();
    let b = level.node(1);
    assert_eq!(b.demonstrations(), &[0, 1]);
    let (bq, bv) = (b.mean_state()[0], b.mean_state()[1]);
    assert!(close(bq, (10.0 + 11.0 + 10.2 + 10.4) / 4.0) && close(bv, 0.5), "physical mean {bq}, {bv}");
    let d_b = [(10.0, 1.0), (11.0, 0.0), (10.2, 1.0), (10.4, 0.0)]
        .iter()
        .map(|(q, v): &(f64, f64)| ((q - bq).powi(2) + (s * (v - bv)).powi(2)).sqrt())
        .sum::<f64>()
        / 4.0;
    assert!(close(b.mean_distance(), d_b), "{} vs {d_b}", b.mean_distance());
    assert_eq!(level.node(0).representative(), vec![0.0, 1.0], "the exact start comes back exactly");
    // (5.5, 8): unweighted nearer A's start (0, 1) than B's mean (10.4, 0.5); weighted, B's is nearer.
    let query = [5.5, 8.0];
    assert_eq!(tiny().deepest_level().nearest_node(&query).unwrap().index, 0);
    let hit = level.nearest_node(&query).unwrap();
    assert_eq!(hit.index, 1);
    assert!(close(hit.distance, ((5.5 - bq).powi(2) + (s * (8.0 - bv)).powi(2)).sqrt()));
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn tiny_example_matches_hand_computation() {
    let db = tiny();
    assert_eq!(db.dof(), 1);
    assert_eq!(db.time_scales(), &[1.0, 2.0]);
    assert_eq!(db.level_count(), 2);

    // Level 1: the root, all 7 samples, 2 visits (one per demonstration).
    let root = db.level(1).unwrap().node(0);
    assert_eq!(root.sample_count(), 7);
    assert_eq!(root.visit_count(), 2);
    assert!(close(root.mean_torque(1.0).unwrap()[0], 28.0 / 7.0));
    assert!(close(root.mean_torque(2.0).unwrap()[0], 280.0 / 7.0));
    assert!(close(root.mean_duration_s(1.0).unwrap(), 1.0 * 0.1 * 7.0 / 2.0));
    assert!(close(root.mean_duration_s(2.0).unwrap(), 2.0 * 0.1 * 7.0 / 2.0));
    assert!(root.mean_distance() >= 1.0 && root.stop_reason().is_none());
    let t: Vec<_> = db.level(1).unwrap().transitions(0).collect();
    assert_eq!(t.len(), 1);
    assert_eq!((t[0].to, t[0].count, t[0].probability), (0, 5, 1.0));

    // Level 2: A = {a0, a1, a2} (cluster of the sample farthest from the mean), B = {a3, a4, b0, b1}.
    let level = db.deepest_level();
    assert_eq!(level.number(), 2);
    assert_eq!(level.node_count(), 2);
    let (a, b) = (level.node(0), level.node(1));
    assert_eq!(root.children(), Some([a.id(), b.id()]));
    assert_eq!((a.sample_count(), a.visit_count()), (3, 1));
    assert_eq!((b.sample_count(), b.visit_count()), (4, 2));
    assert_eq!(a.mean_state(), &[0.5, 1.0]);
    assert!(close(a.mean_distance(), 1.0 / 3.0));
    assert_eq!(a.stop_reason(), Some(StopReason::BelowThreshold));
    // A holds exactly one start/final sample (a's start) → stores it instead of the mean.
    assert_eq!(a.representative_kind(), Representative::Start { demonstration: 0 });
    assert_eq!(a.representative(), &[0.0, 1.0]);
    // B holds a's final, b's start and b's final → the mean.
    assert_eq!(b.representative_kind(), Representative::Mean);
    assert!(close(b.mean_state()[0], (10.0 + 11.0 + 10.2 + 10.4) / 4.0));
    assert!(close(b.mean_state()[1], 0.5));
    assert_eq!(b.representative(), b.mean_state());
    let (bq, bv) = (b.mean_state()[0], b.mean_state()[1]);
    let d_b = [(10.0, 1.0), (11.0, 0.0), (10.2, 1.0), (10.4, 0.0)]
        .iter()
        .map(|(q, v): &(f64, f64)| ((q - bq).powi(2) + (v - bv).powi(2)).sqrt())
        .sum::<f64>()
        / 4.0;
    assert!(close(b.mean_distance(), d_b));
    // Torques per κ, and t_d = κ·Δ·n_k / visits.
    assert!(close(a.mean_torque(1.0).unwrap()[0], 2.0));
    assert!(close(a.mean_torque(2.0).unwrap()[0], 20.0));
    assert!(close(b.mean_torque(1.0).unwrap()[0], 5.5));
    assert!(close(b.mean_torque(2.0).unwrap()[0], 55.0));
    assert!(close(a.mean_duration_s(1.0).unwrap(), 0.3));
    assert!(close(a.mean_duration_s(2.0).unwrap(), 0.6));
    assert!(close(b.mean_duration_s(1.0).unwrap(), 0.2));
    assert!(close(b.mean_duration_s(2.0).unwrap(), 0.4));
    assert_eq!(a.demonstrations(), &[0]);
    assert_eq!(b.demonstrations(), &[0, 1]);

    // Transitions (eq. 18): A→A 2, A→B 1 (s_A = 3); B→B 2 (s_B = 2: a4 and b1 are final samples).
    let ta: Vec<_> = level.transitions(0).map(|t| (t.to, t.count, t.probability)).collect();
    assert_eq!(ta, vec![(0, 2, 2.0 / 3.0), (1, 1, 1.0 / 3.0)]);
    let tb: Vec<_> = level.transitions(1).map(|t| (t.to, t.count, t.probability)).collect();
    assert_eq!(tb, vec![(1, 2, 1.0)]);
    assert_eq!((level.successor_count(0), level.successor_count(1)), (3, 2));

    // Paths, first/last nodes.
    let path_a: Vec<_> = level.demonstration_path(0).unwrap().map(|v| (v.node, v.samples)).collect();
    assert_eq!(path_a, vec![(0, 3), (1, 2)]);
    let path_b: Vec<_> = level.demonstration_path(1).unwrap().map(|v| (v.node, v.samples)).collect();
    assert_eq!(path_b, vec![(1, 2)]);
    assert_eq!((level.start_node(0).unwrap(), level.final_node(0).unwrap()), (0, 1));
    assert_eq!((level.start_node(1).unwrap(), level.final_node(1).unwrap()), (1, 1));
    assert_eq!(db.demonstration_index("b").unwrap(), 1);

    // Nearest node.
    assert_eq!(level.nearest_node(&[2.0, 0.0]).unwrap().index, 0);
    assert_eq!(level.nearest_node(&[9.0, 0.0]).unwrap().index, 1);
    assert_eq!(db.nearest_node(1, &[9.0, 0.0]).unwrap().index, 0);
    // Absurd but finite queries are refused, not searched with NaN bounds (which found no node).
    for bad in [[1e308, 0.0], [0.0, -1e7], [f64::INFINITY, 0.0]] {
        let e = level.nearest_node(&bad).unwrap_err();
        assert!(e.to_string().contains("≤ 1e6"), "{bad:?}: {e}");
    }
    assert_eq!(level.nearest_node(&[1e6, 0.0]).unwrap().index, 1);
}

/// Per-sample node index (local to the level) reconstructed from the demonstration paths.
fn assignment(db: &MotionDatabase, level: usize) -> Vec<usize> {
    let level = db.level(level).unwrap();
    let mut out = Vec::new();
    for j in 0..db.demonstrations().len() {
        for visit in level.demonstration_path(j).unwrap() {
            out.extend(std::iter::repeat_n(visit.node, visit.samples as usize));
        }
    }
    out
}

fn synthetic(samples: usize, jitter_rad: f64) -> MotionLibrary {
    let mut shape = SyntheticLibrary::reaching(samples);
    shape.jitter_rad = jitter_rad;
    MotionLibrary::new(shape.generate()).unwrap()
}

/// A library with runs of identical samples (a robot at rest), so that some nodes are indivisible.
fn with_rests() -> MotionLibrary {
    let mut demos = SyntheticLibrary::reaching(3_000).generate();
    for (j, d) in demos.iter_mut().enumerate() {
        let dim = d.states.len() / d.phases.len();
        let first = d.states[..dim].to_vec();
        let rest = 20 + j % 7;
        let mut states = first.repeat(rest);
        states.extend_from_slice(&d.states);
        d.states = states;
        let mut phases = vec![1.0; rest];
        phases.extend_from_slice(&d.phases);
        d.phases = phases;
        for t in &mut d.torques {
            let dof = dim / 2;
            let mut torques = t.torques[..dof].repeat(rest);
            torques.extend_from_slice(&t.torques);
            t.torques = torques;
        }
    }
    MotionLibrary::new(demos).unwrap()
}

fn check_invariants(library: &MotionLibrary, db: &MotionDatabase) {
    let n = library.sample_count();
    let dim = library.state_dimension();
    let x = library.states();
    let threshold = db.parameters().split_threshold;
    let levels = db.level_count();
    let mut previous: Option<Vec<usize>> = None;
    for l in 1..=levels {
        let level = db.level(l).unwrap();
        let m = level.node_count();
        let assign = assignment(db, l);
        // Every sample is represented on every level, exactly once.
        assert_eq!(assign.len(), n, "level {l}");
        let mut counts = vec![0usize; m];
        let mut sums = vec![0.0; m * dim];
        let mut first_sample = vec![usize::MAX; m];
        let mut identical = vec![true; m];
        for (i, &k) in assign.iter().enumerate() {
            if first_sample[k] == usize::MAX {
                first_sample[k] = i;
            } else if x[i * dim..(i + 1) * dim] != x[first_sample[k] * dim..(first_sample[k] + 1) * dim] {
                identical[k] = false;
            }
            counts[k] += 1;
            for c in 0..dim {
                sums[k * dim + c] += x[i * dim + c];
            }
        }
        let mut ids = std::collections::HashSet::new();
        for k in 0..m {
            let node = level.node(k);
            assert!(ids.insert(node.id()), "a node appears twice on level {l}");
            assert_eq!(level.index_of(node.id()), Some(k));
            assert_eq!(node.sample_count(), counts[k], "level {l} node {k}");
            for c in 0..dim {
                let mean = sums[k * dim + c] / counts[k] as f64;
                assert!((node.mean_state()[c] - mean).abs() < 1e-9, "mean of level {l} node {k}");
            }
            // Stopping rule.
            match node.stop_reason() {
                None => {
                    assert!(node.mean_distance() >= threshold, "split node below threshold");
                    assert!(l < levels, "the deepest level has only stopped nodes");
                }
                Some(StopReason::BelowThreshold) => assert!(node.mean_distance() < threshold),
                Some(StopReason::Indivisible) => {
                    assert!(identical[k], "indivisible node with distinct samples");
                    assert!(node.bounding_radius() < 1e-12);
                }
                Some(StopReason::LevelLimit) => panic!("level limit reached in a test library"),
            }
            assert!(node.first_level() <= l && l <= node.last_level());
        }
        // Children partition the parent: a sample's next-level node is its node (stopped) or a child of it.
        if let Some(prev) = &previous {
            let parent_level = db.level(l - 1).unwrap();
            for (i, (&k, &p)) in assign.iter().zip(prev).enumerate() {
                let node = level.node(k);
                let parent = parent_level.node(p);
                match parent.children() {
                    Some(children) => {
                        assert!(children.contains(&node.id()), "sample {i} left its parent's children")
                    }
                    None => assert_eq!(node.id(), parent.id(), "stopped node not extended"),
                }
            }
            for p in 0..parent_level.node_count() {
                let parent = parent_level.node(p);
                if let Some([c0, c1]) = parent.children() {
                    let (a, b) = (db.node(c0).unwrap(), db.node(c1).unwrap());
                    assert_eq!(a.sample_count() + b.sample_count(), parent.sample_count());
                    assert!(a.sample_count() > 0 && b.sample_count() > 0);
                    assert_eq!(a.parent(), Some(parent.id()));
                }
            }
        }
        // Transition graph: counts match the samples, probabilities sum to 1 where there are successors.
        let mut expected: HashMap<(usize, usize), u32> = HashMap::new();
        let mut finals = vec![0usize; m];
        for j in 0..library.demonstration_count() {
            let rows = library.rows(j);
            for i in rows.clone() {
                if i + 1 < rows.end {
                    *expected.entry((assign[i], assign[i + 1])).or_default() += 1;
                } else {
                    finals[assign[i]] += 1;
                }
            }
        }
        let mut edges = 0;
        for k in 0..m {
            let transitions: Vec<_> = level.transitions(k).collect();
            let s = level.successor_count(k) as usize;
            assert_eq!(s, counts[k] - finals[k]);
            if s == 0 {
                assert!(transitions.is_empty());
            } else {
                let total: f64 = transitions.iter().map(|t| t.probability).sum();
                assert!((total - 1.0).abs() < 1e-12, "probabilities of level {l} node {k} sum to {total}");
            }
            assert!(transitions.windows(2).all(|w| w[0].to < w[1].to));
            for t in transitions {
                assert_eq!(Some(&t.count), expected.get(&(k, t.to)));
                assert_eq!(t.probability, f64::from(t.count) / s as f64);
                edges += 1;
            }
        }
        assert_eq!(edges, expected.len());
        assert_eq!(level.edge_count(), expected.len());
        // Start/final configurations: a node with exactly one endpoint sample stores it exactly.
        let mut endpoints: Vec<Vec<usize>> = vec![Vec::new(); m];
        for j in 0..library.demonstration_count() {
            let rows = library.rows(j);
            endpoints[assign[rows.start]].push(rows.start);
            if rows.end - 1 != rows.start {
                endpoints[assign[rows.end - 1]].push(rows.end - 1);
            }
            assert_eq!(level.start_node(j).unwrap(), assign[rows.start]);
            assert_eq!(level.final_node(j).unwrap(), assign[rows.end - 1]);
        }
        for (k, e) in endpoints.iter().enumerate() {
            let node = level.node(k);
            if e.len() == 1 {
                let i = e[0];
                assert_eq!(node.representative(), &x[i * dim..(i + 1) * dim], "exact endpoint");
                assert_ne!(node.representative_kind(), Representative::Mean);
            } else {
                assert_eq!(node.representative_kind(), Representative::Mean);
                assert_eq!(node.representative(), node.mean_state());
            }
        }
        previous = Some(assign);
    }
}

#[test]
fn tree_and_graph_invariants_on_synthetic_library() {
    // 40 000 samples: the upper splits take the subsampled 2-means path (nodes ≥ 32 768 samples).
    let library = synthetic(40_000, 0.005);
    let db = MotionDatabase::build(&library, &BuildParameters::default()).unwrap();
    assert!(db.level_count() > 5);
    assert_eq!(db.statistics().unconverged_splits, 0);
    check_invariants(&library, &db);
    let library = synthetic(10_000, 0.005);
    // A finer threshold gives a deeper tree that still satisfies everything.
    let fine = BuildParameters { split_threshold: 0.01, ..Default::default() };
    let db = MotionDatabase::build(&library, &fine).unwrap();
    check_invariants(&library, &db);
}

#[test]
fn identical_samples_stop_as_indivisible() {
    let library = with_rests();
    let parameters = BuildParameters { split_threshold: 0.0, ..Default::default() };
    let db = MotionDatabase::build(&library, &parameters).unwrap();
    let stats = db.statistics();
    assert!(stats.stopped_indivisible > 0);
    assert_eq!(stats.stopped_below_threshold, 0, "with threshold 0 only indivisible nodes stop");
    check_invariants(&library, &db);
}

#[test]
fn nearest_node_equals_brute_force() {
    let library = synthetic(20_000, 0.02);
    let db = MotionDatabase::build(&library, &BuildParameters::default()).unwrap();
    let dim = library.state_dimension();
    let mut rng = SplitMix64(42);
    for l in 1..=db.level_count() {
        let level = db.level(l).unwrap();
        for q in 0..300 {
            let query: Vec<f64> = if q % 3 == 0 {
                (0..dim).map(|_| rng.uniform(-3.0, 3.0)).collect()
            } else {
                let i = rng.below(library.sample_count());
                let spread = if q % 3 == 1 { 0.01 } else { 0.3 };
                library.states()[i * dim..(i + 1) * dim]
                    .iter()
                    .map(|v| v + rng.uniform(-spread, spread))
                    .collect()
            };
            let fast = level.nearest_node(&query).unwrap();
            let brute = level.nearest_node_brute_force(&query).unwrap();
            assert_eq!(fast, brute, "level {l}, query {q}");
        }
        // A node's own representative is its nearest node (distance 0).
        for k in (0..level.node_count()).step_by(7) {
            let hit = level.nearest_node(&level.node(k).representative()).unwrap();
            assert_eq!(hit.distance, 0.0);
        }
    }
}

#[test]
fn build_is_deterministic_and_round_trips() {
    let library = synthetic(8_000, 0.005);
    let a = MotionDatabase::build(&library, &BuildParameters::default()).unwrap();
    let b = MotionDatabase::build(&library.clone(), &BuildParameters::default()).unwrap();
    let bytes = a.to_bytes();
    assert_eq!(bytes, b.to_bytes(), "same input must give bit-identical output");
    let decoded = MotionDatabase::from_bytes(&bytes).unwrap();
    assert_eq!(decoded, a);
    assert_eq!(decoded.to_bytes(), bytes);
    let tiny = tiny();
    assert_eq!(MotionDatabase::from_bytes(&tiny.to_bytes()).unwrap(), tiny);
}

#[test]
fn damaged_bytes_are_errors() {
    let bytes = tiny().to_bytes();
    let mut flipped = bytes.clone();
    flipped[40] ^= 0x55;
    assert!(matches!(MotionDatabase::from_bytes(&flipped), Err(Error::CorruptMotionDatabase { .. })));
    assert!(matches!(
        MotionDatabase::from_bytes(&bytes[..bytes.len() - 20]),
        Err(Error::CorruptMotionDatabase { .. })
    ));
    assert!(matches!(
        MotionDatabase::from_bytes(b"not a database"),
        Err(Error::CorruptMotionDatabase { .. })
    ));
    let mut newer = bytes.clone();
    newer[8] = 99;
    let err = MotionDatabase::from_bytes(&newer).unwrap_err();
    assert!(matches!(err, Error::UnsupportedFormatVersion { found: 99, supported: 2 }), "{err}");
    // A version-1 database (before the velocity scale) is refused with the advice to rebuild.
    let mut older = bytes.clone();
    older[8] = 1;
    let err = MotionDatabase::from_bytes(&older).unwrap_err();
    assert!(
        matches!(err, Error::UnsupportedFormatVersion { found: 1, .. })
            && err.to_string().contains("rebuild")
    );
}

#[test]
fn bad_input_is_rejected_with_clear_errors() {
    let ok = || demo("ok", &[0.0, 0.0, 1.0, 0.0], &[(1.0, &[0.0, 0.0])]);

    assert!(matches!(MotionLibrary::new(vec![]), Err(Error::EmptyLibrary)));
    let empty = demo("empty", &[], &[(1.0, &[])]);
    assert!(matches!(MotionLibrary::new(vec![empty]), Err(Error::EmptyDemonstration { .. })));

    // States not a multiple of 2n.
    let mut odd = ok();
    odd.states.push(1.0);
    let err = MotionLibrary::new(vec![odd]).unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { .. }), "{err}");
    // A second demonstration with another number of joints.
    let mut two_joints = demo("two", &[0.0; 8], &[(1.0, &[0.0; 4])]);
    two_joints.phases.truncate(2); // 2 samples of 2 joints
    let err = MotionLibrary::new(vec![ok(), two_joints]).unwrap_err();
    assert!(matches!(err, Error::DimensionMismatch { expected: 4, found: 8, .. }), "{err}");
    assert!(err.to_string().contains("\"two\""), "{err}");
    // Torques of the wrong length.
    let short = demo("short", &[0.0, 0.0, 1.0, 0.0], &[(1.0, &[0.0])]);
    assert!(matches!(MotionLibrary::new(vec![short]), Err(Error::DimensionMismatch { .. })));

    // NaN / infinity.
    let mut nan = ok();
    nan.states[2] = f64::NAN;
    let err = MotionLibrary::new(vec![nan]).unwrap_err();
    assert!(matches!(err, Error::NonFinite { index: 2, .. }), "{err}");
    let mut inf = ok();
    inf.torques[0].torques[1] = f64::INFINITY;
    assert!(matches!(MotionLibrary::new(vec![inf]), Err(Error::NonFinite { index: 1, .. })));
    let mut nan_phase = ok();
    nan_phase.phases[0] = f64::NAN;
    assert!(matches!(MotionLibrary::new(vec![nan_phase]), Err(Error::NonFinite { .. })));

    // κ sets.
    let other_kappa = demo("k2", &[0.0, 0.0], &[(2.0, &[0.0])]);
    let err = MotionLibrary::new(vec![ok(), other_kappa]).unwrap_err();
    assert!(matches!(err, Error::TimeScaleSetMismatch { .. }), "{err}");
    let twice = demo("twice", &[0.0, 0.0], &[(1.0, &[0.0]), (1.0, &[0.0])]);
    assert!(matches!(MotionLibrary::new(vec![twice]), Err(Error::TimeScaleSetMismatch { .. })));
    let negative = demo("neg", &[0.0, 0.0], &[(-1.0, &[0.0])]);
    assert!(matches!(MotionLibrary::new(vec![negative]), Err(Error::InvalidTimeScale { .. })));
    let err = MotionLibrary::new(vec![ok(), ok()]).unwrap_err();
    assert!(matches!(err, Error::DuplicateDemonstration { .. }), "{err}");

    // Parameters.
    let library = MotionLibrary::new(vec![ok()]).unwrap();
    for bad in [
        BuildParameters { sampling_interval_s: 0.0, ..Default::default() },
        // Finite but absurd: a sample per 1e-300 s, or one per 1e308 s.
        BuildParameters { sampling_interval_s: 1e-300, ..Default::default() },
        BuildParameters { sampling_interval_s: 1e308, ..Default::default() },
        BuildParameters { split_threshold: f64::NAN, ..Default::default() },
        BuildParameters { split_threshold: 1e300, ..Default::default() },
        BuildParameters { max_kmeans_iterations: 0, ..Default::default() },
        BuildParameters { max_kmeans_iterations: u32::MAX, ..Default::default() },
        BuildParameters { max_levels: 0, ..Default::default() },
    ] {
        assert!(matches!(MotionDatabase::build(&library, &bad), Err(Error::InvalidParameter { .. })));
    }

    // Queries.
    let db = tiny();
    let err = db.level(1).unwrap().node(0).mean_torque(3.0).unwrap_err();
    assert!(matches!(err, Error::UnknownTimeScale { kappa: 3.0, .. }), "{err}");
    assert!(err.to_string().contains("[1.0, 2.0]"), "{err}");
    assert!(matches!(db.level(0), Err(Error::LevelOutOfRange { level: 0, levels: 2 })));
    assert!(matches!(db.level(3), Err(Error::LevelOutOfRange { level: 3, levels: 2 })));
    assert!(matches!(db.nearest_node(1, &[0.0]), Err(Error::StateDimension { expected: 2, found: 1, .. })));
    assert!(matches!(db.nearest_node(1, &[0.0, f64::NAN]), Err(Error::NonFiniteQuery { index: 1, .. })));
    assert!(matches!(db.demonstration_index("c"), Err(Error::UnknownDemonstration { .. })));
    assert!(matches!(db.deepest_level().start_node(5), Err(Error::DemonstrationOutOfRange { .. })));
}

#[test]
fn time_scale_lookup_tolerates_rounding() {
    let db = tiny();
    assert_eq!(db.time_scale_index(2.0 + 1e-12).unwrap(), 1);
}

/// A 2-joint minimum-jerk reach from `a` to `b` in 2 s, sampled every 10 ms as eq. 16's states.
fn reach_2dof(name: &str, a: [f64; 2], b: [f64; 2]) -> Demonstration {
    let (duration, dt) = (2.0, 0.01);
    let n = (duration / dt) as usize + 1;
    let mut states = Vec::with_capacity(4 * n);
    for k in 0..n {
        let u = k as f64 * dt / duration;
        let s = 10.0 * u.powi(3) - 15.0 * u.powi(4) + 6.0 * u.powi(5);
        let sd = (30.0 * u * u - 60.0 * u.powi(3) + 30.0 * u.powi(4)) / duration;
        for j in 0..2 {
            states.extend([a[j] + (b[j] - a[j]) * s, (b[j] - a[j]) * sd]);
        }
    }
    Demonstration {
        name: name.into(),
        states,
        phases: (0..n).map(|k| (-2.0 * k as f64 / (n - 1) as f64).exp()).collect(),
        torques: vec![TorqueTrajectory { time_scale: 1.0, torques: vec![0.0; 2 * n] }],
    }
}

/// Two reaches that cross at an angle, as the default scenario's do (their positions meet mid-movement
/// with velocities 0.28 rad/s apart: (0.94, ±0.14) rad/s), and a third that passes the first one's path
/// the other way (velocities 1.9 rad/s apart). With velocities weighted by s = 1 s (eq. 16 as printed) the
/// crossing falls in two deepest-level nodes, one per movement, so no path can switch there; with the
/// default s = 0.125 s the two share the node, and the opposite pass still has a node of its own.
#[test]
fn crossing_movements_share_a_node_and_opposite_passes_do_not() {
    let library = || {
        MotionLibrary::new(vec![
            reach_2dof("a", [-0.5, -0.075], [0.5, 0.075]),
            reach_2dof("b", [-0.5, 0.075], [0.5, -0.075]),
            reach_2dof("c", [0.5, 0.0], [-0.5, 0.0]),
        ])
        .unwrap()
    };
    // The three mid-movement states (all at q = 0), interleaved [q1, q̇1, q2, q̇2].
    let (a, b, c) = ([0.0, 0.9375, 0.0, 0.140625], [0.0, 0.9375, 0.0, -0.140625], [0.0, -0.9375, 0.0, 0.0]);
    let nodes = |s: f64| {
        let parameters = BuildParameters { velocity_scale_s: s, ..Default::default() };
        let db = MotionDatabase::build(&library(), &parameters).unwrap();
        let level = db.deepest_level();
        let at = |x: &[f64]| level.nearest_node(x).unwrap().index;
        let (na, nb, nc) = (at(&a), at(&b), at(&c));
        (na, nb, nc, level.node(na).demonstrations().to_vec())
    };
    let (na, nb, _, _) = nodes(1.0);
    assert_ne!(na, nb, "s = 1 s: the crossing in one node");
    let (na, nb, nc, shared) = nodes(0.125);
    assert_eq!(na, nb, "s = 0.125 s: the crossing in two nodes");
    assert_eq!(shared, vec![0, 1], "the crossing node holds a and b");
    assert_ne!(na, nc, "the opposite pass shares the node");
}
