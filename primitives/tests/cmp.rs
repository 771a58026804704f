//! Compliant movement primitives: torque DMPs per κ on the kinematic phase, lookup by κ, lockstep
//! execution and serialization.

// Matrix rows and DoF are indexed side by side; index loops read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

mod common;

use primitives::{
    Cmp, CmpRunner, Dmp, DmpConfig, DmpRunner, Integrator, PrimitivesError, Regression, FORMAT_VERSION,
};

const DOF: usize = 7;

/// "Measured" torques of the reach executed at κ: gravity-like load plus an inertial part that shrinks as
/// 1/κ² (the movement is κ times slower), sampled at 1 kHz of wall-clock time over κ·2 s. Like real
/// torques they start and end with a non-zero slope (the jerk of a minimum-jerk profile is not zero there).
fn torques_at(kappa: f64) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = (2000.0 * kappa) as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
    let torques = times
        .iter()
        .map(|&t| {
            let s = t / kappa;
            let q = common::reach(s, 2.0, DOF);
            let qdd = common::reach_acceleration(s, 2.0, DOF);
            (0..DOF).map(|j| 15.0 * q[j].sin() + 2.0 * qdd[j] / (kappa * kappa) + 0.5 * j as f64).collect()
        })
        .collect();
    (times, torques)
}

fn cmp_with_torques(kappas: &[f64]) -> Cmp {
    let (times, samples) = common::reach_samples(1000, 2.0, DOF);
    let (mut cmp, _) = Cmp::fit(&times, &samples, &DmpConfig::default(), Regression::default()).unwrap();
    for &kappa in kappas {
        let (t, tau) = torques_at(kappa);
        cmp.fit_torque(kappa, &t, &tau, &DmpConfig::default(), Regression::default()).unwrap();
    }
    cmp
}

/// Eq. 13: a torque trajectory recorded at κ is learned like a position trajectory with time divided by κ.
/// The torque DMP keeps the kinematic τ_dmp and runs at time scale κ, reproducing the recorded torques.
/// Measured RMSE 5.6e-4 / 1.0e-4 / 2.7e-5 N·m at κ = 0.5 / 1 / 2 (signals up to 37 N·m; the largest errors,
/// up to 3e-3 N·m, sit at the end where the data still has a slope the DMP must bring to rest); bounds
/// 1e-3 N·m RMSE and 5e-3 N·m per sample.
#[test]
fn torque_dmps_reproduce_recorded_torques_at_their_kappa() {
    let (times, samples) = common::reach_samples(1000, 2.0, DOF);
    let (mut cmp, _) = Cmp::fit(&times, &samples, &DmpConfig::default(), Regression::default()).unwrap();
    for kappa in [0.5, 1.0, 2.0] {
        let (t, tau) = torques_at(kappa);
        let report = cmp.fit_torque(kappa, &t, &tau, &DmpConfig::default(), Regression::default()).unwrap();
        assert!(report.worst_rmse() < 1e-3, "κ {kappa}: {:e}", report.worst_rmse());
        let torque = cmp.torque(kappa).unwrap();
        assert_eq!(torque.duration(), cmp.kinematic().duration());
        assert!((cmp.duration(kappa) - 2.0 * kappa).abs() < 1e-12);
        // Running the torque DMP at κ on the wall clock reproduces the samples.
        let r = torque.rollout_at_times(kappa, &t, 1e-3, Integrator::Rk4).unwrap();
        for k in (0..t.len()).step_by(7) {
            for j in 0..DOF {
                assert!((r.positions[(k, j)] - tau[k][j]).abs() < 5e-3, "κ {kappa}, t {}, dof {j}", t[k]);
            }
        }
    }
    assert_eq!(cmp.kappas(), vec![0.5, 1.0, 2.0]);
}

