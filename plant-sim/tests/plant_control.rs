//! The plant's contract with its clients: commands (accepted and rejected, with reasons and counters),
//! modes, limits, disturbances, reset, noise, the published state and info.

// Joint-indexed loops read like the maths here.
#![allow(clippy::needless_range_loop)]

use plant_sim::controller::ControlTarget;
use plant_sim::model::{ModelSettings, PlantSettings};
use plant_sim::{CommandError, Plant};
use protocol::msg::robot::{
    limit_flag, ClockMode, CommandKind, Disturbance, HoldReason, RobotCommand, RobotMode, RobotState,
};
use robot_model::dynamics::{self, DynamicsData};
use robot_model::RobotModel;

const Q0: [f64; 7] = [0.2, 0.6, -0.3, -1.1, 0.4, 0.7, -0.2];

fn plant_with(settings: PlantSettings) -> Plant {
    Plant::new(RobotModel::lwr4plus(), PlantSettings { initial_q: Some(Q0.to_vec()), ..settings }).unwrap()
}

fn plant() -> Plant {
    plant_with(PlantSettings::default().exact_sensors())
}

fn impedance(q: &[f64], k: f64) -> RobotCommand {
    RobotCommand::impedance(0, q, &[k; 7], &[0.7; 7], &[0.0; 7])
}

#[test]
fn starts_at_rest_in_hold_and_reports_every_field() {
    let p = plant();
    assert_eq!((p.dof(), p.seq(), p.time(), p.period()), (7, 0, 0.0, 0.001));
    assert_eq!((p.mode(), p.hold_reason()), (RobotMode::Hold, HoldReason::None));
    let mut s = RobotState::default(); // wrongly sized: state_into resizes
    p.state_into(&mut s);
    assert_eq!(s.dof(), 7);
    assert_eq!(s.q, Q0);
    assert_eq!(s.qd, [0.0; 7]);
    assert_eq!(s.q_desired, Q0);
    // before the first period the torques are the controller's output at the start: pure gravity compensation
    let mut data = DynamicsData::new(p.model());
    let g = dynamics::gravity(p.model(), &mut data, &Q0).clone();
    for j in 0..7 {
        assert!((s.tau_measured[j] - g[j]).abs() < 1e-12);
        assert!(s.tau_commanded[j].abs() < 1e-12);
    }
    assert_eq!(s.tau_external, [0.0; 7]);
    assert_eq!(s.limit_flags, [0; 7]);
    assert_eq!((s.commands_rejected, s.commands_late, s.commands_missed), (0, 0, 0));
    let mut p = p;
    p.counters_mut().late = 3;
    p.counters_mut().missed = 4;
    p.step();
    p.state_into(&mut s);
    assert_eq!((s.seq, s.time, s.commands_late, s.commands_missed), (1, 0.001, 3, 4));
}

#[test]
fn robot_info_describes_the_robot() {
    let p = plant();
    let info = p.robot_info("lwr", ClockMode::Lockstep, 0.05);
    assert_eq!(info.robot, "lwr");
    assert_eq!(info.dof(), 7);
    assert_eq!(info.joint_names[0], "joint_0");
    assert_eq!(info.limits[5].effort, 38.0);
    assert_eq!(info.urdf, robot_model::LWR4PLUS_URDF);
    assert!(info.simulated && info.gravity_compensation);
    assert_eq!((info.period, info.max_stiffness, info.watchdog_timeout), (0.001, 5000.0, 0.05));
    assert_eq!(info.clock, ClockMode::Lockstep);
}

