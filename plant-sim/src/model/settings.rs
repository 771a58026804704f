//! The plant's settings: what the simulated robot is made of beyond the URDF ([`ModelSettings`]: armature,
//! friction, tool, gravity) and how the robot and the simulation behave ([`PlantSettings`]: the robot's
//! own gravity compensation and its model error, measurement noise, hold and teach gains, limits on
//! commands, control period, integrator sub-steps), plus the command-line flags [`PlantArgs`] that set
//! them.
//!
//! Per-joint settings are lists with one entry per joint, or one entry applied to every joint.

use std::path::PathBuf;

use clap::Args;
use nalgebra::Vector3;

use robot_model::RobotModel;

use crate::controller::DampingReference;
use crate::error::PlantError;
use crate::friction::{Friction, FrictionLaw, FrictionParameters};

/// Default values, shared by [`PlantSettings::default`] and the flags.
pub mod defaults {
    /// Armature (reflected rotor inertia) per joint [kg·m²]. Joint 7 of the bare LWR 4+ has only about
    /// 7e-5 kg·m² of link inertia about its axis: a 1 kHz impedance loop on it diverges within milliseconds.
    /// Gear ratios of 160:1 (100:1 on A4) make a rotor inertia of this order physical, and with it every
    /// gain the plant accepts (up to 5000 N·m/rad) is stable: ω·h = √(5000/0.01)·0.001 ≈ 0.7 < 2.
    pub const ARMATURE: f64 = 0.01;
    /// Drive friction of the LWR 4+ before the torque loop, viscous [N·m·s/rad] and Coulomb [N·m]: joint 1's
    /// are identified (Jubien, Gautier, Janot, IFAC 2014, "model C": F_v 14.4, F_c 11.6, from motor
    /// currents, so the whole drive's friction); the other joints' are joint 1's scaled by their effort
    /// limits (176, 176, 100, 100, 100, 38, 38 N·m: the drives are sized to them), an assumption
    /// (`docs/plant.md`).
    pub const LWR_DRIVE_VISCOUS: [f64; 7] = [14.4, 14.4, 8.18, 8.18, 8.18, 3.11, 3.11];
    pub const LWR_DRIVE_COULOMB: [f64; 7] = [11.6, 11.6, 6.59, 6.59, 6.59, 2.50, 2.50];
    /// Gain K_T of the robot's joint torque loop, which divides the drive's friction (and reflected rotor
    /// inertia) by 1 + K_T as the link feels it (Albu-Schäffer, Ott, Hirzinger, IJRR 2007); not published
    /// for the LWR 4+: calibrated on Table I's C_high and C_low rows only (`plant-calibrate`, whose misfit
    /// is flat within 0.2 % between 4.5 and 5 and rises on either side; `docs/plant.md`).
    pub const TORQUE_LOOP_GAIN: f64 = 5.0;
    /// Breakaway over Coulomb friction, F_s / F_c (LuGre), an assumption within the 1-1.5 reported for
    /// geared joints (`docs/plant.md`).
    pub const STICTION_RATIO: f64 = 1.3;
    /// Stribeck velocity of LuGre, and the tanh scale of the smooth law [rad/s].
    pub const FRICTION_VELOCITY: f64 = 0.01;
    /// Elastic deflection of the bristles at breakaway, F_s / σ0 [rad] (LuGre's presliding range; an
    /// assumption of the order of a harmonic drive's lost motion, `docs/plant.md`).
    pub const PRESLIDING_DEFLECTION: f64 = 2e-4;
    /// Standard deviation of the friction's drift from run to run (relative), and its correlation time
    /// [s]: assumptions (`docs/plant.md`).
    pub const FRICTION_VARIATION: f64 = 0.05;
    pub const FRICTION_VARIATION_TIME: f64 = 30.0;
    /// Gravitational acceleration in the base frame [m/s²].
    pub const GRAVITY: [f64; 3] = [0.0, 0.0, -9.81];
    /// Hold stiffness [N·m/rad]: the C_high of the design (a common KRL axis stiffness), so a hold is as
    /// stiff as the high-gain controller the torque learner uses. With the robot's gravity compensation it
    /// holds the arm still; without it the arm sags by g(q)/K (≈ 0.026 rad on A2 at 26 N·m). Stable with
    /// margin at 1 kHz: ω·h ≤ √(1000/0.01)·0.001 ≈ 0.32.
    pub const HOLD_STIFFNESS: f64 = 1000.0;
    /// Hold damping, normalised (ζ, the usual FRI setting).
    pub const HOLD_DAMPING: f64 = 0.7;
    /// Teach-mode damping [N·m·s/rad]. Light beside the friction the link feels on A1 at the default torque
    /// loop (F_c ≈ 1.9 N·m, F_v ≈ 2.4 N·m·s/rad), so a human torque of a few N·m moves the arm at a few
    /// tenths of a rad/s: 3 N·m gives (3 − 1.9)/(2.4 + 1) ≈ 0.3 rad/s. Explicit at 1 kHz with 0.01 kg·m²
    /// armature: h·D/M ≤ 0.1.
    pub const TEACH_DAMPING: f64 = 1.0;
    /// The largest stiffness a command may ask for [N·m/rad] (stable at 1 kHz with the default armature).
    pub const MAX_STIFFNESS: f64 = 5000.0;
    /// Control period \[s\] (1 kHz, as FRI).
    pub const PERIOD: f64 = 0.001;
    /// Integrator sub-steps per control period.
    pub const SUBSTEPS: u32 = 1;
    /// Resolution of the joint position sensors [rad]: 0.01°, the DLR link-side position sensors (dlr.de,
    /// "Sensors" of the LWR III; the LWR 4+'s are not published).
    pub const ENCODER_RESOLUTION: f64 = 1.745e-4;
    /// Noise of the joint torque sensors [N·m]: an assumption (no figure published, `docs/plant.md`).
    pub const TORQUE_NOISE: f64 = 0.05;
}

