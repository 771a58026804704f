//! Joint friction, the part of the paper's ε(q, q̇, q̈) in eq. 1 that the plant models (`docs/plant.md`).
//!
//! Per joint, one of two laws, opposing the motion:
//! - **smooth Coulomb**: `f = σ2 q̇ + F_c tanh(q̇ / v_s)`, memoryless;
//! - **LuGre** (Canudas de Wit, Olsson, Åström, Lischinsky, IEEE TAC 40(3), 1995): a bristle deflection z
//!   with `ż = q̇ − σ0 |q̇| z / g(q̇)`, `f = σ0 z + σ1 ż + σ2 q̇`, `g(q̇) = F_c + (F_s − F_c) e^{−(q̇/v_s)²}`:
//!   stiction (a joint at rest holds against torques up to F_s, creeping elastically by at most F_s/σ0),
//!   the Stribeck drop from F_s to F_c as it starts sliding, and presliding hysteresis (the bristles keep
//!   their deflection when the motion reverses).
//!
//! Both are multiplied by a slowly drifting factor `1 + δ_j(t)`: friction that is not the same from one run
//! to the next (temperature and lubrication, `docs/plant.md`). δ_j is an Ornstein–Uhlenbeck process in robot
//! time, `dδ = −δ dt/T + σ √(2/T) dW`: stationary standard deviation σ, correlation time T, drawn from the
//! plant's seeded generator once per control period.
//!
//! **Integration.** Both laws are stiff near rest (the smooth Coulomb slope F_c/v_s is 100 N·m·s/rad at
//! F_c = 1 N·m, v_s = 0.01 rad/s; LuGre's bristles are a spring σ0 of thousands of N·m/rad), so the plant
//! integrates friction implicitly: over a step of δ it needs f as an affine function of the velocity at
//! the step's end, `f(q̇⁺) = f₀ + b (q̇⁺ − q̇)`, and [`Friction::torque_and_slope`] gives (f₀, b). For LuGre
//! the bristle update is backward Euler in z with the sliding rate `a = σ0 |q̇| / g(q̇)` taken at the step's
//! start: `z⁺ = (z + δ q̇⁺) / (1 + δ a)`, so `b = (σ0 δ + σ1) / (1 + δ a) + σ2`. [`Friction::advance`] then
//! commits z⁺. Everything is allocation-free.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

/// Which friction law the plant integrates.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize, clap::ValueEnum,
)]
#[serde(rename_all = "snake_case")]
pub enum FrictionLaw {
    /// `σ2 q̇ + F_c tanh(q̇/v_s)`: no memory, no stiction.
    Smooth,
    /// LuGre: stiction, Stribeck, presliding hysteresis.
    #[default]
    Lugre,
}

/// Per-joint friction coefficients, link side (what the joint feels after the robot's torque loop).
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionParameters {
    pub law: FrictionLaw,
    /// σ2, viscous [N·m·s/rad].
    pub viscous: Vec<f64>,
    /// F_c, Coulomb [N·m].
    pub coulomb: Vec<f64>,
    /// F_s, breakaway (static) [N·m], ≥ F_c; LuGre only.
    pub stiction: Vec<f64>,
    /// v_s: the smooth law's tanh scale, LuGre's Stribeck velocity [rad/s].
    pub velocity_scale: f64,
    /// σ0, bristle stiffness [N·m/rad]; LuGre only.
    pub bristle_stiffness: Vec<f64>,
    /// σ1, bristle damping [N·m·s/rad]; LuGre only.
    pub bristle_damping: Vec<f64>,
    /// σ of the drift factor (relative; 0: friction is the same in every run).
    pub variation: f64,
    /// T of the drift factor [s].
    pub variation_time: f64,
}

impl FrictionParameters {
    /// No friction on `dof` joints.
    pub fn none(dof: usize) -> Self {
        Self {
            law: FrictionLaw::Smooth,
            viscous: vec![0.0; dof],
            coulomb: vec![0.0; dof],
            stiction: vec![0.0; dof],
            velocity_scale: 0.01,
            bristle_stiffness: vec![0.0; dof],
            bristle_damping: vec![0.0; dof],
            variation: 0.0,
            variation_time: 1.0,
        }
    }
}

/// The friction of every joint and its state: bristle deflections and drift factors.
#[derive(Clone, Debug, PartialEq)]
pub struct Friction {
    parameters: FrictionParameters,
    /// Bristle deflection z per joint [rad] (LuGre).
    bristles: Vec<f64>,
    /// δ per joint: the friction of the moment is (1 + δ) times the nominal.
    drift: Vec<f64>,
}

impl Friction {
    pub fn new(parameters: FrictionParameters) -> Self {
        let n = parameters.viscous.len();
        Self { parameters, bristles: vec![0.0; n], drift: vec![0.0; n] }
    }

    /// No friction on `dof` joints.
    pub fn none(dof: usize) -> Self {
        Self::new(FrictionParameters::none(dof))
    }

    pub fn parameters(&self) -> &FrictionParameters {
        &self.parameters
    }

    /// Whether every coefficient is zero.
    pub fn is_zero(&self) -> bool {
        let p = &self.parameters;
        p.viscous.iter().chain(&p.coulomb).chain(&p.stiction).all(|c| *c == 0.0)
    }