#[test]
fn impedance_mode_starts_where_the_arm_is_and_follows_commands() {
    let mut p = plant();
    p.set_mode(RobotMode::Impedance);
    assert_eq!((p.mode(), p.hold_reason()), (RobotMode::Impedance, HoldReason::None));
    assert_eq!(p.target().q_desired, Q0);
    assert_eq!(p.target().stiffness, [1000.0; 7]);
    for _ in 0..100 {
        p.step();
    }
    let moved = p.q().iter().zip(&Q0).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    assert!(moved < 1e-12, "entering impedance must not move the arm ({moved} rad)");
    // a step to a new setpoint is tracked (gravity compensated: no steady-state error)
    let mut goal = Q0;
    goal[3] += 0.1;
    p.apply_command(&impedance(&goal, 1000.0)).unwrap();
    for _ in 0..2000 {
        p.step();
    }
    // ... up to the stiction dead band: the spring must overcome the breakaway friction F_s to move.
    let breakaway = p.friction().parameters().stiction[3] * p.friction().factor(3);
    assert!((p.q()[3] - goal[3]).abs() <= breakaway / 1000.0 + 1e-6, "{} (F_s = {breakaway} N·m)", p.q()[3]);
    // damping mapping: D_j = 2 ζ √(K M_jj(q)), M with armature, from the controller's own model
    let mut data = DynamicsData::new(p.controller_model());
    let m = dynamics::crba(p.controller_model(), &mut data, p.q_measured()).clone();
    p.step();
    for j in 0..7 {
        let expected = 2.0 * 0.7 * (1000.0 * m[(j, j)]).sqrt();
        assert!((p.controller_output().damping[j] - expected).abs() < 1e-6 * expected);
    }
    assert!(m[(6, 6)] > 0.01, "armature included");
}

fn assert_rejected(p: &mut Plant, cmd: &RobotCommand, expected: &str) {
    let before_target = p.target().clone();
    let before = p.counters().rejected;
    let err = p.apply_command(cmd).unwrap_err();
    assert_eq!(err.to_string(), expected);
    assert_eq!(p.counters().rejected, before + 1);
    assert_eq!(p.counters().last_rejection.as_deref(), Some(expected));
    assert_eq!(p.target(), &before_target, "a rejected command must leave the previous one in effect");
    assert_eq!(p.state().commands_rejected, before + 1);
}

