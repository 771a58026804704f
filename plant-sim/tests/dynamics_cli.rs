//! `plant-sim dynamics` on in-memory input: good lines, every kind of bad line, and the flags that add
//! armature and friction.

// Joint-indexed loops read like the maths here.
#![allow(clippy::needless_range_loop)]

use std::io::Cursor;

use plant_sim::dynamics_cli::{self, DynamicsArgs};
use plant_sim::model::settings::defaults;
use serde_json::Value;

const URDF: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../robot-model/data/lwr4plus.urdf");

/// The Pinocchio golden fixture of robot-model's tests (Pinocchio 4.1.0 on the same URDF, rigid body).
fn fixture() -> Value {
    serde_json::from_str(include_str!("../../robot-model/tests/fixtures/lwr4plus_pinocchio_golden.json"))
        .unwrap()
}

fn vector(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn matrix(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().flat_map(vector).collect()
}

/// Elementwise `|a − b| ≤ 1e-9 · max(|b|, 1e-6 · s)`, s the largest magnitude (robot-model's golden test
/// says why).
fn assert_close(name: &str, got: &[f64], expected: &[f64]) {
    assert_eq!(got.len(), expected.len(), "{name}: length");
    let s = expected.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for (i, (g, e)) in got.iter().zip(expected).enumerate() {
        let err = (g - e).abs() / e.abs().max(1e-6 * s);
        assert!(err <= 1e-9, "{name}[{i}]: got {g:e}, Pinocchio {e:e} (relative error {err:.2e} > 1e-9)");
    }
}

fn run(args: &DynamicsArgs, input: &str) -> (usize, Vec<Value>) {
    let mut out = Vec::new();
    let bad = dynamics_cli::run(args, Cursor::new(input.to_string()), &mut out).unwrap();
    let lines = String::from_utf8(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    (bad, lines)
}

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn bad_lines_get_an_error_line_and_processing_continues() {
    let zeros = "[0,0,0,0,0,0,0]";
    let input = [
        format!(r#"{{"q": {zeros}, "qd": {zeros}, "qdd": {zeros}}}"#),
        "this is not json".to_string(),
        format!(r#"{{"q": [0,0], "qd": {zeros}, "qdd": {zeros}}}"#),
        format!(r#"{{"q": {zeros}, "qd": {zeros}, "qdd": {zeros}, "tau": {zeros}}}"#),
        format!(r#"{{"q": {zeros}, "qd": {zeros}}}"#),
        String::new(),
        format!(r#"{{"q": {zeros}, "qd": [0,0,0,0,0,0,1e999], "tau": {zeros}}}"#),
        format!(r#"{{"q": {zeros}, "qd": {zeros}, "tau": [0,0,0,0,0,0]}}"#),
        format!(r#"{{"q": {zeros}, "qd": {zeros}, "tau": {zeros}, "extra": 1}}"#),
        format!(r#"{{"q": {zeros}, "qd": {zeros}, "tau": {zeros}}}"#),
    ]
    .join("\n");
    let (bad, lines) = run(&DynamicsArgs::rigid(URDF), &input);
    assert_eq!(bad, 7);
    assert_eq!(lines.len(), 9, "one output per non-blank input line");
    let error = |i: usize| lines[i]["error"].as_str().unwrap().to_string();
    assert!(lines[0].get("error").is_none() && lines[0]["line"] == 1);
    assert!(error(1).starts_with("expected a JSON object"), "{}", error(1));
    assert_eq!(lines[1]["line"], 2);
    assert_eq!(error(2), "`q` has 2 entries; the model has 7 joints");
    assert_eq!(error(3), "give either `tau` (forward dynamics) or `qdd` (inverse dynamics), not both");
    assert_eq!(error(4), "give `tau` (forward dynamics) or `qdd` (inverse dynamics)");
    assert_eq!(lines[5]["line"], 7, "line numbers count the blank line");
    assert!(error(5).starts_with("expected a JSON object"), "1e999 is out of range: {}", error(5));
    assert_eq!(error(6), "`tau` has 6 entries; the model has 7 joints");
    assert!(error(7).contains("unknown field `extra`"), "{}", error(7));
    assert_eq!(lines[8]["line"], 10);
    assert_eq!(numbers(&lines[8]["flange_position"]), [0.0, 0.0, 1.1785]);
    assert_eq!(lines[8]["mass_matrix"].as_array().unwrap().len(), 7);
}

#[test]
fn armature_and_friction_flags_change_the_dynamics() {
    let line = r#"{"q": [0.1,0.5,-0.3,-1.2,0.4,0.8,-0.2], "qd": [0.3,-0.2,0.5,0.1,-0.4,0.6,0.2], "qdd": [0,0,0,0,0,0,1]}"#;
    let rigid = run(&DynamicsArgs::rigid(URDF), line).1.remove(0);
    let args = DynamicsArgs { armature: Some(vec![0.01]), friction: true, ..DynamicsArgs::rigid(URDF) };
    let full = run(&args, line).1.remove(0);
    let (m_rigid, m_full) = (&rigid["mass_matrix"][6][6], &full["mass_matrix"][6][6]);
    assert!((m_full.as_f64().unwrap() - m_rigid.as_f64().unwrap() - 0.01).abs() < 1e-15);
    // τ gains armature·q̈ on joint 7 and the plant's default friction on every joint: the drive friction
    // through the torque loop, on LuGre's steady sliding curve g(q̇) sign(q̇) + σ2 q̇ (at these speeds, far
    // above the Stribeck velocity, g = F_c).
    let qd = [0.3, -0.2, 0.5, 0.1, -0.4, 0.6, 0.2];
    let link = 1.0 / (1.0 + defaults::TORQUE_LOOP_GAIN);
    let (t_rigid, t_full) = (numbers(&rigid["tau"]), numbers(&full["tau"]));
    for j in 0..7 {
        let (viscous, coulomb) =
            (defaults::LWR_DRIVE_VISCOUS[j] * link, defaults::LWR_DRIVE_COULOMB[j] * link);
        let friction = viscous * qd[j] + coulomb * qd[j].signum();
        let armature = if j == 6 { 0.01 } else { 0.0 };
        assert!((t_full[j] - t_rigid[j] - friction - armature).abs() < 1e-12, "joint {j}");
    }
    // only viscous, on joint values given per joint
    let args = DynamicsArgs { viscous: Some(vec![1.0; 7]), ..DynamicsArgs::rigid(URDF) };
    let viscous_only = numbers(&run(&args, line).1[0]["tau"]);
    assert!((viscous_only[0] - t_rigid[0] - 0.3).abs() < 1e-12);
    // a bad flag is an error of the run, not of a line
    let args = DynamicsArgs { viscous: Some(vec![1.0; 3]), ..DynamicsArgs::rigid(URDF) };
    let err = dynamics_cli::run(&args, Cursor::new(line), &mut Vec::new()).unwrap_err().to_string();
    assert_eq!(err, "viscous friction (--viscous): has 3 entries; expected 1 (applied to every joint) or 7 (one per joint)");
    let err =
        dynamics_cli::run(&DynamicsArgs::rigid("/nonexistent.urdf"), Cursor::new(line), &mut Vec::new());
    assert!(err.unwrap_err().to_string().starts_with("cannot read URDF /nonexistent.urdf"));
}

#[test]
fn dynamics_cli_reproduces_the_fixture() {
    let f = fixture();
    let urdf = URDF;
    let mut q_horizontal = vec![0.0; 7];
    q_horizontal[1] = std::f64::consts::FRAC_PI_2;
    let input = format!(
        "{}\n{}\n{}\n",
        serde_json::json!({"q": f["q"], "qd": f["qd"], "tau": f["tau"]}),
        serde_json::json!({"q": f["q"], "qd": f["qd"], "qdd": f["qdd_for_rnea"]}),
        serde_json::json!({"q": q_horizontal, "qd": vec![0.0; 7], "qdd": vec![0.0; 7]}),
    );
    let mut out = Vec::new();
    let bad = dynamics_cli::run(&DynamicsArgs::rigid(urdf), Cursor::new(input), &mut out).unwrap();
    assert_eq!(bad, 0);
    let lines: Vec<Value> =
        String::from_utf8(out).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    assert_eq!(lines.len(), 3);
    assert_close("cli qdd", &vector(&lines[0]["qdd"]), &vector(&f["aba_qdd"]));
    assert!(lines[0].get("tau").is_none());
    assert_close("cli tau", &vector(&lines[1]["tau"]), &vector(&f["rnea_tau"]));
    for l in &lines[..2] {
        assert_close("cli gravity", &vector(&l["gravity"]), &vector(&f["gravity_g_q"]));
        assert_close("cli mass_matrix", &matrix(&l["mass_matrix"]), &matrix(&f["M_q"]));
        assert_close("cli flange_position", &vector(&l["flange_position"]), &vector(&f["flange_pos_at_q"]));
    }
    assert_close("cli gravity at q2 = 90°", &vector(&lines[2]["gravity"]), &vector(&f["g_at_q2_90deg"]));
    // At rest, inverse dynamics is gravity.
    assert_close("cli tau at rest", &vector(&lines[2]["tau"]), &vector(&f["g_at_q2_90deg"]));
    assert_eq!(lines[2]["line"], 3);
}
