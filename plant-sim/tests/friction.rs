//! The friction model against its physics (`docs/plant.md`, "Friction"): LuGre's stiction holds a joint
//! below the breakaway torque and lets it slide above; its presliding loop dissipates; the energy the arm
//! loses is the work of the friction the plant applied.

// Joint-indexed loops read like the maths here.
#![allow(clippy::needless_range_loop)]

use plant_sim::friction::FrictionLaw;
use plant_sim::model::{ModelSettings, PlantSettings};
use plant_sim::Plant;
use protocol::msg::robot::{Disturbance, RobotMode};
use robot_model::RobotModel;
use test_support::fixtures::lwr_without_limits;

const Q0: [f64; 7] = [0.2, 0.6, -0.3, -1.1, 0.4, 0.7, -0.2];

/// The arm in torque mode with zero torque (the robot compensating gravity), friction without drift.
fn free_arm(law: FrictionLaw) -> Plant {
    let settings = PlantSettings {
        model: ModelSettings { friction_law: law, friction_variation: 0.0, ..ModelSettings::default() },
        initial_q: Some(Q0.to_vec()),
        ..PlantSettings::default().exact_sensors()
    };
    let mut p = Plant::new(RobotModel::lwr4plus(), settings).unwrap();
    p.set_mode(RobotMode::Torque);
    p
}

/// How far A1 (a vertical axis: gravity does not act on it) moves under a torque ramped over 1 s to
/// `fraction` × its breakaway torque and then held 1 s, and its speed at the end. Ramped, so that the
/// bristles (an underdamped spring on the link's 2.4 kg·m²) do not overshoot as under a step.
fn push_a1(law: FrictionLaw, fraction: f64) -> (f64, f64, f64) {
    let mut p = free_arm(law);
    let breakaway = p.friction().parameters().stiction[0];
    let mut tau = vec![0.0; 7];
    for k in 0..2000 {
        tau[0] = fraction * breakaway * (k as f64 / 1000.0).min(1.0);
        p.apply_disturbance(&Disturbance { tau: tau.clone(), duration: 1e-3 }).unwrap();
        p.step();
    }
    (p.q()[0] - Q0[0], p.qd()[0], breakaway)
}

#[test]
fn stiction_holds_a_joint_below_breakaway_and_lets_it_slide_above() {
    let deflection = ModelSettings::default().presliding_deflection;
    // 90 % of F_s (above F_c = F_s / 1.3): the joint creeps along LuGre's presliding curve of a monotone
    // load, x(F) = −(F_s/σ0) ln(1 − F/F_s) (2.3 presliding deflections at 0.9 F_s), and holds there.
    let (moved, speed, breakaway) = push_a1(FrictionLaw::Lugre, 0.9);
    let presliding = -deflection * (1.0f64 - 0.9).ln();
    println!(
        "LuGre, 0.9 F_s = {:.3} N·m: moved {moved:.3e} rad (presliding curve {presliding:.3e}), speed {speed:.2e} rad/s",
        0.9 * breakaway
    );
    assert!(moved > 0.5 * presliding && moved < 1.5 * presliding, "{moved} rad vs {presliding}");
    assert!(speed.abs() < 1e-5, "{speed}");
    // 120 % of F_s: it breaks away and slides, past the Stribeck velocity.
    let (moved, speed, _) = push_a1(FrictionLaw::Lugre, 1.2);
    println!("LuGre, 1.2 F_s: moved {moved:.3e} rad, speed {speed:.2e} rad/s");
    assert!(moved > 100.0 * deflection && speed > 0.05, "{moved} rad, {speed} rad/s");
    // The memoryless smooth law has no stiction: 90 % of the same torque, above F_c, slides on.
    let (moved, speed, _) = push_a1(FrictionLaw::Smooth, 0.9);
    println!("smooth, 0.9 F_s: moved {moved:.3e} rad, speed {speed:.2e} rad/s");
    assert!(moved > 50.0 * deflection && speed > 1e-3, "{moved} rad, {speed} rad/s");
}