/// The CMP runner steps kinematics and torques on one phase: its outputs equal the two DMPs stepped
/// separately at κ (bit for bit: same phase values, same arithmetic), and the two DMPs' rollouts at κ
/// agree with it.
#[test]
fn cmp_runner_steps_kinematics_and_torques_in_lockstep() {
    let cmp = cmp_with_torques(&[2.0]);
    let kappa = 2.0;
    let mut both = CmpRunner::new(&cmp, kappa).unwrap();
    let mut kin = DmpRunner::new(cmp.kinematic(), kappa).unwrap();
    let torque = cmp.torque(kappa).unwrap();
    let mut tq = DmpRunner::new(torque, kappa).unwrap();
    while !both.is_finished() {
        both.step(&cmp, 1e-3).unwrap();
        kin.step(cmp.kinematic(), 1e-3).unwrap();
        tq.step(torque, 1e-3).unwrap();
        assert_eq!(both.phase(), kin.phase());
        assert_eq!(both.phase(), tq.phase());
        assert_eq!(both.position(), kin.position());
        assert_eq!(both.velocity(), kin.velocity());
        assert_eq!(both.acceleration(), kin.acceleration());
        assert_eq!(both.feedforward_torque(), tq.position());
    }
    assert!((both.time() - 4.0).abs() < 1e-9 && both.time_scale() == 2.0);
    let (kinematic, torques) =
        (cmp.kinematic().rollout(kappa, 1e-3).unwrap(), torque.rollout(kappa, 1e-3).unwrap());
    assert_eq!(kinematic.phases, torques.phases);
    let last = kinematic.len() - 1;
    for j in 0..DOF {
        // The same RK4 steps; the rollout's times are k·dt, the runner's a running sum (rounding apart).
        assert!((torques.positions[(last, j)] - both.feedforward_torque()[j]).abs() < 1e-10);
        assert!((kinematic.positions[(last, j)] - both.position()[j]).abs() < 1e-10);
    }
    both.reset();
    assert_eq!((both.time(), both.phase()), (0.0, 1.0));
    assert_eq!(both.position(), cmp.kinematic().start());
}

/// Past the end of the movement the runner's feed-forward torque keeps its value at the end, while the
/// torque DMP's own rollout beyond its data drifts (its last weights extrapolate: measured here 2.4 N·m by
/// 1.5 τ_dmp, 24-48 N·m on the stages' fixture); positions keep converging to the goal.
#[test]
fn the_feedforward_torque_holds_its_end_value_past_the_movement() {
    let cmp = cmp_with_torques(&[1.0]);
    let mut runner = CmpRunner::new(&cmp, 1.0).unwrap();
    while !runner.is_finished() {
        runner.step(&cmp, 1e-3).unwrap();
    }
    let at_end = runner.feedforward_torque().to_vec();
    for _ in 0..1000 {
        runner.step(&cmp, 1e-3).unwrap();
        assert_eq!(runner.feedforward_torque(), &at_end[..]);
    }
    let goal = cmp.kinematic().goal();
    let off = (0..DOF).map(|j| (runner.position()[j] - goal[j]).abs()).fold(0.0, f64::max);
    assert!(off < 1e-3, "positions {off} rad from the goal 1 s past the end");
}

/// κ keys: sorted, matched within a relative 1e-6, replaced on re-insert; a κ that was not learned is an
/// error listing the learned ones.
#[test]
fn kappa_keys_and_lookup_errors() {
    let mut cmp = cmp_with_torques(&[2.0, 0.5]);
    assert_eq!(cmp.kappas(), vec![0.5, 2.0]);
    let tau = cmp.torque(0.5).unwrap().clone();
    assert_eq!(cmp.torque(0.1 + 0.4 + 1e-12).unwrap(), &tau);
    let err = cmp.torque(1.0).unwrap_err();
    assert_eq!(err, PrimitivesError::KappaNotLearned { kappa: 1.0, learned: vec![0.5, 2.0] });
    let text = err.to_string();
    assert!(text.contains("kappa) = 1") && text.contains("[0.5, 2.0]"), "{text}");
    assert!(CmpRunner::new(&cmp, 1.5).is_err());
    // Insert under an existing key (within tolerance) replaces and returns the old DMP.
    let old = cmp.insert_torque(2.0 * (1.0 + 1e-9), tau.clone()).unwrap();
    assert!(old.is_some());
    assert_eq!(cmp.kappas(), vec![0.5, 2.0]);
    assert_eq!(cmp.remove_torque(0.5), Some(tau));
    assert_eq!(cmp.kappas(), vec![2.0]);
}

