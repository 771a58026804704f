//! Criterion benchmarks of what the stages run, on the fixture of `tests/product_paths.rs`: a 7-DoF,
//! 2.3 s reach recorded at 1 kHz (2301 samples), 50 basis functions; ridge regression for kinematic DMPs,
//! output-error least squares for torque DMPs (`primitives::TORQUE_REGRESSION`), as the stages fit them.
//!
//! * `fit_kinematic_7dof_2301_samples` — [`Dmp::fit`] as the teach recorder and the planner fit a
//!   demonstration (finite differences, regression, the fit report's rollout).
//! * `fit_torque_7dof_kappa2_4601_samples` — [`Cmp::fit_torque`] as the torque learner learns the torques
//!   recorded at κ = 2 (start at rest).
//! * `database_sample_7dof_kappa{1,2,3}` — [`Dmp::rollout_at_times`] as the database samples a torque DMP:
//!   at κ, on the 10 ms grid scaled by κ, RK4 steps of at most 1 ms (231 samples, 2300 κ steps).
//! * `cmp_runner_step_7dof_1ms` — one 1 ms [`CmpRunner::step`] at κ = 1, the executor's control period
//!   (restarted at the end of the movement).
//! * `cmp_runner_movement_7dof_kappa1` — the whole movement stepped so (2300 steps).
//!
//! Run with `cargo bench -p primitives -- --output-format bencher`.

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use primitives::{Cmp, CmpRunner, Dmp, DmpConfig, InitialVelocity, Integrator, Regression};

use common::{database_times, recorded_reach, recorded_torques, PERIOD};

fn benches(c: &mut Criterion) {
    let config = DmpConfig::default();
    let torque_config = DmpConfig { initial_velocity: InitialVelocity::Zero, ..config };
    let (times, q) = recorded_reach();
    let (dmp, _) = Dmp::fit(&times, &q, &config, Regression::default()).unwrap();
    let mut cmp = Cmp::new(dmp.clone());
    for kappa in [1.0, 2.0, 3.0] {
        let (t, tau) = recorded_torques(kappa);
        cmp.fit_torque(kappa, &t, &tau, &torque_config, primitives::TORQUE_REGRESSION).unwrap();
    }

    c.bench_function("fit_kinematic_7dof_2301_samples", |b| {
        b.iter(|| Dmp::fit(black_box(&times), black_box(&q), &config, Regression::default()).unwrap())
    });
    let (slow_times, slow_torques) = recorded_torques(2.0);
    let mut target = Cmp::new(dmp.clone());
    c.bench_function("fit_torque_7dof_kappa2_4601_samples", |b| {
        b.iter(|| {
            target
                .fit_torque(
                    2.0,
                    black_box(&slow_times),
                    black_box(&slow_torques),
                    &torque_config,
                    primitives::TORQUE_REGRESSION,
                )
                .unwrap()
        })
    });

    let grid = database_times(dmp.duration());
    for kappa in [1.0, 2.0, 3.0] {
        let torque = cmp.torque(kappa).unwrap();
        let scaled: Vec<f64> = grid.iter().map(|t| t * kappa).collect();
        c.bench_function(&format!("database_sample_7dof_kappa{kappa}"), |b| {
            b.iter(|| {
                black_box(torque)
                    .rollout_at_times(kappa, black_box(&scaled), PERIOD, Integrator::Rk4)
                    .unwrap()
            })
        });
    }

    let mut runner = CmpRunner::new(&cmp, 1.0).unwrap();
    c.bench_function("cmp_runner_step_7dof_1ms", |b| {
        b.iter(|| {
            if runner.is_finished() {
                runner.reset();
            }
            runner.step(black_box(&cmp), PERIOD).unwrap();
            black_box(runner.feedforward_torque()[0])
        })
    });
    c.bench_function("cmp_runner_movement_7dof_kappa1", |b| {
        b.iter(|| {
            runner.reset();
            let mut sum = 0.0;
            while !runner.is_finished() {
                runner.step(black_box(&cmp), PERIOD).unwrap();
                sum += runner.position()[3] + runner.feedforward_torque()[3];
            }
            black_box(sum)
        })
    });
}

criterion_group! {
    name = primitives;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(primitives);
