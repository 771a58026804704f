//! The robot's own controller, as inside a KUKA controller in FRI joint-impedance mode: once per control
//! period it turns the measured state and the target in effect into motor torques.
//!
//! Per joint `j`, the joint-impedance law of eqs. 9 and 14 of the paper,
//!
//! `τ_cmd,j = K_j (q_d,j − q_j) − D_j (q̇_j − α q̇_d,j) + τ_ff,j`, with `D_j = 2 ζ_j √(K_j · M_jj(q)) + d_j`,
//!
//! where the damping acts on the measured velocity (α = 0, [`DampingReference::MeasuredVelocity`]) or on
//! its error against the setpoints' velocity (α = 1, [`DampingReference::SetpointVelocity`]): q̇_d is the
//! finite difference of the commanded setpoints, which a robot's interpolator has (FRI commands carry no
//! velocity). KUKA documents the damping term only as "D(d_j), computed in the motion kernel"; which one
//! the LWR 4+ does is chosen by the calibration (`docs/plant.md`).
//!
//! where `K_j` [N·m/rad] is the stiffness, `ζ_j` the normalised damping FRI takes (0.7 is the usual
//! setting) and `M_jj(q)` [kg·m²] the diagonal of the robot model's joint-space mass matrix *including
//! the armature*: `D_j` is the damping that makes joint `j`, seen as a single inertia `M_jj` on a spring
//! `K_j`, a second-order system with damping ratio `ζ_j`. `d_j` [N·m·s/rad] is an absolute damping used by
//! teach mode (`K = 0`, so a normalised damping would vanish). Every mode is this law with other targets:
//!
//! | mode | q_d | K | ζ | d | τ_ff |
//! |---|---|---|---|---|---|
//! | impedance | command | command | command | 0 | command |
//! | hold | q when hold began | hold K | hold ζ | 0 | 0 |
//! | teach | – | 0 | 0 | teach damping | 0 |
//! | torque | – | 0 | 0 | 0 | the command torque |
//!
//! With the robot's gravity compensation on, the motors apply `τ_motor = τ_cmd + g_model(q)`, where
//! `g_model` is the robot's own (possibly wrong) model of its gravity torques. `τ_motor` is saturated at the
//! effort limits (flag [`limit_flag::TORQUE`]); when it is, the reported `τ_cmd` is `τ_motor − g_model(q)`,
//! so that `τ_measured = τ_commanded + g_model` always holds in the published state.

use protocol::msg::robot::limit_flag;

use robot_model::dynamics::{self, DynamicsData};
use robot_model::RobotModel;

/// What the impedance law's damping acts on.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum DampingReference {
    /// `−D q̇`: the measured velocity (a setpoint is held, not tracked, by the damping).
    MeasuredVelocity,
    /// `−D (q̇ − q̇_d)`: the velocity error against the commanded setpoints' velocity.
    #[default]
    SetpointVelocity,
}

impl DampingReference {
    /// As the robot's info reports it.
    pub fn to_wire(self) -> protocol::msg::robot::DampingReference {
        match self {
            Self::MeasuredVelocity => protocol::msg::robot::DampingReference::MeasuredVelocity,
            Self::SetpointVelocity => protocol::msg::robot::DampingReference::SetpointVelocity,
        }
    }
}

/// What the law tracks, per joint (see the module table).
#[derive(Clone, Debug, PartialEq)]
pub struct ControlTarget {
    /// Setpoint q_d \[rad\].
    pub q_desired: Vec<f64>,
    /// The setpoints' velocity q̇_d [rad/s] (the finite difference of the last two commands; 0 when held).
    pub qd_desired: Vec<f64>,
    /// Stiffness K [N·m/rad].
    pub stiffness: Vec<f64>,
    /// Normalised damping ζ.
    pub damping_ratio: Vec<f64>,
    /// Absolute damping d [N·m·s/rad], added to the normalised one.
    pub damping: Vec<f64>,
    /// Feed-forward (or, in torque mode, the whole) torque τ_ff [N·m].
    pub tau_ff: Vec<f64>,
}