/// What the simulated robot is made of beyond the URDF's rigid bodies. This is the *true* plant; the
/// robot's own controller may know it only approximately (see [`PlantSettings`]).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModelSettings {
    /// Armature (reflected rotor inertia as the torque loop leaves it) per joint [kg·m²], or one value for all.
    pub armature: Vec<f64>,
    /// The friction law (`crate::friction`).
    pub friction_law: FrictionLaw,
    /// Drive friction before the torque loop, viscous σ2 [N·m·s/rad], per joint or one value for all.
    pub viscous: Vec<f64>,
    /// Drive friction before the torque loop, Coulomb F_c [N·m], per joint or one value for all.
    pub coulomb: Vec<f64>,
    /// Gain K_T of the joint torque loop: the link feels the drive friction divided by 1 + K_T.
    pub torque_loop_gain: f64,
    /// F_s / F_c (LuGre).
    pub stiction_ratio: f64,
    /// v_s: Stribeck velocity (LuGre), tanh scale (smooth) [rad/s].
    pub friction_velocity: f64,
    /// F_s / σ0, the bristles' deflection at breakaway [rad] (LuGre).
    pub presliding_deflection: f64,
    /// Standard deviation of the friction's drift (relative; 0: the same friction in every run).
    pub friction_variation: f64,
    /// Correlation time of the drift [s].
    pub friction_variation_time: f64,
    /// Tool mass \[kg\]: a point mass added to the last body.
    pub tool_mass: f64,
    /// Where the tool's mass sits, in the flange (last body) frame \[m\].
    pub tool_offset: [f64; 3],
    /// Gravitational acceleration in the base frame [m/s²].
    pub gravity: [f64; 3],
}

impl Default for ModelSettings {
    fn default() -> Self {
        Self {
            armature: vec![defaults::ARMATURE],
            friction_law: FrictionLaw::default(),
            viscous: defaults::LWR_DRIVE_VISCOUS.to_vec(),
            coulomb: defaults::LWR_DRIVE_COULOMB.to_vec(),
            torque_loop_gain: defaults::TORQUE_LOOP_GAIN,
            stiction_ratio: defaults::STICTION_RATIO,
            friction_velocity: defaults::FRICTION_VELOCITY,
            presliding_deflection: defaults::PRESLIDING_DEFLECTION,
            friction_variation: defaults::FRICTION_VARIATION,
            friction_variation_time: defaults::FRICTION_VARIATION_TIME,
            tool_mass: 0.0,
            tool_offset: [0.0; 3],
            gravity: defaults::GRAVITY,
        }
    }
}

impl ModelSettings {
    /// Rigid bodies only: no armature, no friction, no tool (what Pinocchio computes from the URDF).
    pub fn rigid() -> Self {
        Self { armature: vec![0.0], ..Self::default() }.without_friction()
    }

