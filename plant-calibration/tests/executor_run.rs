//! The executor's run logic without zenoh: [`executor::run::execute`] drives the simulated LWR 4+ in
//! process, through the lockstep robot the plant calibration uses (`plant_calibration::robot`), which
//! keeps the robot contract as `plant-sim run` does. The physics are the real plant's; only the transport
//! is left out. It lives with the calibration tool, not in the executor's crate: the executor is
//! model-free and depends on no simulator, not even in its tests.

use executor::reference::Reference;
use executor::run::{execute, Robot};
use plant_calibration::robot::InProcessRobot;
use plant_sim::model::PlantSettings;
use primitives::{Cmp, Dmp, DmpConfig, Regression};
use protocol::msg::executor::{Controller, Push, RunOptions, RunOutcome};
use protocol::msg::robot::RobotMode;
use test_support::fixtures::min_jerk;

const START: [f64; 7] = [-0.4, 0.5, 0.1, -1.3, 0.1, 0.7, 0.0];
const GOAL: [f64; 7] = [0.3, 0.8, -0.2, -1.0, 0.3, 0.9, 0.4];

/// A 1.5 s minimum-jerk reach from [`START`] to [`GOAL`] as a kinematic CMP.
fn reach_cmp() -> Cmp {
    let times: Vec<f64> = (0..=300).map(|k| k as f64 * 0.005).collect();
    let q: Vec<Vec<f64>> = times
        .iter()
        .map(|t| START.iter().zip(GOAL).map(|(a, b)| a + (b - a) * min_jerk(t / 1.5)).collect())
        .collect();
    Cmp::new(Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap().0)
}

fn run(controller: Controller, options: &RunOptions) -> executor::run::RunResult {
    let mut robot = InProcessRobot::new(PlantSettings::default()).unwrap();
    let mut reference = Reference::kinematic(reach_cmp().kinematic().clone(), 1.0).unwrap();
    execute(&mut robot, &mut reference, controller, options).unwrap()
}

#[test]
fn a_run_tracks_every_period_and_the_low_gain_errs_more() {
    let options = RunOptions { reset_to_start: true, ..RunOptions::default() };
    let high = run(Controller::High, &options);
    let low = run(Controller::Low, &options);
    for r in [&high, &low] {
        assert_eq!(r.outcome, RunOutcome::Completed);
        // One row per 1 ms period of the 1.5 s movement, consecutive states, e(t) of eq. 20 per row.
        assert_eq!(r.samples.len(), 1501, "{}", r.samples.len());
        assert!(r.samples.seq.windows(2).all(|w| w[1] == w[0] + 1));
        assert_eq!(r.tracking.samples, 1501);
        let k = 700;
        let e: f64 = r
            .samples
            .row(&r.samples.q, k)
            .iter()
            .zip(r.samples.row(&r.samples.q_desired, k))
            .map(|(a, b)| (a - b).powi(2))
            .sum();
        assert_eq!(r.samples.tracking_error[k], e);
    }
    let (h, l) = (high.tracking.sum_mean, low.tracking.sum_mean);
    eprintln!("Σ of the means: C_high {h:.2}, C_low {l:.1} (1e-5 rad²)");
    // 20x softer: the lag grows by far more than 1 (between √20 and 20 for damping- and torque-type errors).
    assert!(l > 4.0 * h, "C_low {l} vs C_high {h}");
}

#[test]
fn a_run_without_a_teleport_approaches_the_start_first() {
    let mut robot = InProcessRobot::new(PlantSettings::default()).unwrap();
    robot.reset(&[0.0, 0.4, 0.0, -1.0, 0.0, 0.6, 0.0]).unwrap();
    let mut reference = Reference::kinematic(reach_cmp().kinematic().clone(), 1.0).unwrap();
    let r = execute(&mut robot, &mut reference, Controller::High, &RunOptions::default()).unwrap();
    assert_eq!(r.outcome, RunOutcome::Completed);
    // The movement starts where the approach brought the arm: within a few mrad of START.
    let first = r.samples.row(&r.samples.q, 0);
    let off = first.iter().zip(START).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(off < 0.01, "{off} rad from the start after the approach");
    assert_eq!(robot.state().mode, RobotMode::Hold, "the arm is left in hold");
}

#[test]
fn a_fault_aborts_with_its_reason_and_keeps_the_samples_so_far() {
    let strict = RunOptions { reset_to_start: true, error_bound: 1e-3, ..RunOptions::default() };
    let r = run(Controller::Low, &strict);
    match &r.outcome {
        RunOutcome::Aborted(reason) => assert!(reason.contains("from its setpoint"), "{reason}"),
        o => panic!("{o:?}"),
    }
    assert!(!r.samples.is_empty() && r.samples.len() < 1501, "{} rows", r.samples.len());
}

#[test]
fn a_push_deflects_the_compliant_arm_and_bad_options_are_refused() {
    let mut torque = vec![0.0; 7];
    torque[3] = 5.0;
    let calm = RunOptions { reset_to_start: true, ..RunOptions::default() };
    let pushed = RunOptions { push: Some(Push { at: 0.5, torque, duration: 0.2 }), ..calm.clone() };
    let (a, b) = (run(Controller::Low, &calm), run(Controller::Low, &pushed));
    let k = 650; // 0.15 s into the push
    let deflection = (a.samples.row(&a.samples.q, k)[3] - b.samples.row(&b.samples.q, k)[3]).abs();
    assert!(deflection > 1e-3, "the push moved A4 by {deflection} rad");

    let mut robot = InProcessRobot::new(PlantSettings::default()).unwrap();
    let mut reference = Reference::kinematic(reach_cmp().kinematic().clone(), 1.0).unwrap();
    let bad = RunOptions { state_timeout: f64::NAN, ..RunOptions::default() };
    let e = execute(&mut robot, &mut reference, Controller::High, &bad).unwrap_err().to_string();
    assert!(e.contains("state_timeout"), "{e}");
    let bad = RunOptions {
        push: Some(Push { at: 0.1, torque: vec![1.0; 3], duration: 0.1 }),
        ..RunOptions::default()
    };
    let e = execute(&mut robot, &mut reference, Controller::High, &bad).unwrap_err().to_string();
    assert!(e.contains("push.torque"), "{e}");
}
