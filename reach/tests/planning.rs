//! Paper section III-B across separate processes on the default teaching scenario: teach both movements,
//! learn their torques at κ = 1, 2, 3, build the motion database, plan Task12 (start of reach-a → end of
//! reach-b) and Task21 through `reach/planner/plan`, and execute them with C_low + τ_ff at every κ.

mod support;

use std::time::Duration;

use primitives::Cmp;
use protocol::client::DbClient;
use protocol::client::{ExecutorClient, LearnerClient};
use protocol::msg::db::BuildRequest;
use protocol::msg::db::{BuildStatus, Provenance};
use protocol::msg::executor::Controller;
use protocol::msg::executor::RunOptions;
use protocol::msg::learner::LearnRequest;
use protocol::msg::planner::PlanReply;
use protocol::msg::planner::{Endpoint, LevelChoice, PlanRequest};
use protocol::msg::JobStatus;
use protocol::query::get_json;
use reach::experiment::{learn, run, teach};
use reach::stages::workspace_root;
use reach::world::World;

const KAPPAS: [f64; 3] = [1.0, 2.0, 3.0];

/// Learn at [`KAPPAS`], teleporting the arm to each run's start (deterministic starts).
fn learn_request(cmp: &str) -> LearnRequest {
    let mut req = LearnRequest::new(cmp, KAPPAS.to_vec());
    req.options.reset_to_start = true;
    req
}

