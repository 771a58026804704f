//! Plan latency on a 10^5-state motion database (synthetic 7-DoF reaching library, κ ∈ {1, 2, 3}):
//! endpoint resolution, the search on the chosen level, the sequence (from the demonstrations' segments,
//! the default, and from eq. 19's node means) and the two DMP fits of the new CMP.
//!
//! `cargo bench -p planner --bench plan -- --output-format bencher`

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use motion_db::synthetic::SyntheticLibrary;
use motion_db::{BuildParameters, MotionDatabase};
use planner::search::Search;
use planner::Planner;
use protocol::msg::planner::{Endpoint, LevelChoice, PlanRequest, Synthesis};

fn planner(samples: usize) -> (Planner, Vec<String>) {
    let synthetic = SyntheticLibrary::reaching(samples);
    let demos = synthetic.generate();
    let db = MotionDatabase::build(&synthetic.library(), &BuildParameters::default()).unwrap();
    let names = demos.iter().map(|d| d.name.clone()).collect();
    let p = Planner::new(db, demos, None);
    assert_eq!(p.samples_unavailable(), None);
    (p, names)
}

fn plan(c: &mut Criterion) {
    let (mut p, names) = planner(100_000);
    let req = |i: usize| PlanRequest {
        from: Endpoint::Start(names[i].clone()),
        to: Endpoint::Final(names[i + 1].clone()),
        kappa: 1.0,
        level: LevelChoice::Auto,
        all_kappas: false,
        name: None,
        store: false,
    };
    // Plans the acceptance takes: a pair whose start and end fall in one node is refused (no movement),
    // and a refusal costs less than a plan.
    let requests: Vec<PlanRequest> =
        (0..names.len() - 1).map(req).filter(|r| p.plan(r).is_ok()).step_by(3).take(16).collect();
    assert_eq!(requests.len(), 16, "16 accepted plans among {} pairs", names.len() - 1);
    let mut group = c.benchmark_group("plan_1e5_states");
    group.sample_size(30).warm_up_time(Duration::from_secs(1)).measurement_time(Duration::from_secs(8));
    let mut k = 0;
    group.bench_function("plan_auto_level_kappa1", |b| {
        b.iter(|| {
            k = (k + 1) % requests.len();
            black_box(p.plan(&requests[k]).unwrap())
        })
    });
    // The same plans with eq. 19's node means: what the synthesis from demonstration segments costs.
    p.synthesis = Synthesis::NodeMeans;
    group.bench_function("plan_auto_level_kappa1_node_means", |b| {
        b.iter(|| {
            k = (k + 1) % requests.len();
            black_box(p.plan(&requests[k]).unwrap())
        })
    });
    let level = p.db.deepest_level();
    let n = level.node_count();
    let mut search = Search::default();
    let mut s = 0;
    group.bench_function("search_deepest_level", |b| {
        b.iter(|| {
            s = (s + 7919) % n;
            black_box(search.shortest_path(&level, s, (s * 31 + 17) % n))
        })
    });
    group.finish();
}

criterion_group!(benches, plan);
criterion_main!(benches);