#[test]
fn bad_commands_are_rejected_with_their_reason_and_counted() {
    let mut p = plant();
    // wrong mode
    assert_rejected(
        &mut p,
        &impedance(&Q0, 1000.0),
        "an impedance command while the robot is in hold mode; impedance commands need impedance mode \
         (switch modes on the mode key)",
    );
    assert_rejected(
        &mut p,
        &RobotCommand::torque(0, &[0.0; 7]),
        "a torque command while the robot is in hold mode; torque commands need torque mode (switch modes on \
         the mode key)",
    );
    p.set_mode(RobotMode::Impedance);
    let mut good = Q0;
    good[0] = 0.25;
    p.apply_command(&RobotCommand::impedance(0, &good, &[800.0; 7], &[0.5; 7], &[1.0; 7])).unwrap();
    let in_effect = p.target().clone();
    assert_eq!(in_effect.q_desired, good);

    let bad = |f: &dyn Fn(&mut RobotCommand)| {
        let mut c = RobotCommand::impedance(0, &Q0, &[1000.0; 7], &[0.7; 7], &[0.0; 7]);
        f(&mut c);
        c
    };
    let cases: Vec<(RobotCommand, &str)> = vec![
        (bad(&|c| c.q_desired.truncate(6)), "`q_desired` has 6 entries; expected 7 (one per joint)"),
        (bad(&|c| c.stiffness.push(1.0)), "`stiffness` has 8 entries; expected 7 (one per joint)"),
        (bad(&|c| c.damping.clear()), "`damping` has 0 entries; expected 7 (one per joint)"),
        (bad(&|c| c.tau_ff.truncate(1)), "`tau_ff` has 1 entries; expected 7 (one per joint)"),
        (bad(&|c| c.q_desired[4] = f64::NAN), "`q_desired`[4] is NaN; expected a finite number"),
        (bad(&|c| c.tau_ff[2] = f64::INFINITY), "`tau_ff`[2] is inf; expected a finite number"),
        (bad(&|c| c.stiffness[1] = -1.0), "`stiffness`[1] = -1 is outside [0, 5000] N·m/rad"),
        (bad(&|c| c.stiffness[6] = 5000.5), "`stiffness`[6] = 5000.5 is outside [0, 5000] N·m/rad"),
        (bad(&|c| c.damping[3] = 1.2), "`damping`[3] = 1.2 is outside [0, 1] (normalised damping)"),
        (bad(&|c| c.damping[0] = -0.1), "`damping`[0] = -0.1 is outside [0, 1] (normalised damping)"),
        (
            bad(&|c| c.q_desired[1] = 2.2),
            "`q_desired`[1] = 2.2 is outside [-2.0943951023931953, 2.0943951023931953] rad (position limits)",
        ),
        (bad(&|c| c.tau_ff[5] = -38.5), "`tau_ff`[5] = -38.5 is outside [-38, 38] N·m (effort limit)"),
        (RobotCommand::torque(0, &[0.0; 7]), "a torque command while the robot is in impedance mode; torque commands need torque mode (switch modes on the mode key)"),
    ];
    for (cmd, reason) in &cases {
        assert_rejected(&mut p, cmd, reason);
    }
    assert_eq!(p.counters().rejected, 2 + cases.len() as u32);
    assert_eq!(p.target(), &in_effect);
    // the plant keeps running with the command in effect
    for _ in 0..3000 {
        p.step();
    }
    // Within the stiction band of A1 (a joint at rest holds wherever K |e| stays below its breakaway
    // torque), with room for the other joints' coupling.
    let band = p.friction().parameters().stiction[0] * p.friction().factor(0) / 1000.0;
    assert!((p.q()[0] - 0.25).abs() < 1.5 * band, "still tracking the last good command: {}", p.q()[0]);
    // a step is always accepted and changes nothing (the setpoints' velocity held for one period only)
    let in_effect = ControlTarget { qd_desired: vec![0.0; 7], ..in_effect };
    p.apply_command(&RobotCommand::step(0)).unwrap();
    assert_eq!(p.target(), &in_effect);
    assert_eq!(p.counters().rejected, 2 + cases.len() as u32);

    // torque mode: only tau_ff, within the effort limits
    p.set_mode(RobotMode::Torque);
    let mut t = RobotCommand::torque(0, &[0.0; 7]);
    t.stiffness = vec![1.0; 7];
    assert_rejected(&mut p, &t, "`stiffness` must be empty in a torque command (it has 7 entries)");
    assert_rejected(
        &mut p,
        &RobotCommand::torque(0, &[0.0, 180.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        "`tau_ff`[1] = 180 is outside [-176, 176] N·m (effort limit)",
    );
    assert_rejected(
        &mut p,
        &RobotCommand::torque(0, &[0.0; 3]),
        "`tau_ff` has 3 entries; expected 7 (one per joint)",
    );
    assert_rejected(
        &mut p,
        &impedance(&Q0, 10.0),
        "an impedance command while the robot is in torque mode; impedance commands need impedance mode \
         (switch modes on the mode key)",
    );
    p.apply_command(&RobotCommand::torque(0, &[1.0; 7])).unwrap();
    assert_eq!(p.target().tau_ff, [1.0; 7]);
    let err =
        p.apply_command(&RobotCommand { kind: CommandKind::Step, ..RobotCommand::torque(0, &[f64::NAN]) });
    assert_eq!(err, Ok(()), "a step ignores its vectors");
}

#[test]
fn torque_mode_starts_with_zero_torque_and_teach_mode_yields_to_a_hand() {
    let mut p = plant();
    p.set_mode(RobotMode::Torque);
    assert_eq!(p.target().tau_ff, [0.0; 7]);
    p.step();
    // zero command torque + gravity compensation: the arm floats
    assert!(p.state().tau_commanded.iter().all(|t| t.abs() < 1e-12));
    assert!(p.qd().iter().all(|v| v.abs() < 1e-12));

    // Teach: a human's 3 N·m moves the arm, below the velocity limits (the reasoning of the teach-damping
    // default). On A7 (link-side F_c ≈ 0.23 N·m, viscous ≈ 0.28, teach damping 1 N·m·s/rad; ≈ 0.01 kg·m²,
    // time constant ≈ 8 ms) the terminal speed is (3 − F_c) / (1 + σ2) ≈ 2.2 rad/s < 3.21 rad/s. On A1
    // (F_c ≈ 1.05 N·m, viscous ≈ 1.3) it would be (3 − 1.05) / 2.3 ≈ 0.85 rad/s < 1.92 rad/s, approached
    // slowly (≈ 1.3 kg·m² and the free joints unfolding under the centrifugal force). Start both near their
    // lower limits so 1 s / 3 s fit.
    let mut start = Q0;
    start[0] = -2.8;
    start[6] = -2.9;
    p.reset(&start, None).unwrap();
    p.set_mode(RobotMode::Teach);
    assert_eq!(p.target().stiffness, [0.0; 7]);
    p.apply_disturbance(&Disturbance { tau: vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 3.0], duration: 1.0 })
        .unwrap();
    for _ in 0..1000 {
        p.step();
    }
    let speed = p.qd()[6];
    // Sliding fast (far above the Stribeck velocity) the friction is F_c + σ2 q̇, both drifting by (1 + δ).
    let (f, k) = (p.friction().parameters(), p.friction().factor(6));
    let terminal = (3.0 - k * f.coulomb[6]) / (1.0 + k * f.viscous[6]);
    println!("teach: A7 speed after 1 s of 3 N·m: {speed:.4} rad/s (terminal {terminal:.4})");
    assert!((speed - terminal).abs() < 0.02 * terminal, "{speed} vs {terminal}");
    assert!(speed < p.limits()[6].velocity);
    p.reset(&start, None).unwrap();
    p.set_mode(RobotMode::Teach);
    p.apply_disturbance(&Disturbance { tau: vec![3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], duration: 3.0 })
        .unwrap();
    for _ in 0..3000 {
        p.step();
    }
    let speed = p.qd()[0];
    // A1's inertia (M_11 ≈ 2.4 kg·m² here) over its damping gives a time constant under 1 s: after 3 s
    // the arm is near its terminal speed (only near: the inertia and the coupling change as it turns).
    let (f, k) = (p.friction().parameters(), p.friction().factor(0));
    let terminal = (3.0 - k * f.coulomb[0]) / (1.0 + k * f.viscous[0]);
    println!("teach: A1 speed after 3 s of 3 N·m: {speed:.3} rad/s (terminal {terminal:.3})");
    assert!(speed > 0.8 * terminal && speed < 1.05 * terminal, "{speed} vs {terminal}");
    assert!(speed < p.limits()[0].velocity);
    assert_eq!(p.state().q_desired, p.q_measured(), "teach reports the measured q as setpoint");
    // the hand lets go: the damping brings the arm to rest
    for _ in 0..3000 {
        p.step();
    }
    assert_eq!(p.state().tau_external, [0.0; 7]);
    assert!(p.qd()[0].abs() < 1e-3, "{}", p.qd()[0]);
}

#[test]
fn hold_latches_the_configuration_and_reason() {
    let mut p = plant();
    p.set_mode(RobotMode::Teach);
    p.apply_disturbance(&Disturbance { tau: vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0], duration: 0.05 })
        .unwrap();
    for _ in 0..100 {
        p.step();
    }
    p.hold(HoldReason::Watchdog);
    assert_eq!((p.mode(), p.hold_reason()), (RobotMode::Hold, HoldReason::Watchdog));
    let held = p.target().q_desired.clone();
    assert_eq!(held, p.q_measured());
    assert_eq!(p.target().tau_ff, [0.0; 7]);
    for _ in 0..2000 {
        p.step();
    }
    // the arm was moving when hold began; it comes back to the held configuration
    assert!((p.q()[6] - held[6]).abs() < 1e-4);
    p.set_mode(RobotMode::Hold);
    assert_eq!(p.hold_reason(), HoldReason::Requested);
    assert_eq!(p.target().q_desired, held, "an explicit hold while holding keeps the configuration");
}

