//! The plant's physics over simulated seconds: energy conservation of the integrator, and holding a pose
//! at high and low gains.

// Joint-indexed loops read like the maths here.
#![allow(clippy::needless_range_loop)]

use plant_sim::model::{ModelSettings, PlantSettings};
use plant_sim::Plant;
use protocol::msg::robot::{HoldReason, RobotMode};
use robot_model::dynamics::{self, DynamicsData};
use robot_model::RobotModel;
use test_support::fixtures::lwr_without_limits;

/// Runs 10 s of a free arm (no friction, no gravity compensation, torque mode with zero torque, continuous
/// joints so that no limit is hit) and returns (max |E(t) − E(0)|, max kinetic energy) in J.
fn energy_drift(gravity: [f64; 3], q: &[f64], qd: &[f64], substeps: u32) -> (f64, f64) {
    let settings = PlantSettings {
        model: ModelSettings { gravity, ..ModelSettings::default().without_friction() },
        gravity_compensation: false,
        substeps,
        ..PlantSettings::default().exact_sensors()
    };
    let mut plant = Plant::new(lwr_without_limits(), settings).unwrap();
    plant.reset(q, Some(qd)).unwrap();
    plant.set_mode(RobotMode::Torque);
    let e0 = plant.energy();
    let (mut worst, mut max_kinetic) = (0.0f64, 0.0f64);
    for _ in 0..10_000 {
        plant.step();
        assert!(plant.limit_flags().iter().all(|f| *f == 0), "no limit may be hit");
        worst = worst.max((plant.energy() - e0).abs());
        max_kinetic = max_kinetic.max(dynamics::kinetic_energy(plant.model(), plant.q(), plant.qd()));
    }
    println!("substeps {substeps}: max |E − E0| = {worst:.3e} J, max kinetic energy {max_kinetic:.3} J");
    (worst, max_kinetic)
}

const QD0: [f64; 7] = [0.5, -0.3, 0.4, 0.6, -0.5, 0.8, 1.0];

/// Semi-implicit Euler is symplectic only for separable systems; with M(q) and explicit Coriolis terms its
/// energy error grows O(h) per unit time, so sub-steps shrink it proportionally. Measured over 10 s
/// (10 000 periods):
/// - zero gravity, the arm tumbling with ≈ 0.65 J: max |ΔE| = 6.5e-3 J (1.0 %), 10 sub-steps: 6.5e-4 J.
///   Bound: 2 % of the kinetic energy, and ≥ 5× smaller with 10 sub-steps.
/// - under gravity, the arm hanging from the shoulder (A2 near π, beyond the real limits) and swinging
///   chaotically with up to ≈ 8.6 J, the wrist reaching 17 rad/s: max |ΔE| = 0.47 J (5.5 %), 10 sub-steps:
///   0.073 J. Bound: 10 %, and ≥ 3× smaller with 10 sub-steps.
///
/// Under control (impedance, hold, teach) the controller's damping dominates this error.
#[test]
fn energy_drift_without_torque_and_friction_is_bounded() {
    let (worst, kinetic) = energy_drift([0.0; 3], &[0.3, 0.8, -0.4, -1.0, 0.5, 0.7, -0.2], &QD0, 1);
    assert!(kinetic > 0.5, "the arm must move ({kinetic} J)");
    assert!(worst < 0.02 * kinetic, "zero gravity: energy error {worst} J over 10 s");
    let (worst_10, _) = energy_drift([0.0; 3], &[0.3, 0.8, -0.4, -1.0, 0.5, 0.7, -0.2], &QD0, 10);
    assert!(worst_10 < worst / 5.0, "10 sub-steps: {worst_10} J vs {worst} J");

    let hanging = [0.0, std::f64::consts::PI - 0.5, 0.3, 0.4, -0.3, 0.5, 0.0];
    let (worst, kinetic) = energy_drift([0.0, 0.0, -9.81], &hanging, &QD0, 1);
    assert!(kinetic > 5.0, "the arm must swing ({kinetic} J)");
    assert!(worst < 0.1 * kinetic, "gravity: energy error {worst} J over 10 s");
    let (worst_10, _) = energy_drift([0.0, 0.0, -9.81], &hanging, &QD0, 10);
    assert!(worst_10 < worst / 3.0, "10 sub-steps: {worst_10} J vs {worst} J");
}

struct HoldResult {
    q_start: Vec<f64>,
    q_final: Vec<f64>,
    max_speed_last_second: f64,
    max_excursion: f64,
}