    /// No friction.
    pub fn without_friction(mut self) -> Self {
        self.viscous = vec![0.0];
        self.coulomb = vec![0.0];
        self.friction_variation = 0.0;
        self
    }

    /// The friction the link feels: the drive's divided by 1 + K_T, LuGre's bristles from the presliding
    /// deflection (σ0 = F_s / deflection) and critically damped on the joint's armature (σ1 = 2 √(σ0 A)).
    fn friction(&self, dof: usize, armature: &[f64]) -> Result<FrictionParameters, PlantError> {
        let viscous =
            per_joint("viscous friction (--viscous)", &self.viscous, dof, 0.0, f64::INFINITY, "N·m·s/rad")?;
        let coulomb =
            per_joint("Coulomb friction (--coulomb)", &self.coulomb, dof, 0.0, f64::INFINITY, "N·m")?;
        non_negative("torque_loop_gain (--torque-loop-gain)", self.torque_loop_gain, "")?;
        if !(self.stiction_ratio.is_finite() && self.stiction_ratio >= 1.0) {
            return Err(PlantError::setting(
                "stiction_ratio (--stiction-ratio)",
                format!("{}; expected a finite F_s/F_c ≥ 1", self.stiction_ratio),
            ));
        }
        positive("friction_velocity (--friction-velocity)", self.friction_velocity, "rad/s")?;
        positive("presliding_deflection (--presliding-deflection)", self.presliding_deflection, "rad")?;
        if !(self.friction_variation.is_finite() && (0.0..=0.5).contains(&self.friction_variation)) {
            return Err(PlantError::setting(
                "friction_variation (--friction-variation)",
                format!("{}; expected a relative standard deviation in [0, 0.5]", self.friction_variation),
            ));
        }
        positive("friction_variation_time (--friction-variation-time)", self.friction_variation_time, "s")?;
        let link = 1.0 / (1.0 + self.torque_loop_gain);
        let viscous: Vec<f64> = viscous.iter().map(|v| v * link).collect();
        let coulomb: Vec<f64> = coulomb.iter().map(|c| c * link).collect();
        let stiction: Vec<f64> = coulomb.iter().map(|c| c * self.stiction_ratio).collect();
        let bristle_stiffness: Vec<f64> = stiction.iter().map(|f| f / self.presliding_deflection).collect();
        let bristle_damping =
            bristle_stiffness.iter().zip(armature).map(|(s0, a)| 2.0 * (s0 * a).sqrt()).collect();
        Ok(FrictionParameters {
            law: self.friction_law,
            viscous,
            coulomb,
            stiction,
            velocity_scale: self.friction_velocity,
            bristle_stiffness,
            bristle_damping,
            variation: self.friction_variation,
            variation_time: self.friction_variation_time,
        })
    }

    /// The model the plant integrates: `urdf_model` with this armature, gravity and tool, and its friction.
    pub fn apply(&self, urdf_model: &RobotModel) -> Result<(RobotModel, Friction), PlantError> {
        let dof = urdf_model.dof();
        let armature = per_joint("armature (--armature)", &self.armature, dof, 0.0, f64::INFINITY, "kg·m²")?;
        let friction = self.friction(dof, &armature)?;
        non_negative("tool_mass (--tool-mass)", self.tool_mass, "kg")?;
        finite3("tool_offset (--tool-offset)", &self.tool_offset, "m")?;
        finite3("gravity (--gravity)", &self.gravity, "m/s²")?;
        let mut model = urdf_model.clone();
        model.set_armature(&armature)?;
        model.set_gravity(Vector3::from(self.gravity))?;
        model.add_point_mass(self.tool_mass, &Vector3::from(self.tool_offset))?;
        Ok((model, Friction::new(friction)))
    }
}

