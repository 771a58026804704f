//! Criterion benchmarks of the primitives hot paths (targets and figures in docs/BENCHMARKS.md,
//! "## primitives"): fitting a 7-DoF, 1000-sample, 2 s reach with 50 basis functions, rolling it out for
//! 1000 steps, and one real-time step.
//!
//! Run with `cargo bench -p primitives -- --output-format bencher`.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use primitives::{Cmp, CmpRunner, Dmp, DmpConfig, DmpRunner, Integrator, Regression};

const DOF: usize = 7;
const SAMPLES: usize = 1000;
const DURATION: f64 = 2.0;

/// A smooth 7-DoF, 2 s reach (minimum-jerk with a bump), as in the tests.
fn reach(t: f64) -> Vec<f64> {
    let u = (t / DURATION).clamp(0.0, 1.0);
    let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
    (0..DOF)
        .map(|j| {
            let sign = if j % 2 == 0 { 1.0 } else { -1.0 };
            -0.3 + 0.1 * j as f64
                + (0.2 + 0.15 * j as f64) * s
                + sign * 0.1 * (2.0 * std::f64::consts::PI * s).sin()
        })
        .collect()
}

fn data() -> (Vec<f64>, Vec<Vec<f64>>) {
    let times: Vec<f64> = (0..SAMPLES).map(|k| DURATION * k as f64 / (SAMPLES - 1) as f64).collect();
    let samples = times.iter().map(|&t| reach(t)).collect();
    (times, samples)
}

fn benches(c: &mut Criterion) {
    let (times, samples) = data();
    let config = DmpConfig::default();
    let (dmp, _) = Dmp::fit(&times, &samples, &config, Regression::default()).unwrap();

    c.bench_function("fit_ridge_7dof_1000samples_50basis", |b| {
        b.iter(|| Dmp::fit(black_box(&times), black_box(&samples), &config, Regression::default()).unwrap())
    });
    c.bench_function("fit_lwr_7dof_1000samples_50basis", |b| {
        b.iter(|| Dmp::fit(black_box(&times), black_box(&samples), &config, Regression::Lwr).unwrap())
    });
    let mut scratch = vec![0.0; dmp.n_basis()];
    let mut out = vec![0.0; DOF];
    let mut x = 1.0f64;
    c.bench_function("forcing_term_7dof_50basis", |b| {
        b.iter(|| {
            x = if x < 0.14 { 1.0 } else { x * 0.999 };
            dmp.forcing_term_into(black_box(x), &mut scratch, &mut out);
            black_box(out[0])
        })
    });
    let basis = dmp.basis().clone();
    c.bench_function("basis_activate_50", |b| {
        b.iter(|| {
            x = if x < 0.14 { 1.0 } else { x * 0.999 };
            black_box(basis.activate(black_box(x), &mut scratch))
        })
    });
    // 1000 steps of 2 ms over the 2 s movement (1001 samples).
    let dt = DURATION / 1000.0;
    c.bench_function("rollout_1000steps_default_7dof", |b| {
        b.iter(|| black_box(&dmp).rollout(1.0, dt).unwrap())
    });
    c.bench_function("rollout_1000steps_rk4_7dof", |b| {
        b.iter(|| black_box(&dmp).rollout_with(1.0, dt, DURATION, Integrator::Rk4).unwrap())
    });
    c.bench_function("rollout_1000steps_euler_7dof", |b| {
        b.iter(|| black_box(&dmp).rollout_with(1.0, dt, DURATION, Integrator::SemiImplicitEuler).unwrap())
    });

    for (name, integrator) in
        [("step_rk4_7dof", Integrator::Rk4), ("step_euler_7dof", Integrator::SemiImplicitEuler)]
    {
        let mut runner = DmpRunner::with_integrator(&dmp, 1.0, integrator).unwrap();
        c.bench_function(name, |b| {
            b.iter(|| {
                if runner.is_finished() {
                    runner.reset();
                }
                runner.step(black_box(&dmp), 1e-3).unwrap();
                black_box(runner.position()[0])
            })
        });
    }

    let mut cmp = Cmp::new(dmp.clone());
    let torques: Vec<Vec<f64>> = samples.iter().map(|q| q.iter().map(|v| 20.0 * v.sin()).collect()).collect();
    let slow: Vec<f64> = times.iter().map(|t| 2.0 * t).collect();
    cmp.fit_torque(2.0, &slow, &torques, &config, Regression::default()).unwrap();
    let mut runner = CmpRunner::new(&cmp, 2.0).unwrap();
    c.bench_function("cmp_step_rk4_7dof", |b| {
        b.iter(|| {
            if runner.is_finished() {
                runner.reset();
            }
            runner.step(black_box(&cmp), 1e-3).unwrap();
            black_box(runner.feedforward_torque()[0])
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