#[test]
fn limits_are_enforced_and_flagged() {
    // Torque: a stiff spring far from its setpoint asks for more than the effort limit.
    let mut p = plant();
    p.set_mode(RobotMode::Impedance);
    let mut far = Q0;
    far[0] += 1.0;
    p.apply_command(&impedance(&far, 5000.0)).unwrap();
    p.step();
    let s = p.state();
    assert_eq!(s.limit_flags[0], limit_flag::TORQUE);
    assert_eq!(s.tau_measured[0], 176.0);
    let g = &p.controller_output().gravity_model;
    for j in 0..7 {
        assert!(
            (s.tau_measured[j] - s.tau_commanded[j] - g[j]).abs() < 1e-12,
            "τ_measured = τ_cmd + g_model"
        );
    }
    assert!((s.tau_commanded[0] - (176.0 - g[0])).abs() < 1e-12);

    // Velocity and position: full torque on A7 (38 N·m on ≈ 0.01 kg·m²) in torque mode.
    let mut p = plant();
    p.set_mode(RobotMode::Torque);
    let mut tau = [0.0; 7];
    tau[6] = 38.0;
    p.apply_command(&RobotCommand::torque(0, &tau)).unwrap();
    let limits = p.limits()[6];
    let (mut saw_velocity, mut saw_position) = (false, false);
    for _ in 0..3000 {
        p.step();
        let flags = p.state().limit_flags[6];
        assert!(p.qd()[6].abs() <= limits.velocity);
        assert!(p.q()[6] <= limits.upper);
        saw_velocity |= flags & limit_flag::VELOCITY != 0;
        if flags & limit_flag::POSITION != 0 {
            saw_position = true;
            assert_eq!(p.q()[6], limits.upper);
            assert_eq!(p.qd()[6], 0.0, "the outward velocity is zeroed");
        }
    }
    assert!(saw_velocity && saw_position);
    // still pushing: held at the limit, flagged every period
    p.step();
    assert_eq!(p.q()[6], limits.upper);
    assert_eq!(p.state().limit_flags[6] & limit_flag::POSITION, limit_flag::POSITION);
    // pulling back leaves the limit
    tau[6] = -0.5;
    p.apply_command(&RobotCommand::torque(0, &tau)).unwrap();
    for _ in 0..10 {
        p.step();
    }
    assert!(p.q()[6] < limits.upper);
    assert_eq!(p.state().limit_flags[6], 0);
}