/// How the simulated robot behaves. A plant configuration file (`--config`) is this in TOML.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlantSettings {
    /// The true plant.
    pub model: ModelSettings,
    /// The robot compensates its own gravity (`τ_motor = τ_cmd + g_model(q)`), as a real LWR does.
    pub gravity_compensation: bool,
    /// Model error of the compensating model: its masses and inertias are this multiple of the true ones
    /// (1 = exact).
    pub gravity_model_mass_scale: f64,
    /// Whether the compensating model includes the tool mass (a real robot knows it only if configured).
    pub gravity_model_knows_tool: bool,
    /// What the impedance law's damping acts on (`crate::controller`).
    pub damping_reference: DampingReference,
    /// Standard deviation of the measurement noise on q \[rad\] (0 = off).
    pub noise_q: f64,
    /// Standard deviation of the measurement noise on q̇ [rad/s] (0 = off).
    pub noise_qd: f64,
    /// Resolution of the joint position sensors [rad]: the measured q is quantised to it (0 = exact).
    pub encoder_resolution: f64,
    /// Standard deviation of the torque sensors' noise on the measured torque [N·m] (0 = off).
    pub torque_noise: f64,
    /// Seed of the noise and drift generator (ChaCha8): equal seeds give bit-identical runs.
    pub seed: u64,
    /// Hold stiffness per joint [N·m/rad], or one value for all.
    pub hold_stiffness: Vec<f64>,
    /// Hold damping per joint, normalised ζ in [0, 1], or one value for all.
    pub hold_damping: Vec<f64>,
    /// Teach-mode damping per joint [N·m·s/rad], or one value for all.
    pub teach_damping: Vec<f64>,
    /// Largest stiffness a command may ask for [N·m/rad].
    pub max_stiffness: f64,
    /// Control period h \[s\].
    pub period: f64,
    /// Integrator sub-steps per period (the controller torque is held over all of them).
    pub substeps: u32,
    /// Start configuration \[rad\] (at rest); `None`: all zeros.
    pub initial_q: Option<Vec<f64>>,
}

impl Default for PlantSettings {
    fn default() -> Self {
        Self {
            model: ModelSettings::default(),
            gravity_compensation: true,
            gravity_model_mass_scale: 1.0,
            gravity_model_knows_tool: false,
            damping_reference: DampingReference::default(),
            noise_q: 0.0,
            noise_qd: 0.0,
            encoder_resolution: defaults::ENCODER_RESOLUTION,
            torque_noise: defaults::TORQUE_NOISE,
            seed: 0,
            hold_stiffness: vec![defaults::HOLD_STIFFNESS],
            hold_damping: vec![defaults::HOLD_DAMPING],
            teach_damping: vec![defaults::TEACH_DAMPING],
            max_stiffness: defaults::MAX_STIFFNESS,
            period: defaults::PERIOD,
            substeps: defaults::SUBSTEPS,
            initial_q: None,
        }
    }
}

impl PlantSettings {
    /// These settings with exact sensors: no quantisation, no noise (tests of the physics compare the
    /// measured state with the true one).
    pub fn exact_sensors(self) -> Self {
        Self { encoder_resolution: 0.0, torque_noise: 0.0, noise_q: 0.0, noise_qd: 0.0, ..self }
    }

    /// Settings from a plant configuration file (TOML with the field names of [`PlantSettings`], the
    /// model's under `[model]`; anything left out keeps its default).
    pub fn from_file(path: &std::path::Path) -> Result<Self, PlantError> {
        let name = format!("the plant configuration {}", path.display());
        let text = std::fs::read_to_string(path).map_err(|e| PlantError::setting(&name, e.to_string()))?;
        toml::from_str(&text).map_err(|e| PlantError::setting(&name, e.to_string()))
    }

    /// The settings as a plant configuration file.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("plant settings serialise to TOML")
    }
}

/// [`PlantSettings`] resolved for one robot: every per-joint list has `dof` entries.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ResolvedSettings {
    pub hold_stiffness: Vec<f64>,
    pub hold_damping: Vec<f64>,
    pub teach_damping: Vec<f64>,
    pub initial_q: Vec<f64>,
}

impl PlantSettings {
    /// Checks every setting against `model` (the URDF model). Errors name the setting and its flag.
    pub fn validate(&self, model: &RobotModel) -> Result<(), PlantError> {
        self.model.apply(model)?;
        self.resolve(model).map(|_| ())
    }