fn hold(stiffness: f64, gravity_compensation: bool, friction: bool, seconds: f64) -> HoldResult {
    let q_start = vec![0.2, 0.6, -0.3, -1.1, 0.4, 0.7, -0.2];
    let model = ModelSettings::default();
    let settings = PlantSettings {
        model: if friction { model } else { model.without_friction() },
        gravity_compensation,
        hold_stiffness: vec![stiffness],
        initial_q: Some(q_start.clone()),
        ..PlantSettings::default().exact_sensors()
    };
    let mut plant = Plant::new(RobotModel::lwr4plus(), settings).unwrap();
    assert_eq!((plant.mode(), plant.hold_reason()), (RobotMode::Hold, HoldReason::None));
    let steps = (seconds / plant.period()).round() as usize;
    let (mut max_speed, mut max_excursion) = (0.0f64, 0.0f64);
    for k in 0..steps {
        plant.step();
        for j in 0..7 {
            max_excursion = max_excursion.max((plant.q()[j] - q_start[j]).abs());
            assert!(plant.q()[j].is_finite());
        }
        if k + 1000 >= steps {
            max_speed = max_speed.max(plant.qd().iter().fold(0.0, |m, v| m.max(v.abs())));
        }
    }
    HoldResult { q_start, q_final: plant.q().to_vec(), max_speed_last_second: max_speed, max_excursion }
}

/// Without gravity compensation the hold settles where K (q_held − q) = g(q). Checked exactly at the final
/// q, and to first order against g(q_held)/K.
#[test]
fn hold_without_gravity_compensation_sags_by_g_over_k() {
    let model = RobotModel::lwr4plus();
    let mut data = DynamicsData::new(&model);
    for (stiffness, first_order_tolerance) in [(1000.0, 0.05), (50.0, f64::NAN)] {
        let r = hold(stiffness, false, false, 5.0);
        let g = dynamics::gravity(&model, &mut data, &r.q_final).clone();
        let g_start = dynamics::gravity(&model, &mut data, &r.q_start).clone();
        let mut worst_equilibrium = 0.0f64;
        let mut worst_first_order = 0.0f64;
        for j in 0..7 {
            let error = r.q_start[j] - r.q_final[j];
            worst_equilibrium = worst_equilibrium.max((stiffness * error - g[j]).abs());
            let predicted = g_start[j] / stiffness;
            worst_first_order =
                worst_first_order.max((error - predicted).abs() / (g_start.amax() / stiffness));
        }
        println!(
            "K = {stiffness}: sag on A2 {:.4} rad, |K e − g(q)| ≤ {worst_equilibrium:.2e} N·m, first order \
             |e − g(q_held)/K| / (max g / K) = {worst_first_order:.3}, last-second speed {:.1e} rad/s",
            r.q_start[1] - r.q_final[1],
            r.max_speed_last_second
        );
        // Settled after 5 s. At K = 50 the sag is large (≈ 0.7 rad on A2) and gravity softens the spring,
        // so the slowest mode decays slowly: 2e-6 rad/s left (a residual damping torque ≈ 3e-7 N·m).
        assert!(r.max_speed_last_second < 1e-5, "not settled: {}", r.max_speed_last_second);
        assert!(worst_equilibrium < 1e-5, "K e ≠ g(q): {worst_equilibrium}");
        if first_order_tolerance.is_finite() {
            // second-order term ≈ ‖∂g/∂q‖ ‖e‖ / K ≈ 26 · 0.026 / 1000 ≈ 7e-4 rad ≈ 3 % of max g / K
            assert!(worst_first_order < first_order_tolerance, "first order off by {worst_first_order}");
        }
    }
}

#[test]
fn hold_is_stable_at_high_and_low_gains_with_friction() {
    for stiffness in [1000.0, 50.0] {
        for compensation in [true, false] {
            let r = hold(stiffness, compensation, true, 5.0);
            println!(
                "K = {stiffness}, compensation {compensation}: max excursion {:.2e} rad, last-second speed {:.1e}",
                r.max_excursion, r.max_speed_last_second
            );
            assert!(r.max_speed_last_second < 1e-2, "K = {stiffness}: still moving");
            if compensation {
                // exact compensation: nothing moves at all
                assert!(r.max_excursion < 1e-9, "K = {stiffness}: moved {}", r.max_excursion);
            } else {
                assert!(r.max_excursion < 1.0, "K = {stiffness}: moved {}", r.max_excursion);
            }
        }
    }
}

#[test]
fn hold_is_stable_at_the_largest_accepted_stiffness() {
    let r = hold(5000.0, false, true, 2.0);
    assert!(
        r.max_speed_last_second < 1e-3 && r.max_excursion < 0.02,
        "{} {}",
        r.max_speed_last_second,
        r.max_excursion
    );
}
