//! Runs one hot path of the benchmarks a fixed number of times, for instruction counting with
//! `valgrind --tool=callgrind` (see docs/BENCHMARKS.md, "## primitives"):
//! `cargo run --release -p primitives --example profile_hot_paths -- fit|lwr|rollout|euler|rk4|activate|forcing|step_rk4|step_euler [iterations]`
//! (`activate`, `forcing` and the `step_*` workloads: 1000 calls per iteration; `step_*` are
//! `DmpRunner::step` of 1 ms, reset at the end of the movement as in the benchmarks).

use std::hint::black_box;

use primitives::{Dmp, DmpConfig, DmpRunner, Integrator, Regression};

const DOF: usize = 7;
const SAMPLES: usize = 1000;
const DURATION: f64 = 2.0;

/// The benchmarks' 7-DoF, 2 s reach (minimum-jerk with a bump).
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

fn main() {
    let mut args = std::env::args().skip(1);
    let what = args.next().unwrap_or_else(|| "fit".into());
    let iterations: usize = args.next().map(|s| s.parse().expect("iterations")).unwrap_or(10);
    let times: Vec<f64> = (0..SAMPLES).map(|k| DURATION * k as f64 / (SAMPLES - 1) as f64).collect();
    let samples: Vec<Vec<f64>> = times.iter().map(|&t| reach(t)).collect();
    let config = DmpConfig::default();
    let (dmp, report) = Dmp::fit(&times, &samples, &config, Regression::default()).expect("fit");
    let dt = DURATION / 1000.0;
    let phases: Vec<f64> = (0..1000).map(|k| 0.998f64.powi(k)).collect();
    // `PROFILE_TIMES=1`: also print the fastest and the median wall time of the iterations (on a shared
    // machine the fastest of many is the best estimate of the uncontended time).
    let timed = std::env::var_os("PROFILE_TIMES").is_some();
    let mut elapsed = Vec::with_capacity(if timed { iterations } else { 0 });
    let mut check = 0.0;
    for _ in 0..iterations {
        let start = timed.then(std::time::Instant::now);
        check += match what.as_str() {
            "fit" => Dmp::fit(black_box(&times), black_box(&samples), &config, Regression::default())
                .expect("fit")
                .1
                .worst_rmse(),
            "lwr" => Dmp::fit(black_box(&times), black_box(&samples), &config, Regression::Lwr)
                .expect("fit")
                .1
                .worst_rmse(),
            "rollout" => black_box(&dmp).rollout(1.0, dt).expect("rollout").positions[(500, 3)],
            "euler" => {
                black_box(&dmp)
                    .rollout_with(1.0, dt, DURATION, Integrator::SemiImplicitEuler)
                    .expect("rollout")
                    .positions[(500, 3)]
            }
            "rk4" => {
                black_box(&dmp).rollout_with(1.0, dt, DURATION, Integrator::Rk4).expect("rollout").positions
                    [(500, 3)]
            }
            // 1000 calls each (as in the basis_activate_50 / forcing_term_7dof_50basis benchmarks).
            "activate" => {
                let mut scratch = vec![0.0; dmp.n_basis()];
                phases.iter().map(|&x| dmp.basis().activate(black_box(x), &mut scratch).sum).sum()
            }
            "forcing" => {
                let (mut scratch, mut out) = (vec![0.0; dmp.n_basis()], vec![0.0; DOF]);
                phases
                    .iter()
                    .map(|&x| {
                        dmp.forcing_term_into(black_box(x), &mut scratch, &mut out);
                        out[0]
                    })
                    .sum()
            }
            "step_rk4" | "step_euler" => {
                let integrator =
                    if what == "step_rk4" { Integrator::Rk4 } else { Integrator::SemiImplicitEuler };
                let mut runner = DmpRunner::with_integrator(&dmp, 1.0, integrator).expect("runner");
                let mut sum = 0.0;
                for _ in 0..1000 {
                    if runner.is_finished() {
                        runner.reset();
                    }
                    runner.step(black_box(&dmp), 1e-3).expect("step");
                    sum += runner.position()[0];
                }
                sum
            }
            other => panic!(
                "unknown workload {other}: fit, lwr, rollout, euler, rk4, activate, forcing, step_rk4 or step_euler"
            ),
        };
        if let Some(start) = start {
            elapsed.push(start.elapsed().as_secs_f64());
        }
    }
    if timed && !elapsed.is_empty() {
        elapsed.sort_by(f64::total_cmp);
        println!(
            "{what}: fastest {:.2} µs, median {:.2} µs per iteration ({iterations} iterations)",
            elapsed[0] * 1e6,
            elapsed[elapsed.len() / 2] * 1e6
        );
    }
    println!("{what} x{iterations}: check {check:.17e}, fit rmse {:.3e}", report.worst_rmse());
}