async fn plan(world: &World, req: &PlanRequest) -> Result<PlanReply, protocol::query::QueryError> {
    get_json(
        &world.session,
        &world.keys.planner_plan(),
        Some(("reach/PlanRequest", req)),
        Duration::from_secs(30),
    )
    .await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn task12_and_task21_are_found_switch_demonstrations_and_track_compliantly() {
    let (world, _data) = support::world(&[]).await;
    let scenario = workspace_root().join("scenarios/default.toml");
    // Task1 and Task2: the scenario's first two movements (the rest of the library is `reach paper`'s).
    let movements = reach::scenario::movements(&scenario).unwrap()[..2].to_vec();
    let (a, b) = (movements[0].name.clone(), movements[1].name.clone());
    let exec = ExecutorClient::new(&world.session, &world.keys);
    let learner = LearnerClient::new(&world.session, &world.keys);
    let db = DbClient::new(&world.session, &world.keys);
    let opts = RunOptions::default();

    for m in &movements {
        teach(&world.session, &world.keys, scenario.to_str().unwrap(), &m.name, &m.start).await.unwrap();
        learn(&learner, &learn_request(&m.name)).await.unwrap();
    }
    let build = db.build_and_wait(&BuildRequest::default(), Duration::from_secs(120)).await.unwrap();
    assert_eq!(build.status, BuildStatus::Ready, "{build:?}");

    // The demonstrated movements with C_low + τ_ff: the reference for the synthesized ones.
    let mut demonstrated = [0.0; 3];
    for (i, kappa) in KAPPAS.iter().enumerate() {
        for name in [&a, &b] {
            let job = run(&exec, name, *kappa, Controller::LowWithFeedForward, &opts, false).await.unwrap();
            demonstrated[i] += job.tracking.unwrap().sum_mean / 2.0;
        }
    }

    for (task, from, to) in [("Task12", &a, &b), ("Task21", &b, &a)] {
        let req = PlanRequest {
            from: Endpoint::Start(from.clone()),
            to: Endpoint::Final(to.clone()),
            kappa: 1.0,
            level: LevelChoice::Auto,
            all_kappas: true,
            name: Some(task.to_lowercase()),
            store: true,
        };
        let reply = plan(&world, &req).await.unwrap();
        let p = &reply.plan;
        eprintln!(
            "{task}: level {} of tried {:?}, {} nodes, log P {:.3}, through {:?}, switches {:?}; plan {:.2} ms",
            p.level,
            p.levels_tried,
            p.path.len(),
            p.log_probability,
            p.demonstrations,
            p.switches,
            reply.plan_ms
        );
        // It really switches from one demonstration to the other.
        assert_eq!(p.demonstrations, [from.clone(), to.clone()]);
        assert!(p.switches.iter().any(|s| &s.from == from && &s.to == to), "{:?}", p.switches);
        // It starts and ends exactly at the demonstrations' endpoints (the database's own samples).
        let stored = db.cmp(&task.to_lowercase()).await.unwrap();
        assert!(matches!(stored.provenance, Provenance::Synthesized { .. }));
        assert_eq!(stored.time_scales, KAPPAS);
        let synth = Cmp::from_json(&stored.body.to_string()).unwrap();
        let demo_from = Cmp::from_json(&db.cmp(from).await.unwrap().body.to_string()).unwrap();
        assert_eq!(synth.kinematic().start(), demo_from.kinematic().start());
        let last = &p.sequence.last().unwrap().state;
        let goal: Vec<f64> = (0..7).map(|j| last[2 * j]).collect();
        assert_eq!(synth.kinematic().goal(), goal.as_slice());

        let mut sums = Vec::new();
        for (i, kappa) in KAPPAS.iter().enumerate() {
            let job = run(&exec, &task.to_lowercase(), *kappa, Controller::LowWithFeedForward, &opts, false)
                .await
                .unwrap();
            assert_eq!(job.status, JobStatus::Completed, "{job:?}");
            let s = job.tracking.unwrap().sum_mean;
            eprintln!(
                "{task} κ {kappa}: C_low + τ_ff {s:.2} (demonstrated {:.2}, ratio {:.2})",
                demonstrated[i],
                s / demonstrated[i]
            );
            sums.push(s);
        }
        // The synthesized torques carry over through the switch: C_low + τ_ff on the synthesized movement
        // errs far less than C_low alone on it. How it compares with the demonstrated movements (the
        // paper: 1.5-2.2x) is a prediction the report sets beside the paper's, not asserted here.
        let low = run(&exec, &task.to_lowercase(), 1.0, Controller::Low, &opts, false).await.unwrap();
        let low = low.tracking.unwrap().sum_mean;
        let worst = sums.iter().copied().fold(0.0, f64::max) / demonstrated[0];
        let spread =
            sums.iter().copied().fold(0.0, f64::max) / sums.iter().copied().fold(f64::INFINITY, f64::min);
        eprintln!(
            "{task}: C_low {low:.1} / C_low + τ_ff {:.2} at κ 1 = {:.0}x; worst Σ / demonstrated at κ 1 = \
             {worst:.2}, largest / smallest over κ {spread:.2}",
            sums[0],
            low / sums[0]
        );
        assert!(low >= 10.0 * sums[0], "{task}: C_low {low:.2} is not 10x C_low + τ_ff {:.2}", sums[0]);
    }

    // Clear errors.
    let mut bad = PlanRequest {
        from: Endpoint::Start("nope".into()),
        to: Endpoint::Final(b.clone()),
        kappa: 1.0,
        level: LevelChoice::Auto,
        all_kappas: false,
        name: None,
        store: false,
    };
    let e = plan(&world, &bad).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unknown_id", "{e}");
    bad.from = Endpoint::Start(a.clone());
    bad.kappa = 1.5;
    let e = plan(&world, &bad).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "not_learned", "{e}");
    bad.kappa = 1.0;
    bad.from = Endpoint::Q(vec![3.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let e = plan(&world, &bad).await.unwrap_err();
    assert!(e.remote().unwrap().error.contains("outside its limits"), "{e}");
    // Selector parameters work too.
    let sel = format!("{}?from=start:{a};to=final:{b};kappa=2;store=false", world.keys.planner_plan());
    let r: PlanReply = get_json::<(), _>(&world.session, &sel, None, Duration::from_secs(30)).await.unwrap();
    assert_eq!(r.revision, None);
    assert_eq!(r.plan.kappa, 2.0);
}
