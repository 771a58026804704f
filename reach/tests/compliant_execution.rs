//! Paper section II across separate processes (plant, simulated human, recorder, database, executor, and
//! the torque learner as a one-shot process), on the default teaching scenario: Table I's upper half in
//! kind, compliance under a push, runs recorded and retrievable, aborted runs stored with their reason,
//! and clear errors.

mod support;

use std::time::Duration;

use protocol::client::DbClient;
use protocol::client::{ExecutorClient, LearnerClient};
use protocol::msg::executor::Controller;
use protocol::msg::executor::RunOutcome;
use protocol::msg::executor::{Push, RunOptions, RunSamples};
use protocol::msg::executor::{RunJob, RunRequest};
use protocol::msg::learner::LearnRequest;
use protocol::msg::JobStatus;
use protocol::recording::McapFile;
use reach::experiment::{learn, run, teach};
use reach::stages::workspace_root;

const KAPPAS: [f64; 3] = [1.0, 2.0, 3.0];

/// Learn at [`KAPPAS`], teleporting the arm to each run's start (deterministic starts).
fn learn_request(cmp: &str) -> LearnRequest {
    let mut req = LearnRequest::new(cmp, KAPPAS.to_vec());
    req.options.reset_to_start = true;
    req
}

fn sum(job: &RunJob) -> f64 {
    assert_eq!(job.status, JobStatus::Completed, "{job:?}");
    job.tracking.as_ref().expect("tracking").sum_mean
}