#[test]
fn disturbances_apply_for_their_duration() {
    let mut p = plant();
    let push = Disturbance { tau: vec![5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], duration: 0.05 };
    p.apply_disturbance(&push).unwrap();
    assert_eq!(p.disturbance_periods_left(), 50);
    let mut applied = 0;
    for _ in 0..100 {
        p.step();
        if p.state().tau_external[0] == 5.0 {
            applied += 1;
        } else {
            assert_eq!(p.state().tau_external[0], 0.0);
        }
    }
    assert_eq!(applied, 50, "0.05 s at 1 kHz");
    assert!(p.q()[0] > Q0[0], "the push moved A1");
    // a new one replaces the old; duration 0 clears
    p.apply_disturbance(&Disturbance { tau: vec![1.0; 7], duration: 10.0 }).unwrap();
    p.step();
    assert_eq!(p.state().tau_external, [1.0; 7]);
    p.apply_disturbance(&Disturbance { tau: vec![1.0; 7], duration: 0.0 }).unwrap();
    p.step();
    assert_eq!(p.state().tau_external, [0.0; 7]);
    // bad ones are refused (and are not commands: commands_rejected stays)
    let bad = [
        (Disturbance { tau: vec![1.0; 6], duration: 1.0 }, "`tau` has 6 entries; expected 7 (one per joint)"),
        (Disturbance { tau: vec![f64::NAN; 7], duration: 1.0 }, "`tau`[0] is NaN; expected a finite number"),
        (
            Disturbance { tau: vec![0.0; 7], duration: -1.0 },
            "`duration` = -1: expected a finite duration ≥ 0 s (0 clears the disturbance)",
        ),
        (
            Disturbance { tau: vec![0.0; 7], duration: f64::INFINITY },
            "`duration` = inf: expected a finite duration ≥ 0 s (0 clears the disturbance)",
        ),
    ];
    for (d, reason) in bad {
        assert_eq!(p.apply_disturbance(&d).unwrap_err().to_string(), reason);
    }
    assert_eq!(p.counters().rejected, 0);
}

