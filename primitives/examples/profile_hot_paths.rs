//! Runs one workload of the benchmarks (`benches/primitives.rs`, the stages' paths on the fixture of
//! `tests/product_paths.rs`) a fixed number of times, for instruction counts that a busy machine does not
//! disturb, e.g. with `valgrind --tool=callgrind` (the difference of `<workload> N` and `<workload> 0`,
//! divided by N):
//! `cargo run --release -p primitives --example profile_hot_paths -- fit|fit_torque|sample|step [iterations]`
//!
//! * `fit` — `Dmp::fit` of the recorded reach (2301 samples);
//! * `fit_torque` — `Cmp::fit_torque` of the torques recorded at κ = 2 (4601 samples);
//! * `sample` — the database's sampling of the torque DMPs at κ = 1, 2, 3 (`rollout_at_times`);
//! * `step` — the whole movement at κ = 1 stepped by a `CmpRunner`, 1 ms per step (2300 steps).

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use common::{database_times, recorded_reach, recorded_torques, PERIOD};
use primitives::{Cmp, CmpRunner, Dmp, DmpConfig, InitialVelocity, Integrator, Regression};

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_else(|| "fit".into());
    let iterations: usize = args.next().map(|s| s.parse().expect("iterations")).unwrap_or(10);
    let config = DmpConfig::default();
    let torque_config = DmpConfig { initial_velocity: InitialVelocity::Zero, ..config };
    let (times, q) = recorded_reach();
    let (dmp, _) = Dmp::fit(&times, &q, &config, Regression::default()).expect("fit");
    let mut cmp = Cmp::new(dmp.clone());
    let recordings: Vec<(f64, Vec<f64>, Vec<Vec<f64>>)> = [1.0, 2.0, 3.0]
        .into_iter()
        .map(|kappa| {
            let (t, tau) = recorded_torques(kappa);
            (kappa, t, tau)
        })
        .collect();
    for (kappa, t, tau) in &recordings {
        cmp.fit_torque(*kappa, t, tau, &torque_config, primitives::TORQUE_REGRESSION).expect("fit_torque");
    }
    let grid = database_times(dmp.duration());
    let mut check = 0.0;
    for _ in 0..iterations {
        check += match what.as_str() {
            "fit" => Dmp::fit(black_box(&times), black_box(&q), &config, Regression::default())
                .expect("fit")
                .1
                .worst_rmse(),
            "fit_torque" => {
                let (kappa, t, tau) = &recordings[1];
                cmp.fit_torque(
                    *kappa,
                    black_box(t),
                    black_box(tau),
                    &torque_config,
                    primitives::TORQUE_REGRESSION,
                )
                .expect("fit_torque")
                .worst_rmse()
            }
            "sample" => [1.0, 2.0, 3.0]
                .into_iter()
                .map(|kappa| {
                    let scaled: Vec<f64> = grid.iter().map(|t| t * kappa).collect();
                    let torque = cmp.torque(kappa).expect("torque");
                    let r = torque.rollout_at_times(kappa, black_box(&scaled), PERIOD, Integrator::Rk4);
                    r.expect("rollout").positions[(100, 3)]
                })
                .sum(),
            "step" => {
                let mut runner = CmpRunner::new(&cmp, 1.0).expect("runner");
                let mut sum = 0.0;
                while !runner.is_finished() {
                    runner.step(black_box(&cmp), PERIOD).expect("step");
                    sum += runner.position()[3] + runner.feedforward_torque()[3];
                }
                sum
            }
            other => panic!("unknown workload {other}: fit, fit_torque, sample or step"),
        };
    }
    println!("{what} x{iterations}: check {check:.17e}");
}