    /// The drift factor `1 + δ_j` in effect (never below 0: friction does not push).
    pub fn factor(&self, joint: usize) -> f64 {
        (1.0 + self.drift[joint]).max(0.0)
    }

    /// Bristle deflection z of `joint` [rad].
    pub fn bristle(&self, joint: usize) -> f64 {
        self.bristles[joint]
    }

    /// A joint put somewhere at rest (a reset): its bristles relax.
    pub fn relax(&mut self) {
        self.bristles.fill(0.0);
    }

    /// g(q̇) of LuGre, drift included [N·m]: the friction a steady slide at `qd` meets, minus its viscous
    /// part.
    fn sliding_level(&self, joint: usize, qd: f64) -> f64 {
        let p = &self.parameters;
        let (fc, fs) = (p.coulomb[joint], p.stiction[joint].max(p.coulomb[joint]));
        let r = qd / p.velocity_scale;
        self.factor(joint) * (fc + (fs - fc) * (-r * r).exp())
    }

    /// Steady-state friction at a constant `qd` [N·m] (no memory): the smooth law itself, or LuGre's sliding
    /// curve `g(q̇) sign(q̇) + σ2 q̇`. What `plant-sim dynamics` reports.
    pub fn torque(&self, joint: usize, qd: f64) -> f64 {
        let p = &self.parameters;
        let viscous = self.factor(joint) * p.viscous[joint] * qd;
        match p.law {
            FrictionLaw::Smooth => {
                viscous + self.factor(joint) * p.coulomb[joint] * (qd / p.velocity_scale).tanh()
            }
            FrictionLaw::Lugre if qd == 0.0 => 0.0,
            FrictionLaw::Lugre => viscous + self.sliding_level(joint, qd) * qd.signum(),
        }
    }

    /// (f₀, b): the friction over a step of `dt` as `f₀ + b (q̇⁺ − qd)` in the velocity q̇⁺ at the step's end
    /// (module documentation) [N·m, N·m·s/rad].
    #[inline]
    pub fn torque_and_slope(&self, joint: usize, qd: f64, dt: f64) -> (f64, f64) {
        let p = &self.parameters;
        let viscous = self.factor(joint) * p.viscous[joint];
        match p.law {
            FrictionLaw::Smooth => {
                let fc = self.factor(joint) * p.coulomb[joint];
                if fc == 0.0 {
                    return (viscous * qd, viscous);
                }
                let t = (qd / p.velocity_scale).tanh();
                (viscous * qd + fc * t, viscous + fc / p.velocity_scale * (1.0 - t * t))
            }
            FrictionLaw::Lugre => {
                let (s0, s1) = (p.bristle_stiffness[joint], p.bristle_damping[joint]);
                if s0 == 0.0 {
                    return (viscous * qd, viscous);
                }
                let z = self.bristles[joint];
                let g = self.sliding_level(joint, qd);
                let a = if g > 0.0 { s0 * qd.abs() / g } else { 0.0 };
                let z_next = (z + dt * qd) / (1.0 + dt * a);
                let f0 = s0 * z_next + s1 * (z_next - z) / dt + viscous * qd;
                (f0, (s0 * dt + s1) / (1.0 + dt * a) + viscous)
            }
        }
    }

    /// Commit the bristle deflection of `joint` after a step of `dt` that started at `qd_before` and ended
    /// at `qd_after` (LuGre; nothing for the smooth law).
    #[inline]
    pub fn advance(&mut self, joint: usize, qd_before: f64, qd_after: f64, dt: f64) {
        let p = &self.parameters;
        if p.law != FrictionLaw::Lugre || p.bristle_stiffness[joint] == 0.0 {
            return;
        }
        let s0 = p.bristle_stiffness[joint];
        let g = self.sliding_level(joint, qd_before);
        let a = if g > 0.0 { s0 * qd_before.abs() / g } else { 0.0 };
        self.bristles[joint] = (self.bristles[joint] + dt * qd_after) / (1.0 + dt * a);
    }

    /// One control period `h` of the drift factors (exact Ornstein–Uhlenbeck update). Draws from `rng`
    /// only when the variation is on, so that a plant without it keeps its noise sequence.
    pub fn drift_step(&mut self, h: f64, rng: &mut ChaCha8Rng) {
        let (sigma, time) = (self.parameters.variation, self.parameters.variation_time);
        if sigma == 0.0 {
            return;
        }
        let decay = (-h / time).exp();
        let spread = sigma * (1.0 - decay * decay).sqrt();
        for d in &mut self.drift {
            let w: f64 = rng.sample(StandardNormal);
            *d = *d * decay + spread * w;
        }
    }

    /// Draw every drift factor from its stationary distribution (the plant's first state: a robot that has
    /// been running, not one started at the nominal friction).
    pub fn drift_start(&mut self, rng: &mut ChaCha8Rng) {
        let sigma = self.parameters.variation;
        if sigma == 0.0 {
            return;
        }
        for d in &mut self.drift {
            let w: f64 = rng.sample(StandardNormal);
            *d = sigma * w;
        }
    }
}