    pub(crate) fn resolve(&self, model: &RobotModel) -> Result<ResolvedSettings, PlantError> {
        let dof = model.dof();
        non_negative(
            "gravity_model_mass_scale (--gravity-model-mass-scale)",
            self.gravity_model_mass_scale,
            "",
        )?;
        non_negative("noise_q (--noise-q)", self.noise_q, "rad")?;
        non_negative("noise_qd (--noise-qd)", self.noise_qd, "rad/s")?;
        non_negative("encoder_resolution (--encoder-resolution)", self.encoder_resolution, "rad")?;
        non_negative("torque_noise (--torque-noise)", self.torque_noise, "N·m")?;
        positive("max_stiffness (--max-stiffness)", self.max_stiffness, "N·m/rad")?;
        positive("period (--period)", self.period, "s")?;
        if self.period > 1.0 {
            return Err(PlantError::setting(
                "period (--period)",
                format!("{} s is longer than 1 s", self.period),
            ));
        }
        if !(1..=1000).contains(&self.substeps) {
            return Err(PlantError::setting(
                "substeps (--substeps)",
                format!("{} is outside 1..=1000", self.substeps),
            ));
        }
        let hold_stiffness = per_joint(
            "hold_stiffness (--hold-stiffness)",
            &self.hold_stiffness,
            dof,
            0.0,
            self.max_stiffness,
            "N·m/rad",
        )?;
        let hold_damping = per_joint("hold_damping (--hold-damping)", &self.hold_damping, dof, 0.0, 1.0, "")?;
        let teach_damping = per_joint(
            "teach_damping (--teach-damping)",
            &self.teach_damping,
            dof,
            0.0,
            f64::INFINITY,
            "N·m·s/rad",
        )?;
        let initial_q = match &self.initial_q {
            None => vec![0.0; dof],
            Some(q) => {
                if q.len() != dof {
                    return Err(PlantError::setting(
                        "initial_q (--initial-q)",
                        format!("has {} entries; expected {dof} (one per joint)", q.len()),
                    ));
                }
                for (i, (v, l)) in q.iter().zip(model.limits()).enumerate() {
                    if !(v.is_finite() && *v >= l.lower && *v <= l.upper) {
                        return Err(PlantError::setting(
                            "initial_q (--initial-q)",
                            format!(
                                "entry {i} = {v} rad is outside the position limits [{}, {}]",
                                l.lower, l.upper
                            ),
                        ));
                    }
                }
                q.clone()
            }
        };
        Ok(ResolvedSettings { hold_stiffness, hold_damping, teach_damping, initial_q })
    }
}

/// A per-joint list: `dof` entries, or one broadcast to every joint; each within `[min, max]`.
fn per_joint(
    name: &str,
    values: &[f64],
    dof: usize,
    min: f64,
    max: f64,
    unit: &str,
) -> Result<Vec<f64>, PlantError> {
    let out = match values.len() {
        1 => vec![values[0]; dof],
        n if n == dof => values.to_vec(),
        n => {
            let hint =
                if n == 7 { " (the defaults are the LWR 4+'s 7 values: give this robot's)" } else { "" };
            return Err(PlantError::setting(
                name,
                format!(
                    "has {n} entries; expected 1 (applied to every joint) or {dof} (one per joint){hint}"
                ),
            ));
        }
    };
    let unit = if unit.is_empty() { String::new() } else { format!(" {unit}") };
    for (i, v) in out.iter().enumerate() {
        if !(v.is_finite() && *v >= min && *v <= max) {
            let range = if max.is_infinite() { format!("≥ {min}") } else { format!("in [{min}, {max}]") };
            return Err(PlantError::setting(
                name,
                format!("entry {i} = {v}{unit}; expected a finite value {range}"),
            ));
        }
    }
    Ok(out)
}

fn positive(name: &str, v: f64, unit: &str) -> Result<(), PlantError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PlantError::setting(name, format!("{v} {unit}; expected a finite value > 0")))
    }
}

fn non_negative(name: &str, v: f64, unit: &str) -> Result<(), PlantError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(PlantError::setting(name, format!("{v} {unit}; expected a finite value ≥ 0")))
    }
}

fn finite3(name: &str, v: &[f64; 3], unit: &str) -> Result<(), PlantError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(PlantError::setting(
            name,
            format!("({}, {}, {}) {unit}; expected finite numbers", v[0], v[1], v[2]),
        ))
    }
}

fn three(name: &str, v: &[f64]) -> Result<[f64; 3], PlantError> {
    <[f64; 3]>::try_from(v)
        .map_err(|_| PlantError::setting(name, format!("has {} entries; expected 3 (x,y,z)", v.len())))
}