#[test]
fn reset_teleports_and_holds() {
    let mut p = plant();
    p.set_mode(RobotMode::Teach);
    p.apply_disturbance(&Disturbance { tau: vec![2.0; 7], duration: 1.0 }).unwrap();
    for _ in 0..10 {
        p.step();
    }
    let q = [0.0, 0.3, 0.0, -0.5, 0.0, 0.2, 0.0];
    let qd = [0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0];
    p.reset(&q, Some(&qd)).unwrap();
    assert_eq!((p.mode(), p.hold_reason(), p.seq()), (RobotMode::Hold, HoldReason::Requested, 10));
    assert_eq!((p.q(), p.qd()), (&q[..], &qd[..]));
    assert_eq!(p.target().q_desired, q);
    assert_eq!(p.disturbance_periods_left(), 0);
    let s = p.state();
    assert_eq!((s.q, s.qd, s.tau_external), (q.to_vec(), qd.to_vec(), vec![0.0; 7]));
    p.reset(&q, None).unwrap();
    assert_eq!(p.qd(), [0.0; 7]);
    let errors = [
        (p.reset(&q[..6], None), "`q` has 6 entries; expected 7 (one per joint)"),
        (
            p.reset(&[0.0, 2.5, 0.0, 0.0, 0.0, 0.0, 0.0], None),
            "`q`[1] = 2.5 is outside [-2.0943951023931953, 2.0943951023931953] rad (position limits)",
        ),
        (p.reset(&q, Some(&[f64::NAN; 7])), "`qd`[0] is NaN; expected a finite number"),
        (
            p.reset(&q, Some(&[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 9.0])),
            "`qd`[6] = 9 is outside [-3.2114058236695664, 3.2114058236695664] rad/s (velocity limits)",
        ),
    ];
    for (result, reason) in errors {
        assert_eq!(result.unwrap_err().to_string(), reason);
    }
    assert_eq!(p.q(), q, "a refused reset changes nothing");
}

#[test]
fn measurement_noise_is_seeded_and_has_the_configured_spread() {
    let noisy = |seed| PlantSettings {
        noise_q: 1e-4,
        noise_qd: 1e-3,
        seed,
        ..PlantSettings::default().exact_sensors()
    };
    let run = |seed| {
        let mut p = plant_with(noisy(seed));
        let mut states = Vec::new();
        let (mut sum_sq_q, mut sum_sq_qd, mut n) = (0.0, 0.0, 0.0);
        for _ in 0..2000 {
            p.step();
            let s = p.state();
            for j in 0..7 {
                sum_sq_q += (s.q[j] - p.q()[j]).powi(2);
                sum_sq_qd += (s.qd[j] - p.qd()[j]).powi(2);
                n += 1.0;
            }
            states.push(s);
        }
        (states, (sum_sq_q / n).sqrt(), (sum_sq_qd / n).sqrt())
    };
    let (a, std_q, std_qd) = run(7);
    let (b, _, _) = run(7);
    let (c, _, _) = run(8);
    assert_eq!(a, b, "equal seeds give bit-identical runs");
    assert_ne!(a, c);
    println!("noise: std q {std_q:.3e} (1e-4), std qd {std_qd:.3e} (1e-3)");
    // 14 000 samples: the sample std is within a few % of the true one
    assert!((std_q / 1e-4 - 1.0).abs() < 0.05 && (std_qd / 1e-3 - 1.0).abs() < 0.05);
}

#[test]
fn gravity_model_error_and_tool_show_up_as_sag() {
    // A 2 kg tool the compensation does not know makes the arm sag in hold; known, it does not.
    let run = |knows_tool, mass_scale| {
        let settings = PlantSettings {
            model: ModelSettings { tool_mass: 2.0, tool_offset: [0.0, 0.0, 0.1], ..ModelSettings::default() },
            gravity_model_knows_tool: knows_tool,
            gravity_model_mass_scale: mass_scale,
            ..PlantSettings::default().exact_sensors()
        };
        let mut p = plant_with(settings);
        for _ in 0..3000 {
            p.step();
        }
        (Q0[1] - p.q()[1]).abs()
    };
    let unknown = run(false, 1.0);
    let known = run(true, 1.0);
    let wrong_masses = run(true, 0.9);
    println!("A2 sag: unknown tool {unknown:.2e}, known {known:.2e}, known with 10 % mass error {wrong_masses:.2e}");
    assert!(unknown > 1e-3 && known < 1e-9 && wrong_masses > 1e-4);
}

