//! The 1 kHz path never allocates: `Plant::step`, `Plant::state_into` on a sized state, `apply_command`
//! of a valid command, and the dynamics algorithms, in every mode, with friction, noise and sub-steps.
//! A counting global allocator (this test binary only) counts allocations on the test's thread.

// Joint-indexed loops read like the maths here.
#![allow(clippy::needless_range_loop)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use plant_sim::model::PlantSettings;
use plant_sim::Plant;
use protocol::msg::robot::{Disturbance, HoldReason, RobotCommand, RobotMode, RobotState};
use robot_model::dynamics::{self, DynamicsData};
use robot_model::RobotModel;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if COUNTING.with(Cell::get) {
            COUNT.with(|c| c.set(c.get() + 1));
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by `f` on this thread.
fn allocations(f: impl FnOnce()) -> usize {
    COUNT.with(|c| c.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    COUNT.with(Cell::get)
}

#[test]
fn the_control_path_allocates_nothing() {
    // sanity: the counter works
    assert!(allocations(|| drop(std::hint::black_box(vec![1u8; 16]))) >= 1);

    let settings = PlantSettings {
        noise_q: 1e-5,
        noise_qd: 1e-4,
        substeps: 3,
        ..PlantSettings::default().exact_sensors()
    };
    let mut plant = Plant::new(RobotModel::lwr4plus(), settings).unwrap();
    let mut state = RobotState::zeroed(plant.dof());
    let q0 = [0.1, 0.5, -0.2, -1.0, 0.3, 0.6, -0.1];
    plant.reset(&q0, None).unwrap();
    let command = RobotCommand::impedance(0, &q0, &[1000.0; 7], &[0.7; 7], &[0.5; 7]);
    let torque = RobotCommand::torque(0, &[0.1; 7]);
    let push = Disturbance { tau: vec![1.0; 7], duration: 0.01 };
    let n = allocations(|| {
        for mode in [RobotMode::Hold, RobotMode::Impedance, RobotMode::Teach, RobotMode::Torque] {
            plant.set_mode(mode);
            plant.apply_disturbance(&push).unwrap();
            for k in 0..500 {
                match mode {
                    RobotMode::Impedance => plant.apply_command(&command).unwrap(),
                    RobotMode::Torque => plant.apply_command(&torque).unwrap(),
                    _ => plant.apply_command(&RobotCommand::step(k)).unwrap(),
                }
                plant.step();
                plant.state_into(&mut state);
                std::hint::black_box(&state);
            }
        }
        plant.hold(HoldReason::Watchdog);
        plant.step();
        std::hint::black_box(plant.energy() + plant.flange_position()[2]);
    });
    assert_eq!(n, 0, "{n} allocations in 2001 periods");
    assert_eq!((state.seq, plant.seq()), (2000, 2001));

    let model = RobotModel::lwr4plus();
    let mut data = DynamicsData::new(&model);
    let (q, qd, tau) = ([0.1; 7], [0.2; 7], [1.0; 7]);
    let n = allocations(|| {
        dynamics::aba(&model, &mut data, &q, &qd, &tau);
        dynamics::rnea(&model, &mut data, &q, &qd, &tau);
        dynamics::nonlinear_effects(&model, &mut data, &q, &qd);
        dynamics::gravity(&model, &mut data, &q);
        dynamics::crba(&model, &mut data, &q);
        dynamics::forward_kinematics(&model, &mut data, &q);
        std::hint::black_box(dynamics::flange_position(&model, &q));
    });
    assert_eq!(n, 0, "{n} allocations in the dynamics algorithms");
}