/// Command-line flags of the simulated robot (flatten into a clap command with `#[command(flatten)]`).
/// Lists are comma-separated: one value for every joint, or one per joint.
// Units in brackets are for --help, not rustdoc links.
#[allow(rustdoc::broken_intra_doc_links)]
#[derive(Args, Clone, Debug, PartialEq)]
pub struct PlantArgs {
    /// URDF of the robot: a serial chain of revolute joints [default: the shipped KUKA LWR 4+]
    #[arg(long, value_name = "FILE")]
    pub urdf: Option<PathBuf>,
    /// Armature (reflected rotor inertia) [kg·m²], one value or one per joint
    #[arg(long, value_name = "KGM2,..", value_delimiter = ',', default_value = "0.01")]
    pub armature: Vec<f64>,
    /// A plant configuration file (TOML: every setting below by its name, e.g. `torque_loop_gain = 10`,
    /// `[model]` for the model's); the flags are then ignored, only --urdf applies (docs/plant.md)
    #[arg(long, value_name = "FILE.toml")]
    pub config: Option<PathBuf>,
    /// Friction law: lugre (stiction, Stribeck, presliding hysteresis) or smooth (Coulomb tanh + viscous)
    #[arg(long, value_enum, default_value_t = FrictionLaw::default())]
    pub friction_law: FrictionLaw,
    /// Drive viscous friction before the torque loop [N·m·s/rad], one value or one per joint [default: LWR
    /// 4+ values 14.4,14.4,8.18,8.18,8.18,3.11,3.11]
    #[arg(long, value_name = "NMS,..", value_delimiter = ',')]
    pub viscous: Option<Vec<f64>>,
    /// Drive Coulomb friction before the torque loop [N·m], one value or one per joint [default: LWR 4+
    /// values 11.6,11.6,6.59,6.59,6.59,2.5,2.5]
    #[arg(long, value_name = "NM,..", value_delimiter = ',')]
    pub coulomb: Option<Vec<f64>>,
    /// Gain K_T of the joint torque loop: the link feels the drive friction divided by 1 + K_T
    #[arg(long, value_name = "K_T", default_value_t = defaults::TORQUE_LOOP_GAIN)]
    pub torque_loop_gain: f64,
    /// Breakaway over Coulomb friction F_s/F_c (LuGre)
    #[arg(long, value_name = "RATIO", default_value_t = defaults::STICTION_RATIO)]
    pub stiction_ratio: f64,
    /// Stribeck velocity (LuGre) or tanh scale (smooth) of the friction [rad/s]
    #[arg(long, value_name = "RAD_S", default_value_t = defaults::FRICTION_VELOCITY)]
    pub friction_velocity: f64,
    /// The bristles' elastic deflection at breakaway F_s/σ0 (LuGre) [rad]
    #[arg(long, value_name = "RAD", default_value_t = defaults::PRESLIDING_DEFLECTION)]
    pub presliding_deflection: f64,
    /// Standard deviation of the friction's drift from run to run (relative, 0 = none)
    #[arg(long, value_name = "SIGMA", default_value_t = defaults::FRICTION_VARIATION)]
    pub friction_variation: f64,
    /// Correlation time of the friction's drift [s]
    #[arg(long, value_name = "S", default_value_t = defaults::FRICTION_VARIATION_TIME)]
    pub friction_variation_time: f64,
    /// No joint friction at all (overrides --viscous and --coulomb)
    #[arg(long, conflicts_with_all = ["viscous", "coulomb"])]
    pub no_friction: bool,
    /// What the impedance law's damping acts on: the measured velocity, or its error against the velocity
    /// of the commanded setpoints (their finite difference, as a robot's interpolator knows it)
    #[arg(long, value_enum, default_value_t = DampingReference::default())]
    pub damping_reference: DampingReference,
    /// Tool mass on the flange [kg] (a point mass at --tool-offset)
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
    /// Gravitational acceleration in the base frame [m/s²]
    #[arg(
        long,
        value_name = "X,Y,Z",
        value_delimiter = ',',
        allow_negative_numbers = true,
        default_value = "0,0,-9.81"
    )]
    pub gravity: Vec<f64>,
    /// Turn off the robot's own gravity compensation (τ_ff must then carry gravity too)
    #[arg(long)]
    pub no_gravity_compensation: bool,
    /// Model error of the gravity compensation: its masses are this multiple of the true ones (1 = exact)
    #[arg(long, value_name = "SCALE", default_value_t = 1.0)]
    pub gravity_model_mass_scale: f64,
    /// The gravity compensation knows the tool mass (by default it does not)
    #[arg(long)]
    pub gravity_model_knows_tool: bool,
    /// Standard deviation of the noise on measured positions [rad] (0 = off)
    #[arg(long, value_name = "RAD", default_value_t = 0.0)]
    pub noise_q: f64,
    /// Standard deviation of the noise on measured velocities [rad/s] (0 = off)
    #[arg(long, value_name = "RAD_S", default_value_t = 0.0)]
    pub noise_qd: f64,
    /// Resolution of the joint position sensors [rad] (measured q is quantised to it; 0 = exact)
    #[arg(long, value_name = "RAD", default_value_t = defaults::ENCODER_RESOLUTION)]
    pub encoder_resolution: f64,
    /// Standard deviation of the joint torque sensors' noise on the measured torque [N·m] (0 = off)
    #[arg(long, value_name = "NM", default_value_t = defaults::TORQUE_NOISE)]
    pub torque_noise: f64,
    /// Seed of the measurement noise and the friction's drift (equal seeds give bit-identical runs)
    #[arg(long, value_name = "N", default_value_t = 0)]
    pub seed: u64,
    /// Hold stiffness [N·m/rad], one value or one per joint
    #[arg(long, value_name = "NM_RAD,..", value_delimiter = ',', default_value = "1000")]
    pub hold_stiffness: Vec<f64>,
    /// Hold damping, normalised ζ in [0, 1], one value or one per joint
    #[arg(long, value_name = "ZETA,..", value_delimiter = ',', default_value = "0.7")]
    pub hold_damping: Vec<f64>,
    /// Teach-mode damping [N·m·s/rad], one value or one per joint
    #[arg(long, value_name = "NMS_RAD,..", value_delimiter = ',', default_value = "1")]
    pub teach_damping: Vec<f64>,
    /// Largest stiffness a command may ask for [N·m/rad]
    #[arg(long, value_name = "NM_RAD", default_value_t = defaults::MAX_STIFFNESS)]
    pub max_stiffness: f64,
    /// Control period [s]
    #[arg(long, value_name = "S", default_value_t = defaults::PERIOD)]
    pub period: f64,
    /// Integrator sub-steps per control period (the controller torque is held over all of them)
    #[arg(long, value_name = "N", default_value_t = defaults::SUBSTEPS)]
    pub substeps: u32,
    /// Start configuration [rad], one per joint [default: all zeros, the arm pointing up]
    #[arg(long, value_name = "RAD,..", value_delimiter = ',', allow_negative_numbers = true)]
    pub initial_q: Option<Vec<f64>>,
}

