//! The paths the stages run, on one realistic fixture: a 7-DoF, 2.3 s reach recorded at 1 kHz, fitted
//! as the teach recorder fits it ([`Dmp::fit`], default constants, ridge), torques learned at κ = 1, 2, 3
//! as the torque learner learns them ([`Cmp::fit_torque`], start at rest), sampled as the database samples
//! ([`Dmp::rollout_at_times`] on a 10 ms grid, RK4 steps of at most 1 ms), stepped as the executor steps
//! ([`CmpRunner::step`] / [`DmpRunner::step`] every 1 ms control period), and the JSON the CMP travels as.
//!
//! Always checked: the JSON round trip is exact, and the paths agree with each other and with the data to
//! their stated accuracy. With `PRIMITIVES_GOLDEN_WRITE=<file>` every output is written in full f64
//! precision; with `PRIMITIVES_GOLDEN_COMPARE=<file>` a file written so is compared with this build's
//! outputs (largest absolute and relative difference per path, printed; `--nocapture` shows them), so that
//! a change of the crate's internals can show that the stages see the same numbers.

mod common;

use std::collections::BTreeMap;

use nalgebra::DMatrix;
use primitives::{Cmp, CmpRunner, Dmp, DmpConfig, DmpRunner, InitialVelocity, Integrator, Regression};

use common::{
    database_times, recorded_reach, recorded_torques, PERIOD, RECORDED_DOF as DOF, RECORDED_DURATION,
};

const KAPPAS: [f64; 3] = [1.0, 2.0, 3.0];

fn column_major(m: &DMatrix<f64>) -> Vec<f64> {
    m.as_slice().to_vec()
}

/// Every number in a JSON value, in document order.
fn numbers(value: &serde_json::Value, out: &mut Vec<f64>) {
    match value {
        serde_json::Value::Number(n) => out.push(n.as_f64().expect("f64")),
        serde_json::Value::Array(a) => a.iter().for_each(|v| numbers(v, out)),
        serde_json::Value::Object(o) => o.values().for_each(|v| numbers(v, out)),
        _ => {}
    }
}