/// Per row, the largest joint difference between two runs of the same reference [rad].
fn deflection(a: &RunSamples, b: &RunSamples) -> Vec<f64> {
    (0..a.len().min(b.len()))
        .map(|k| a.row(&a.q, k).iter().zip(b.row(&b.q, k)).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max))
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn table_one_upper_half_compliance_recording_and_errors() {
    let (mut world, data) = support::world(&[]).await;
    let scenario = workspace_root().join("scenarios/default.toml");
    // Task1 and Task2: the scenario's first two movements (the rest of the library is `reach paper`'s).
    let movements = reach::scenario::movements(&scenario).unwrap()[..2].to_vec();
    let exec = ExecutorClient::new(&world.session, &world.keys);
    let learner = LearnerClient::new(&world.session, &world.keys);
    let db = DbClient::new(&world.session, &world.keys);
    let opts = RunOptions::default();

    let mut learned = Vec::new();
    for m in &movements {
        let name = &m.name;
        teach(&world.session, &world.keys, scenario.to_str().unwrap(), name, &m.start).await.unwrap();
        let report = learn(&learner, &learn_request(name)).await.unwrap();
        learned.push(report.clone());
        assert_eq!(report.learned_kappas, KAPPAS);
        for k in &report.kappas {
            // Torque DMP reproduction of the learned signal [N·m]: small against the 1-40 N·m it carries.
            assert!(k.fit.worst_rmse() < 0.5, "{name} κ {}: torque fit RMSE {}", k.kappa, k.fit.worst_rmse());
        }
        let high = sum(&run(&exec, name, 1.0, Controller::High, &opts, false).await.unwrap());
        let mut line = format!("{name}: C_high {high:.2}");
        for kappa in KAPPAS {
            let low = sum(&run(&exec, name, kappa, Controller::Low, &opts, false).await.unwrap());
            let ff =
                sum(&run(&exec, name, kappa, Controller::LowWithFeedForward, &opts, false).await.unwrap());
            line += &format!(" | κ {kappa}: C_low {low:.1}, C_low+τ_ff {ff:.2} ({:.1}x)", low / ff);
            if kappa == 1.0 {
                assert!(low >= 20.0 * high, "{line}: C_low must be ≥ 20x C_high");
            }
            assert!(ff <= low / 8.0, "{line}: C_low + τ_ff must be ≤ C_low / 8");
        }
        eprintln!("{line}");
    }

    // The other torque from the same C_high runs: no new run, the same run ids, another torque stored; a κ
    // never run cannot be learned again and the job says which.
    let name = &movements[0].name;
    let runs_before = db.runs(Some(name)).await.unwrap().len();
    let body_before = db.cmp(name).await.unwrap().body;
    let mut again = learn_request(name);
    again.target = protocol::msg::learner::Target::LowGainCompensated;
    again.reuse_runs = true;
    let report = learn(&learner, &again).await.unwrap();
    for (a, b) in report.kappas.iter().zip(&learned[0].kappas) {
        assert!(a.reused && !b.reused, "{a:?}");
        assert_eq!((a.kappa, a.job, a.run_id), (b.kappa, b.job, b.run_id));
    }
    assert_eq!(db.runs(Some(name)).await.unwrap().len(), runs_before, "a reused run was run again");
    let stored = db.cmp(name).await.unwrap();
    assert_ne!(stored.body, body_before, "the compensated torque is the commanded one");
    assert_eq!(stored.fit_report["torque"]["2"]["target"], "low_gain_compensated");
    again.kappas = vec![4.0];
    let job = learner.learn(&again, Duration::from_secs(30), |_| {}).await.unwrap();
    assert_eq!(job.status, JobStatus::Failed, "{job:?}");
    assert!(job.error.as_deref().unwrap_or("").contains("kappa = 4"), "{job:?}");
    // Back to the paper's torque, again from the same runs.
    let mut back = learn_request(name);
    back.reuse_runs = true;
    learn(&learner, &back).await.unwrap();
    assert_eq!(db.cmp(name).await.unwrap().body, body_before, "the same runs give the same torque");

    // Compliance: the same push deflects the arm ≥ 10x more under C_low + τ_ff than under C_high, and the
    // arm returns to its path. 5 N·m on A4 for 0.2 s, 1 s into the 2.4 s movement.
    let name = &movements[0].name;
    let mut torque = vec![0.0; 7];
    torque[3] = 5.0;
    let pushed =
        RunOptions { push: Some(Push { at: 1.0, torque, duration: 0.2 }), hold_after: 0.5, ..opts.clone() };
    let calm = RunOptions { hold_after: 0.5, ..opts.clone() };
    let mut peak = Vec::new();
    for c in [Controller::High, Controller::LowWithFeedForward] {
        let a = run(&exec, name, 1.0, c, &calm, true).await.unwrap();
        let b = run(&exec, name, 1.0, c, &pushed, true).await.unwrap();
        let d = deflection(a.samples.as_ref().unwrap(), b.samples.as_ref().unwrap());
        let max = d.iter().copied().fold(0.0, f64::max);
        let end = *d.last().unwrap();
        eprintln!("{}: push deflection max {max:.2e} rad, at the end {end:.2e} rad", c.as_str());
        assert!(end < 0.05 * max, "{}: the arm did not return to its path ({end} of {max} rad)", c.as_str());
        peak.push(max);
    }
    assert!(peak[1] >= 10.0 * peak[0], "deflection C_low+τ_ff {} vs C_high {}", peak[1], peak[0]);

    // Runs are recorded and retrievable.
    let runs = db.runs(Some(name)).await.unwrap();
    assert!(runs.len() >= 3 + 7 + 4, "{} runs of {name}", runs.len());
    let last = runs.iter().max_by_key(|r| r.id).unwrap();
    let file = McapFile::open(&data.path().join(last.recording.as_ref().unwrap())).unwrap();
    let channels = file.channels().unwrap();
    assert_eq!(channels.len(), 1);
    assert_eq!(channels[0].schema_name.as_deref(), Some("reach_msgs/msg/TrackingSample"));

    // An aborted run is stored as aborted, with its reason: C_low cannot hold 1 mrad.
    let strict = RunOptions { error_bound: 1e-3, ..opts.clone() };
    let job = run(&exec, name, 1.0, Controller::Low, &strict, false).await.unwrap();
    assert_eq!(job.status, JobStatus::Aborted);
    let stored = db.run(job.run_id.unwrap()).await.unwrap();
    match stored.outcome {
        RunOutcome::Aborted(reason) => assert!(reason.contains("from its setpoint"), "{reason}"),
        o => panic!("stored as {o:?}"),
    }

    // Clear errors: unknown CMP, κ not learned, robot not answering.
    let req = |cmp: &str, kappa: f64, controller| RunRequest {
        cmp: cmp.into(),
        kappa,
        controller,
        ..RunRequest::default()
    };
    let e = exec.start(&req("nope", 1.0, Controller::High)).await.unwrap_err();
    let r = e.remote().unwrap();
    assert_eq!(r.kind, "unknown_id");
    assert!(r.error.contains(name), "{}", r.error);
    let e = exec.start(&req(name, 1.5, Controller::LowWithFeedForward)).await.unwrap_err();
    let r = e.remote().unwrap();
    assert_eq!(r.kind, "not_learned");
    assert!(r.error.contains("[1.0, 2.0, 3.0]"), "{}", r.error);
    // Finite but absurd values are refused at the edge, naming the field and its range (they once
    // panicked the run thread or ran an approach that never ended).
    let absurd = |f: &dyn Fn(&mut RunRequest)| {
        let mut r = req(name, 1.0, Controller::High);
        f(&mut r);
        r
    };
    for (r, field) in [
        (absurd(&|r| r.options.state_timeout = 1e308), "state_timeout"),
        (absurd(&|r| r.options.approach_speed = 1e-300), "approach_speed"),
        (absurd(&|r| r.options.hold_after = 1e308), "hold_after"),
        (absurd(&|r| r.kappa = 1e308), "kappa"),
    ] {
        let e = exec.start(&r).await.unwrap_err();
        let remote = e.remote().unwrap();
        assert_eq!(remote.kind, "bad_request", "{field}: {e}");
        assert!(remote.error.contains(field) && remote.error.contains('['), "{field}: {e}");
    }
    let mut long = learn_request(name);
    long.run_limit_s = 1e308;
    let e = learner.start(&long).await.unwrap_err();
    assert!(e.to_string().contains("run_limit_s"), "{e}");
    // A torque learned for one C_low is refused under another (here C_high / 10); C_low alone runs.
    let mut other = req(name, 1.0, Controller::LowWithFeedForward);
    other.options.gains.low_ratio = 10.0;
    let e = exec.start(&other).await.unwrap_err();
    let r = e.remote().unwrap();
    assert_eq!(r.kind, "bad_request");
    assert!(r.error.contains("learned for other gains") && r.error.contains("100"), "{}", r.error);
    // The learner's clear errors: a request it refuses at once, an unknown job, and a job for a CMP that
    // does not exist, which fails with the reason.
    let e = learner.start(&LearnRequest::new(name.as_str(), vec![])).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "bad_request", "{e}");
    let e = learner.status(999).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unknown_id", "{e}");
    let job = learner.learn(&learn_request("nope"), Duration::from_secs(30), |_| {}).await.unwrap();
    assert_eq!(job.status, JobStatus::Failed, "{job:?}");
    assert!(job.error.as_deref().unwrap_or("").contains("nope"), "{job:?}");

    world.plant.stop();
    tokio::time::sleep(Duration::from_millis(300)).await;
    let e = exec.start(&req(name, 1.0, Controller::High)).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unavailable", "{e}");
}