/// insert_torque accepts a DMP fitted directly on wall-clock samples at κ (duration κ·τ_dmp, run at time
/// scale 1) and stores it rescaled to τ_dmp (run at κ): the same dynamical system, so the same torques.
#[test]
fn insert_torque_rescales_wall_clock_dmps_and_rejects_foreign_phases() {
    let mut cmp = cmp_with_torques(&[]);
    let (t, tau) = torques_at(2.0);
    let (wall, _) = Dmp::fit(&t, &tau, &DmpConfig::default(), Regression::default()).unwrap();
    assert!((wall.duration() - 4.0).abs() < 1e-12);
    let direct = wall.rollout_with(1.0, 1e-3, 4.0, Integrator::Rk4).unwrap();
    cmp.insert_torque(2.0, wall).unwrap();
    let stored = cmp.torque(2.0).unwrap();
    assert_eq!(stored.duration(), 2.0);
    let rescaled = stored.rollout_with(2.0, 1e-3, 4.0, Integrator::Rk4).unwrap();
    // Identical up to the rounding of κ·τ (measured 0).
    assert!(common::max_abs_diff(&direct.positions, &rescaled.positions) < 1e-12);

    let other_phase = DmpConfig { alpha_x: 3.0, ..DmpConfig::default() };
    let (foreign, _) = Dmp::fit(&t, &tau, &other_phase, Regression::default()).unwrap();
    let err = cmp.insert_torque(2.0, foreign).unwrap_err();
    assert!(matches!(err, PrimitivesError::PhaseMismatch { .. }), "{err}");
    assert!(err.to_string().contains("alpha_x = 3"), "{err}");
    let (short, _) =
        Dmp::fit(&t[..3000], &tau[..3000], &DmpConfig::default(), Regression::default()).unwrap();
    let err = cmp.insert_torque(2.0, short).unwrap_err();
    assert!(err.to_string().contains("neither"), "{err}");
    let (two_dof, _) =
        Dmp::fit(&[0.0, 1.0, 2.0, 4.0], &[[0.0, 1.0]; 4][..], &DmpConfig::default(), Regression::default())
            .unwrap();
    assert!(matches!(cmp.insert_torque(2.0, two_dof), Err(PrimitivesError::DofMismatch { .. })));
    // fit_torque checks the span of the wall-clock samples and the phase constant.
    let err = cmp.fit_torque(1.0, &t, &tau, &DmpConfig::default(), Regression::default()).unwrap_err();
    assert!(matches!(err, PrimitivesError::DurationMismatch { .. }), "{err}");
    assert!(err.to_string().contains("span 4 s"), "{err}");
    let err = cmp.fit_torque(2.0, &t, &tau, &other_phase, Regression::default()).unwrap_err();
    assert!(matches!(err, PrimitivesError::PhaseMismatch { .. }));
    let narrow: Vec<Vec<f64>> = tau.iter().map(|r| r[..3].to_vec()).collect();
    let err = cmp.fit_torque(2.0, &t, &narrow, &DmpConfig::default(), Regression::default()).unwrap_err();
    assert!(matches!(err, PrimitivesError::DofMismatch { expected: 7, got: 3, .. }), "{err}");
    assert!(cmp.kappas().len() == 1);
}