impl ControlTarget {
    /// All zero for `dof` joints: no torque at all.
    pub fn zero(dof: usize) -> Self {
        Self {
            q_desired: vec![0.0; dof],
            qd_desired: vec![0.0; dof],
            stiffness: vec![0.0; dof],
            damping_ratio: vec![0.0; dof],
            damping: vec![0.0; dof],
            tau_ff: vec![0.0; dof],
        }
    }
}

/// The controller's torques for one period.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerOutput {
    /// `τ_cmd` [N·m]: the law's torque without gravity compensation (after saturation, `τ_motor − g_model`).
    pub tau_commanded: Vec<f64>,
    /// `τ_motor` [N·m]: what the motors apply, gravity compensation included, saturated.
    pub tau_motor: Vec<f64>,
    /// `g_model(q)` [N·m] added by the gravity compensation (zero when it is off).
    pub gravity_model: Vec<f64>,
    /// Damping `D_j` [N·m·s/rad] the law used.
    pub damping: Vec<f64>,
    /// [`limit_flag::TORQUE`] where the motor torque was saturated.
    pub limit_flags: Vec<u8>,
}

impl ControllerOutput {
    pub fn zero(dof: usize) -> Self {
        Self {
            tau_commanded: vec![0.0; dof],
            tau_motor: vec![0.0; dof],
            gravity_model: vec![0.0; dof],
            damping: vec![0.0; dof],
            limit_flags: vec![0; dof],
        }
    }
}

/// The robot's controller: its own dynamic model (what the robot believes it is), scratch, and whether it
/// compensates gravity.
#[derive(Clone, Debug)]
pub struct Controller {
    model: RobotModel,
    data: DynamicsData,
    gravity_compensation: bool,
    damping_reference: DampingReference,
}

impl Controller {
    /// `model` is the robot's own model (armature included), used for `M_jj(q)` and `g_model(q)`.
    pub fn new(model: RobotModel, gravity_compensation: bool, damping_reference: DampingReference) -> Self {
        let data = DynamicsData::new(&model);
        Self { model, data, gravity_compensation, damping_reference }
    }

    pub fn damping_reference(&self) -> DampingReference {
        self.damping_reference
    }

    /// The robot's own model.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    pub fn gravity_compensation(&self) -> bool {
        self.gravity_compensation
    }

    /// One evaluation of the law at the measured `q` \[rad\], `qd` [rad/s]. Allocation-free.
    pub fn compute(&mut self, target: &ControlTarget, q: &[f64], qd: &[f64], out: &mut ControllerOutput) {
        let n = self.model.dof();
        let needs_mass = (0..n).any(|j| target.stiffness[j] > 0.0 && target.damping_ratio[j] > 0.0);
        if needs_mass {
            dynamics::crba(&self.model, &mut self.data, q);
        }
        if self.gravity_compensation {
            dynamics::gravity(&self.model, &mut self.data, q);
        }
        for j in 0..n {
            let g = if self.gravity_compensation { self.data.gravity[j] } else { 0.0 };
            let k = target.stiffness[j];
            let normalised = if needs_mass && k > 0.0 && target.damping_ratio[j] > 0.0 {
                2.0 * target.damping_ratio[j] * (k * self.data.mass_matrix[(j, j)]).sqrt()
            } else {
                0.0
            };
            let d = normalised + target.damping[j];
            let velocity = match self.damping_reference {
                DampingReference::MeasuredVelocity => qd[j],
                DampingReference::SetpointVelocity => qd[j] - target.qd_desired[j],
            };
            let tau_cmd = k * (target.q_desired[j] - q[j]) - d * velocity + target.tau_ff[j];
            let effort = self.model.limits()[j].effort;
            let wanted = tau_cmd + g;
            let motor = wanted.clamp(-effort, effort);
            let saturated = motor != wanted;
            out.tau_motor[j] = motor;
            out.tau_commanded[j] = if saturated { motor - g } else { tau_cmd };
            out.gravity_model[j] = g;
            out.damping[j] = d;
            out.limit_flags[j] = if saturated { limit_flag::TORQUE } else { 0 };
        }
    }
}