/// The outputs of every product path, by name.
fn outputs() -> BTreeMap<String, Vec<f64>> {
    let mut out = BTreeMap::new();
    let (times, q) = recorded_reach();

    // Teach recorder: the kinematic DMP and its report.
    let (dmp, report) = Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap();
    assert!(report.worst_rmse() < 1e-4, "{report:?}");
    out.insert("fit.kinematic.weights".into(), column_major(&dmp.weights()));
    out.insert("fit.kinematic.report".into(), [report.rmse.clone(), report.max_error.clone()].concat());

    // Torque learner: a torque DMP per κ on the kinematic phase, started at rest.
    let mut cmp = Cmp::new(dmp.clone());
    let config = DmpConfig { initial_velocity: InitialVelocity::Zero, ..DmpConfig::default() };
    for kappa in KAPPAS {
        let (t, tau) = recorded_torques(kappa);
        let r = cmp.fit_torque(kappa, &t, &tau, &config, primitives::TORQUE_REGRESSION).unwrap();
        // Started at rest against the data's initial slope: errors up to ≈ 0.5 N·m near the start.
        assert!(r.worst_rmse() < 0.2, "κ {kappa}: {r:?}");
        out.insert(
            format!("fit.torque.k{kappa}.weights"),
            column_major(&cmp.torque(kappa).unwrap().weights()),
        );
        out.insert(format!("fit.torque.k{kappa}.report"), [r.rmse, r.max_error].concat());
    }

    // The JSON the CMP is stored and sent as: exact round trip.
    let text = cmp.to_json().unwrap();
    let back = Cmp::from_json(&text).unwrap();
    assert_eq!(back, cmp);
    assert_eq!(back.to_json().unwrap(), text);
    let mut all = Vec::new();
    numbers(&serde_json::from_str(&text).unwrap(), &mut all);
    out.insert("json.numbers".into(), all);

    // Database: κ = 1 kinematics and the torques at κ at the phases of the 10 ms grid.
    let grid = database_times(dmp.duration());
    for kappa in KAPPAS {
        let scaled: Vec<f64> = grid.iter().map(|t| t * kappa).collect();
        let kin = back.kinematic().rollout_at_times(kappa, &scaled, PERIOD, Integrator::Rk4).unwrap();
        let tau =
            back.torque(kappa).unwrap().rollout_at_times(kappa, &scaled, PERIOD, Integrator::Rk4).unwrap();
        assert_eq!(kin.phases, tau.phases, "one phase");
        let name = format!("database.k{kappa}");
        out.insert(format!("{name}.phases"), kin.phases.clone());
        out.insert(format!("{name}.positions"), column_major(&kin.positions));
        out.insert(format!("{name}.velocities"), column_major(&kin.velocities));
        out.insert(format!("{name}.accelerations"), column_major(&kin.accelerations));
        out.insert(format!("{name}.torques"), column_major(&tau.positions));
        // The sampled movement reproduces the demonstration (κ = 1: the recorded samples every 10 ms).
        if kappa == 1.0 {
            for (k, &t) in grid.iter().enumerate() {
                for (j, demo) in common::reach(t, RECORDED_DURATION, DOF).into_iter().enumerate() {
                    assert!((kin.positions[(k, j)] - demo).abs() < 1e-3, "t {t}, joint {j}");
                }
            }
        }
    }

    // Executor: the reference stepped every control period, with and without feed-forward.
    for kappa in KAPPAS {
        let mut runner = CmpRunner::new(&back, kappa).unwrap();
        let (mut position, mut velocity, mut acceleration, mut torque) = (vec![], vec![], vec![], vec![]);
        while !runner.is_finished() {
            runner.step(&back, PERIOD).unwrap();
            position.extend_from_slice(runner.position());
            velocity.extend_from_slice(runner.velocity());
            acceleration.extend_from_slice(runner.acceleration());
            torque.extend_from_slice(runner.feedforward_torque());
        }
        let end = &position[position.len() - DOF..];
        for (j, (&e, &g)) in end.iter().zip(back.kinematic().goal()).enumerate() {
            assert!((e - g).abs() < 1e-2, "κ {kappa}, joint {j}: ends at {e}, goal {g}");
        }
        let name = format!("executor.cmp.k{kappa}");
        out.insert(format!("{name}.positions"), position);
        out.insert(format!("{name}.velocities"), velocity);
        out.insert(format!("{name}.accelerations"), acceleration);
        out.insert(format!("{name}.torques"), torque);
    }
    let mut runner = DmpRunner::new(back.kinematic(), 1.0).unwrap();
    let (mut position, mut velocity) = (vec![], vec![]);
    while !runner.is_finished() {
        runner.step(back.kinematic(), PERIOD).unwrap();
        position.extend_from_slice(runner.position());
        velocity.extend_from_slice(runner.velocity());
    }
    out.insert("executor.dmp.k1.positions".into(), position);
    out.insert("executor.dmp.k1.velocities".into(), velocity);

    // Figures: a rollout every 10 ms.
    let figure = back.kinematic().rollout(1.0, common::DATABASE_INTERVAL).unwrap();
    out.insert("figures.rollout.positions".into(), column_major(&figure.positions));
    out
}

/// Largest absolute difference, largest elementwise relative difference (`|a − b| / max(|a|, |b|)`), and
/// the largest absolute difference relative to the largest magnitude of the path.
fn differences(a: &[f64], b: &[f64]) -> (f64, f64, f64) {
    let (mut abs, mut rel, mut scale) = (0.0f64, 0.0f64, 0.0f64);
    for (&x, &y) in a.iter().zip(b) {
        let d = (x - y).abs();
        abs = abs.max(d);
        let m = x.abs().max(y.abs());
        if m > 0.0 {
            rel = rel.max(d / m);
        }
        scale = scale.max(m);
    }
    (abs, rel, if scale > 0.0 { abs / scale } else { 0.0 })
}

#[test]
fn product_paths() {
    let out = outputs();
    if let Some(path) = std::env::var_os("PRIMITIVES_GOLDEN_WRITE") {
        std::fs::write(&path, serde_json::to_string(&out).unwrap()).unwrap();
        eprintln!("wrote {} paths to {}", out.len(), path.to_string_lossy());
    }
    if let Some(path) = std::env::var_os("PRIMITIVES_GOLDEN_COMPARE") {
        let text = std::fs::read_to_string(&path).unwrap();
        let before: BTreeMap<String, Vec<f64>> = serde_json::from_str(&text).unwrap();
        assert_eq!(before.keys().collect::<Vec<_>>(), out.keys().collect::<Vec<_>>(), "the same paths");
        println!("| path | values | identical | max abs | max rel | max abs / max |value| |");
        println!("|---|---|---|---|---|---|");
        for (name, b) in &before {
            let a = &out[name];
            assert_eq!(a.len(), b.len(), "{name}: length");
            let identical = a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits());
            let (abs, rel, normwise) = differences(a, b);
            println!("| {name} | {} | {identical} | {abs:.2e} | {rel:.2e} | {normwise:.2e} |", a.len());
        }
    }
}