#[test]
fn bad_settings_are_refused_at_creation() {
    let model = RobotModel::lwr4plus();
    let err = |s: PlantSettings| Plant::new(model.clone(), s).unwrap_err().to_string();
    assert_eq!(
        err(PlantSettings { period: 0.0, ..PlantSettings::default().exact_sensors() }),
        "period (--period): 0 s; expected a finite value > 0"
    );
    assert_eq!(
        err(PlantSettings { initial_q: Some(vec![0.0; 6]), ..PlantSettings::default().exact_sensors() }),
        "initial_q (--initial-q): has 6 entries; expected 7 (one per joint)"
    );
    assert_eq!(
        err(PlantSettings {
            model: ModelSettings { armature: vec![-1.0], ..ModelSettings::default() },
            ..PlantSettings::default().exact_sensors()
        }),
        "armature (--armature): entry 0 = -1 kg·m²; expected a finite value ≥ 0"
    );
    assert_eq!(
        err(PlantSettings { hold_damping: vec![0.7, 0.7], ..PlantSettings::default().exact_sensors() }),
        "hold_damping (--hold-damping): has 2 entries; expected 1 (applied to every joint) or 7 (one per joint)"
    );
    // A 2-joint robot with the LWR's 7 default friction values: the error says so.
    let two = RobotModel::from_urdf_str(
        r#"<robot name="two"><link name="a"/><link name="b"><inertial><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link><link name="c"/>
        <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
        <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><axis xyz="0 0 1"/>
        <limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>"#,
    )
    .unwrap();
    let e = Plant::new(two.clone(), PlantSettings::default()).unwrap_err().to_string();
    assert!(
        e.starts_with(
            "viscous friction (--viscous): has 7 entries; expected 1 (applied to every joint) or 2"
        ),
        "{e}"
    );
    // c has no inertia at all: without armature its joint cannot be accelerated
    let rigid = PlantSettings { model: ModelSettings::rigid(), ..PlantSettings::default().exact_sensors() };
    let e = Plant::new(two.clone(), rigid).unwrap_err().to_string();
    assert!(e.contains("is singular at the start configuration"), "{e}");
    let p = Plant::new(
        two,
        PlantSettings {
            model: ModelSettings::default().without_friction(),
            ..PlantSettings::default().exact_sensors()
        },
    );
    assert_eq!(p.unwrap().dof(), 2, "dof comes from the model");
}

#[test]
fn a_two_joint_robot_works_end_to_end() {
    let text = r#"<robot name="two"><link name="a"/>
        <link name="b"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
        <link name="c"><inertial><origin xyz="0.2 0 0"/><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
        <joint name="j1" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
        <joint name="j2" type="revolute"><parent link="b"/><child link="c"/><origin xyz="0.4 0 0"/><axis xyz="0 1 0"/>
        <limit lower="-3" upper="3" effort="50" velocity="3"/></joint></robot>"#;
    let settings = PlantSettings {
        model: ModelSettings { viscous: vec![0.1], coulomb: vec![0.1], ..ModelSettings::default() },
        ..PlantSettings::default().exact_sensors()
    };
    let mut p = Plant::new(RobotModel::from_urdf_str(text).unwrap(), settings).unwrap();
    p.set_mode(RobotMode::Impedance);
    p.apply_command(&RobotCommand::impedance(0, &[0.5, -0.5], &[200.0; 2], &[0.7; 2], &[0.0; 2])).unwrap();
    assert!(p.apply_command(&impedance(&Q0, 100.0)).is_err());
    for _ in 0..3000 {
        p.step();
    }
    assert!((p.q()[0] - 0.5).abs() < 1e-3 && (p.q()[1] + 0.5).abs() < 1e-3, "{:?}", p.q());
    assert_eq!(p.state().dof(), 2);
}

#[test]
fn command_error_is_a_plain_value() {
    let e = CommandError::Length { field: "q_desired", len: 3, expected: 7 };
    assert_eq!(e.clone(), e);
}