#[test]
fn the_presliding_loop_is_a_hysteresis_that_dissipates() {
    // Drive A1's bristles directly through a sinusoidal motion of half the presliding deflection (never
    // sliding): friction against position traces a closed loop whose area is the energy dissipated.
    let (_, mut friction) = ModelSettings { friction_variation: 0.0, ..ModelSettings::default() }
        .apply(&RobotModel::lwr4plus())
        .unwrap();
    let p = friction.parameters().clone();
    let amplitude = 0.5 * ModelSettings::default().presliding_deflection;
    let (omega, dt) = (std::f64::consts::TAU, 1e-4);
    let steps = (1.0 / dt) as usize;
    let (mut work, mut peak) = (0.0, 0.0f64);
    let (mut up, mut down) = (None, None);
    for k in 0..2 * steps {
        let t = k as f64 * dt;
        let v = amplitude * omega * (omega * (t + 0.5 * dt)).cos();
        let (f, _) = friction.torque_and_slope(0, v, dt);
        friction.advance(0, v, v, dt);
        if k >= steps {
            // The second cycle, after the start-up transient: work done against friction, the peak force,
            // and the force where the motion crosses the middle going up and coming down.
            work += f * v * dt;
            peak = peak.max(f.abs());
            let phase = (k - steps) as f64 / steps as f64;
            if up.is_none() {
                up = Some(f); // phase 0: q = 0, moving up
            }
            if down.is_none() && phase >= 0.5 {
                down = Some(f); // phase 1/2: q = 0, moving down
            }
        }
    }
    let (up, down) = (up.unwrap(), down.unwrap());
    println!("presliding loop: dissipated {work:.3e} J per cycle, peak {peak:.3} N·m, at q = 0: {up:.3} up / {down:.3} down");
    assert!(work > 0.0, "friction must dissipate over a closed loop: {work}");
    assert!(peak < p.stiction[0], "presliding stays below breakaway: {peak} vs {}", p.stiction[0]);
    // The loop's two branches: at the same position the force opposes the direction of motion.
    assert!(up > 0.0 && down < 0.0, "{up} / {down}");
    assert!(work < 4.0 * amplitude * p.stiction[0], "no more than sliding at F_s would dissipate");
}

#[test]
fn the_energy_the_arm_loses_is_the_work_of_the_friction_applied() {
    // A free, tumbling arm (no gravity, no torque, continuous joints) brought to rest by friction.
    for law in [FrictionLaw::Lugre, FrictionLaw::Smooth] {
        let settings = PlantSettings {
            model: ModelSettings {
                friction_law: law,
                friction_variation: 0.0,
                gravity: [0.0; 3],
                ..ModelSettings::default()
            },
            gravity_compensation: false,
            ..PlantSettings::default().exact_sensors()
        };
        let mut p = Plant::new(lwr_without_limits(), settings).unwrap();
        p.reset(&[0.3, 0.8, -0.4, -1.0, 0.5, 0.7, -0.2], Some(&[0.5, -0.3, 0.4, 0.6, -0.5, 0.8, 1.0]))
            .unwrap();
        p.set_mode(RobotMode::Torque);
        let e0 = p.energy();
        let mut work = 0.0;
        for _ in 0..2000 {
            p.step();
            work += (0..7).map(|j| p.friction_torque()[j] * p.qd()[j]).sum::<f64>() * 1e-3;
        }
        let lost = e0 - p.energy();
        println!("{law:?}: E0 {e0:.4} J, lost {lost:.4} J, friction work {work:.4} J");
        assert!(lost > 0.5 * e0, "friction must take most of the energy in 2 s: {lost} of {e0}");
        // Measured 0.4 % apart: the integrator's own error (~1 % of the kinetic energy over 10 s without
        // friction, `plant_physics`, so ~0.2 % over these 2 s) and the bristles' stored F_s²/(2σ0) per joint.
        assert!((lost - work).abs() < 0.01 * e0, "{law:?}: lost {lost} J, friction work {work} J");
    }
}
