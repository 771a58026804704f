//! `plant-sim dynamics --urdf FILE`: the model's dynamics over JSON lines, for checking the plant against
//! other tools (Pinocchio, MuJoCo) or using it from scripts.
//!
//! Each input line is a JSON object `{"q": [...], "qd": [...], "tau": [...]}` (forward dynamics) or
//! `{"q": [...], "qd": [...], "qdd": [...]}` (inverse dynamics), one entry per joint. Each produces one
//! output line with the input's 1-based `line`, `qdd` (for `tau`) or `tau` (for `qdd`), and always `gravity`
//! (g(q)), `mass_matrix` (M(q) + A, a list of rows) and `flange_position` (base frame, m):
//!
//! ```text
//! forward:  q̈ = (M(q) + A)⁻¹ (τ − C(q, q̇) − g(q) − f(q̇))
//! inverse:  τ = (M(q) + A) q̈ + C(q, q̇) + g(q) + f(q̇)
//! ```
//!
//! Rigid body only (A = 0, f = 0, what Pinocchio computes from the URDF) unless `--armature` or the
//! friction flags add them. A bad line produces `{"line": N, "error": "..."}` and processing continues;
//! blank lines are skipped.

use std::io::{BufRead, Write};
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::{Deserialize, Serialize};

use robot_model::dynamics::{self, DynamicsData};
use robot_model::RobotModel;

use crate::friction::{Friction, FrictionLaw};
use crate::model::settings::defaults;
use crate::model::ModelSettings;

/// Flags of `plant-sim dynamics`.
// Units in brackets are for --help, not rustdoc links.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Args, Clone, Debug, PartialEq)]
pub struct DynamicsArgs {
    /// URDF of the robot (a serial chain of revolute joints)
    #[arg(long, value_name = "FILE")]
    pub urdf: PathBuf,
    /// Add armature (reflected rotor inertia) [kg·m²], one value or one per joint [default: none]
    #[arg(long, value_name = "KGM2,..", value_delimiter = ',')]
    pub armature: Option<Vec<f64>>,
    /// Add joint friction as `plant-sim run` has it by default (the drive friction through the torque loop,
    /// LuGre's steady sliding curve), unless --viscous / --coulomb give the joint's own values
    #[arg(long)]
    pub friction: bool,
    /// Add viscous friction as the joint feels it [N·m·s/rad], one value or one per joint
    #[arg(long, value_name = "NMS,..", value_delimiter = ',')]
    pub viscous: Option<Vec<f64>>,
    /// Add smooth Coulomb friction F_c·tanh(q̇/v_s) as the joint feels it [N·m], one value or one per joint
    #[arg(long, value_name = "NM,..", value_delimiter = ',')]
    pub coulomb: Option<Vec<f64>>,
    /// Velocity scale v_s of the smooth Coulomb friction [rad/s]
    #[arg(long, value_name = "RAD_S", default_value_t = defaults::FRICTION_VELOCITY)]
    pub coulomb_velocity_scale: f64,
    /// Gravitational acceleration in the base frame [m/s²]
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "0,0,-9.81"
    )]
    pub gravity: Vec<f64>,
    /// Add a tool: a point mass [kg] on the flange at --tool-offset
    #[arg(long, value_name = "KG", default_value_t = 0.0)]
    pub tool_mass: f64,
    /// Where the tool mass sits in the flange frame [m]
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "0,0,0"
    )]
    pub tool_offset: Vec<f64>,
}

impl DynamicsArgs {
    /// Rigid-body dynamics of `urdf` (no armature, no friction, no tool, gravity (0, 0, −9.81)).
    pub fn rigid(urdf: impl Into<PathBuf>) -> Self {
        Self {
            urdf: urdf.into(),
            armature: None,
            friction: false,
            viscous: None,
            coulomb: None,
            coulomb_velocity_scale: defaults::FRICTION_VELOCITY,
            gravity: defaults::GRAVITY.to_vec(),
            tool_mass: 0.0,
            tool_offset: vec![0.0; 3],
        }
    }

    /// The model (with armature, gravity, tool) and friction these flags describe.
    pub fn build(&self) -> anyhow::Result<(RobotModel, Friction)> {
        let urdf_model = RobotModel::from_urdf_file(&self.urdf)?;
        let three = |name: &str, v: &[f64]| -> anyhow::Result<[f64; 3]> {
            <[f64; 3]>::try_from(v)
                .map_err(|_| anyhow::anyhow!("{name}: has {} entries; expected 3 (x,y,z)", v.len()))
        };
        let base = ModelSettings {
            armature: self.armature.clone().unwrap_or_else(|| vec![0.0]),
            tool_mass: self.tool_mass,
            tool_offset: three("--tool-offset", &self.tool_offset)?,
            gravity: three("--gravity", &self.gravity)?,
            friction_variation: 0.0,
            ..ModelSettings::default()
        };
        let settings = if self.viscous.is_some() || self.coulomb.is_some() {
            // The joint's own friction: the smooth law, no torque loop in between.
            ModelSettings {
                friction_law: FrictionLaw::Smooth,
                viscous: self.viscous.clone().unwrap_or_else(|| vec![0.0]),
                coulomb: self.coulomb.clone().unwrap_or_else(|| vec![0.0]),
                torque_loop_gain: 0.0,
                friction_velocity: self.coulomb_velocity_scale,
                ..base
            }
        } else if self.friction {
            base
        } else {
            base.without_friction()
        };
        Ok(settings.apply(&urdf_model)?)
    }
}