impl Default for PlantArgs {
    /// The same values as the flags' defaults.
    fn default() -> Self {
        let s = PlantSettings::default();
        Self {
            urdf: None,
            config: None,
            armature: s.model.armature,
            friction_law: s.model.friction_law,
            viscous: None,
            coulomb: None,
            torque_loop_gain: s.model.torque_loop_gain,
            stiction_ratio: s.model.stiction_ratio,
            friction_velocity: s.model.friction_velocity,
            presliding_deflection: s.model.presliding_deflection,
            friction_variation: s.model.friction_variation,
            friction_variation_time: s.model.friction_variation_time,
            no_friction: false,
            damping_reference: s.damping_reference,
            tool_mass: s.model.tool_mass,
            tool_offset: s.model.tool_offset.to_vec(),
            gravity: s.model.gravity.to_vec(),
            no_gravity_compensation: !s.gravity_compensation,
            gravity_model_mass_scale: s.gravity_model_mass_scale,
            gravity_model_knows_tool: s.gravity_model_knows_tool,
            noise_q: s.noise_q,
            noise_qd: s.noise_qd,
            encoder_resolution: s.encoder_resolution,
            torque_noise: s.torque_noise,
            seed: s.seed,
            hold_stiffness: s.hold_stiffness,
            hold_damping: s.hold_damping,
            teach_damping: s.teach_damping,
            max_stiffness: s.max_stiffness,
            period: s.period,
            substeps: s.substeps,
            initial_q: None,
        }
    }
}

