//! Dynamics of the 7-DoF LWR 4+: forward dynamics (ABA), inverse dynamics (RNEA), mass matrix (CRBA),
//! gravity, and one full control period of the plant (`Plant::step`: the controller's CRBA + gravity, then
//! ABA with implicit friction, limits and measurement).
//!
//! `cargo bench -p plant-sim --bench dynamics -- --output-format bencher`; figures in docs/BENCHMARKS.md.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use plant_sim::dynamics::{self, DynamicsData};
use plant_sim::model::PlantSettings;
use plant_sim::{Plant, RobotModel};
use protocol::msg::robot::{RobotCommand, RobotMode, RobotState};

const Q: [f64; 7] = [0.1, 0.5, -0.3, -1.2, 0.4, 0.8, -0.2];
const QD: [f64; 7] = [0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2];
const TAU: [f64; 7] = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
const QDD: [f64; 7] = [0.5, -0.4, 0.3, -0.2, 0.1, 0.6, -0.7];

fn dynamics_benches(c: &mut Criterion) {
    let model = RobotModel::lwr4plus();
    let mut data = DynamicsData::new(&model);
    c.bench_function("forward_dynamics_aba_7dof", |b| {
        b.iter(|| dynamics::aba(&model, &mut data, black_box(&Q), black_box(&QD), black_box(&TAU))[6])
    });
    c.bench_function("inverse_dynamics_rnea_7dof", |b| {
        b.iter(|| dynamics::rnea(&model, &mut data, black_box(&Q), black_box(&QD), black_box(&QDD))[6])
    });
    c.bench_function("mass_matrix_crba_7dof", |b| {
        b.iter(|| dynamics::crba(&model, &mut data, black_box(&Q))[(6, 6)])
    });
    c.bench_function("gravity_7dof", |b| b.iter(|| dynamics::gravity(&model, &mut data, black_box(&Q))[1]));

    let mut plant = Plant::new(RobotModel::lwr4plus(), PlantSettings::default()).unwrap();
    plant.reset(&Q, None).unwrap();
    plant.set_mode(RobotMode::Impedance);
    let command = RobotCommand::impedance(0, &Q, &[1000.0; 7], &[0.7; 7], &[0.5; 7]);
    plant.apply_command(&command).unwrap();
    let mut state = RobotState::zeroed(7);
    c.bench_function("plant_step_7dof", |b| {
        b.iter(|| {
            plant.step();
            plant.state_into(&mut state);
            black_box(state.q[6])
        })
    });
}

criterion_group!(benches, dynamics_benches);
criterion_main!(benches);