/// Acceptance: serialization round trip. JSON carries format_version; reading gives back the same CMP.
/// serde_json writes the shortest representation that reads back to the same f64 and (with the workspace's
/// `float_roundtrip` feature) parses it back exactly, so the round trip is lossless: equal CMPs and DMPs,
/// bit-identical rollouts.
#[test]
fn serialization_round_trip() {
    let cmp = cmp_with_torques(&[0.5, 2.0]);
    let json = cmp.to_json().unwrap();
    let value: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(value["format_version"], FORMAT_VERSION);
    assert_eq!(value["torques"][1]["kappa"], 2.0);
    let back = Cmp::from_json(&json).unwrap();
    assert_eq!(back, cmp);
    assert_eq!(back.kappas(), cmp.kappas());
    for (a, b) in [(cmp.kinematic(), back.kinematic()), (cmp.torque(2.0).unwrap(), back.torque(2.0).unwrap())]
    {
        assert_eq!(a.rollout(2.0, 2e-3).unwrap(), b.rollout(2.0, 2e-3).unwrap());
    }
    // A second round trip is a fixed point: the text is identical.
    assert_eq!(back.to_json().unwrap(), json);
    // Through serde directly, e.g. embedded in another message.
    let via_serde: Cmp = serde_json::from_str(&serde_json::to_string(&cmp).unwrap()).unwrap();
    assert_eq!(via_serde, cmp);
    let dmp = cmp.kinematic();
    assert_eq!(&Dmp::from_json(&dmp.to_json().unwrap()).unwrap(), dmp);
}

/// A newer format_version is rejected with a clear error before anything else is read; inconsistent data
/// is rejected on load.
#[test]
fn newer_versions_and_corrupt_data_are_rejected() {
    let cmp = cmp_with_torques(&[2.0]);
    let mut value: serde_json::Value = serde_json::from_str(&cmp.to_json().unwrap()).unwrap();
    value["format_version"] = serde_json::json!(FORMAT_VERSION + 1);
    value["kinematic"] = serde_json::json!("something a future version writes");
    let err = Cmp::from_json(&value.to_string()).unwrap_err();
    assert_eq!(err, PrimitivesError::UnsupportedFormatVersion { what: "CMP", found: 2, supported: 1 });
    assert!(err.to_string().contains("format_version 2") && err.to_string().contains("up to 1"), "{err}");

    let mut dmp: serde_json::Value = serde_json::from_str(&cmp.kinematic().to_json().unwrap()).unwrap();
    dmp["format_version"] = serde_json::json!(7);
    assert!(matches!(
        Dmp::from_json(&dmp.to_string()),
        Err(PrimitivesError::UnsupportedFormatVersion { found: 7, .. })
    ));
    // Plain serde sees the version too (the rest of this DMP is intact).
    let err = serde_json::from_value::<Dmp>(dmp.clone()).unwrap_err();
    assert!(err.to_string().contains("format_version 7"), "{err}");

    dmp["format_version"] = serde_json::json!(1);
    dmp["weights"][3] = serde_json::json!([1.0, 2.0]);
    let err = Dmp::from_json(&dmp.to_string()).unwrap_err();
    assert!(err.to_string().contains("DoF 3 has 2 weights"), "{err}");
    let mut missing: serde_json::Value = serde_json::from_str(&cmp.to_json().unwrap()).unwrap();
    missing.as_object_mut().unwrap().remove("format_version");
    assert!(matches!(Cmp::from_json(&missing.to_string()), Err(PrimitivesError::InvalidData { .. })));
    let mut duplicate: serde_json::Value = serde_json::from_str(&cmp.to_json().unwrap()).unwrap();
    let entry = duplicate["torques"][0].clone();
    duplicate["torques"].as_array_mut().unwrap().push(entry);
    let err = Cmp::from_json(&duplicate.to_string()).unwrap_err();
    assert!(err.to_string().contains("two torque DMPs for kappa = 2"), "{err}");
}