impl PlantArgs {
    /// The robot model (from `--urdf` or the shipped LWR 4+) and the validated settings.
    pub fn to_settings(&self) -> Result<(RobotModel, PlantSettings), PlantError> {
        let model = match &self.urdf {
            Some(path) => RobotModel::from_urdf_file(path)?,
            None => RobotModel::lwr4plus(),
        };
        if let Some(path) = &self.config {
            let settings = PlantSettings::from_file(path)?;
            settings.validate(&model)?;
            return Ok((model, settings));
        }
        let defaults = ModelSettings::default();
        let (viscous, coulomb) = if self.no_friction {
            (vec![0.0], vec![0.0])
        } else {
            (
                self.viscous.clone().unwrap_or(defaults.viscous),
                self.coulomb.clone().unwrap_or(defaults.coulomb),
            )
        };
        let settings = PlantSettings {
            model: ModelSettings {
                armature: self.armature.clone(),
                friction_law: self.friction_law,
                viscous,
                coulomb,
                torque_loop_gain: self.torque_loop_gain,
                stiction_ratio: self.stiction_ratio,
                friction_velocity: self.friction_velocity,
                presliding_deflection: self.presliding_deflection,
                friction_variation: if self.no_friction { 0.0 } else { self.friction_variation },
                friction_variation_time: self.friction_variation_time,
                tool_mass: self.tool_mass,
                tool_offset: three("tool_offset (--tool-offset)", &self.tool_offset)?,
                gravity: three("gravity (--gravity)", &self.gravity)?,
            },
            gravity_compensation: !self.no_gravity_compensation,
            gravity_model_mass_scale: self.gravity_model_mass_scale,
            gravity_model_knows_tool: self.gravity_model_knows_tool,
            damping_reference: self.damping_reference,
            noise_q: self.noise_q,
            noise_qd: self.noise_qd,
            encoder_resolution: self.encoder_resolution,
            torque_noise: self.torque_noise,
            seed: self.seed,
            hold_stiffness: self.hold_stiffness.clone(),
            hold_damping: self.hold_damping.clone(),
            teach_damping: self.teach_damping.clone(),
            max_stiffness: self.max_stiffness,
            period: self.period,
            substeps: self.substeps,
            initial_q: self.initial_q.clone(),
        };
        settings.validate(&model)?;
        Ok((model, settings))
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser, Debug)]
    struct Cli {
        #[command(flatten)]
        plant: PlantArgs,
    }

    #[test]
    fn flag_defaults_equal_the_settings_defaults() {
        let cli = Cli::try_parse_from(["plant"]).unwrap();
        assert_eq!(cli.plant, PlantArgs::default());
        let (model, settings) = cli.plant.to_settings().unwrap();
        assert_eq!(model.dof(), 7);
        assert_eq!(settings, PlantSettings::default());
    }

    #[test]
    fn lists_broadcast_or_need_one_entry_per_joint() {
        let cli = Cli::try_parse_from(["plant", "--viscous", "0.1,0.2", "--gravity", "0,0,-1.62"]).unwrap();
        let err = cli.plant.to_settings().unwrap_err().to_string();
        assert_eq!(err, "viscous friction (--viscous): has 2 entries; expected 1 (applied to every joint) or 7 (one per joint)");
        let cli =
            Cli::try_parse_from(["plant", "--armature", "0.02", "--initial-q", "0,-0.5,0,1,0,0,0"]).unwrap();
        let (_, s) = cli.plant.to_settings().unwrap();
        assert_eq!(s.model.armature, vec![0.02]);
        assert_eq!(s.initial_q.as_deref(), Some(&[0.0, -0.5, 0.0, 1.0, 0.0, 0.0, 0.0][..]));
        let cli = Cli::try_parse_from(["plant", "--hold-stiffness", "6000"]).unwrap();
        let err = cli.plant.to_settings().unwrap_err().to_string();
        assert!(err.contains("hold_stiffness (--hold-stiffness): entry 0 = 6000 N·m/rad"), "{err}");
        assert!(Cli::try_parse_from(["plant", "--no-friction", "--viscous", "1"]).is_err());
        let cli = Cli::try_parse_from(["plant", "--tool-offset", "0,0"]).unwrap();
        let err = cli.plant.to_settings().unwrap_err().to_string();
        assert_eq!(err, "tool_offset (--tool-offset): has 2 entries; expected 3 (x,y,z)");
        let cli = Cli::try_parse_from(["plant", "--urdf", "/nonexistent/robot.urdf"]).unwrap();
        let err = cli.plant.to_settings().unwrap_err().to_string();
        assert!(err.starts_with("cannot read URDF /nonexistent/robot.urdf"), "{err}");
    }
}