/// One input line.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Query {
    q: Vec<f64>,
    qd: Vec<f64>,
    #[serde(default)]
    tau: Option<Vec<f64>>,
    #[serde(default)]
    qdd: Option<Vec<f64>>,
}

/// One output line.
#[derive(Debug, Serialize)]
struct Answer {
    line: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    qdd: Option<Vec<f64>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    tau: Option<Vec<f64>>,
    gravity: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    flange_position: [f64; 3],
}

#[derive(Debug, Serialize)]
struct LineError {
    line: usize,
    error: String,
}

/// Reads JSON lines from `input`, writes one JSON line per non-blank input line to `output`, and returns
/// the number of bad lines. Errors only when the URDF or flags are bad or reading/writing fails.
pub fn run(args: &DynamicsArgs, input: impl BufRead, output: impl Write) -> anyhow::Result<usize> {
    let (model, friction) = args.build()?;
    run_with_model(&model, &friction, input, output)
}

/// [`run`] for a model built elsewhere.
pub fn run_with_model(
    model: &RobotModel,
    friction: &Friction,
    input: impl BufRead,
    mut output: impl Write,
) -> anyhow::Result<usize> {
    let mut data = DynamicsData::new(model);
    let mut bad = 0;
    for (i, line) in input.lines().enumerate() {
        let number = i + 1;
        let line = line.with_context(|| format!("reading input line {number}"))?;
        if line.trim().is_empty() {
            continue;
        }
        let text = match evaluate(model, friction, &mut data, &line, number) {
            Ok(answer) => serde_json::to_string(&answer)?,
            Err(error) => {
                bad += 1;
                serde_json::to_string(&LineError { line: number, error })?
            }
        };
        writeln!(output, "{text}").context("writing output")?;
    }
    output.flush().context("writing output")?;
    Ok(bad)
}

fn evaluate(
    model: &RobotModel,
    friction: &Friction,
    data: &mut DynamicsData,
    line: &str,
    number: usize,
) -> Result<Answer, String> {
    let query: Query = serde_json::from_str(line).map_err(|e| {
        format!("expected a JSON object {{\"q\": [..], \"qd\": [..], \"tau\" or \"qdd\": [..]}}: {e}")
    })?;
    let n = model.dof();
    let check = |name: &str, v: &[f64]| -> Result<(), String> {
        if v.len() != n {
            return Err(format!("`{name}` has {} entries; the model has {n} joints", v.len()));
        }
        match v.iter().position(|x| !x.is_finite()) {
            Some(j) => Err(format!("`{name}`[{j}] = {} is not finite", v[j])),
            None => Ok(()),
        }
    };
    check("q", &query.q)?;
    check("qd", &query.qd)?;
    let (mut qdd, mut tau) = (None, None);
    match (&query.tau, &query.qdd) {
        (Some(t), None) => {
            check("tau", t)?;
            let drive: Vec<f64> = (0..n).map(|j| t[j] - friction.torque(j, query.qd[j])).collect();
            qdd = Some(dynamics::aba(model, data, &query.q, &query.qd, &drive).as_slice().to_vec());
        }
        (None, Some(a)) => {
            check("qdd", a)?;
            let t = dynamics::rnea(model, data, &query.q, &query.qd, a);
            tau = Some((0..n).map(|j| t[j] + friction.torque(j, query.qd[j])).collect());
        }
        (Some(_), Some(_)) => {
            return Err("give either `tau` (forward dynamics) or `qdd` (inverse dynamics), not both".into())
        }
        (None, None) => return Err("give `tau` (forward dynamics) or `qdd` (inverse dynamics)".into()),
    }
    let gravity = dynamics::gravity(model, data, &query.q).as_slice().to_vec();
    let m = dynamics::crba(model, data, &query.q);
    let mass_matrix = (0..n).map(|i| (0..n).map(|j| m[(i, j)]).collect()).collect();
    let flange_position = dynamics::flange_position(model, &query.q).into();
    if let Some(bad) = qdd.iter().chain(&tau).flatten().find(|x| !x.is_finite()) {
        return Err(format!("the result is not finite ({bad}): is M(q) + armature singular? add --armature"));
    }
    Ok(Answer { line: number, qdd, tau, gravity, mass_matrix, flange_position })
}
