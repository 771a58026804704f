//! The paper's three controllers as settings of the robot's joint-impedance law
//! τ = K(q_d − q) − D q̇ + τ_ff (eq. 14; eq. 9 is the same law without τ_ff).

use serde::{Deserialize, Serialize};

/// Which controller a run uses (the labels of Table I): the database's type, so runs are stored as run.
pub use database::store::Controller;

/// Gains of the three controllers. Defaults: C_high K = 1000 N·m/rad per joint (a common LWR setting,
/// KRL's default axis stiffness), C_low = C_high / 20 as in the paper, normalised damping 0.7 (FRI's usual).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Gains {
    /// C_high stiffness per joint [N·m/rad]; one value is used for every joint.
    pub high_stiffness: Vec<f64>,
    /// C_low = C_high / `low_ratio`.
    pub low_ratio: f64,
    /// Normalised damping ζ for every controller.
    pub damping: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self { high_stiffness: vec![1000.0], low_ratio: 20.0, damping: 0.7 }
    }
}

/// Why a gain setting is unusable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GainsError {
    #[error("high_stiffness has {0} entries; give one (for every joint) or one per joint ({1})")]
    Length(usize, usize),
    #[error("{what} = {value} must be a finite number {expected}")]
    Value { what: &'static str, value: f64, expected: &'static str },
}

impl Gains {
    /// Check the gains for a `dof`-joint robot.
    pub fn validate(&self, dof: usize) -> Result<(), GainsError> {
        let n = self.high_stiffness.len();
        if n != 1 && n != dof {
            return Err(GainsError::Length(n, dof));
        }
        for &k in &self.high_stiffness {
            if !(k.is_finite() && k > 0.0) {
                return Err(GainsError::Value { what: "high_stiffness", value: k, expected: "> 0 N·m/rad" });
            }
        }
        if !(self.low_ratio.is_finite() && self.low_ratio >= 1.0) {
            return Err(GainsError::Value { what: "low_ratio", value: self.low_ratio, expected: "≥ 1" });
        }
        if !(self.damping.is_finite() && (0.0..=1.0).contains(&self.damping)) {
            return Err(GainsError::Value { what: "damping", value: self.damping, expected: "in [0, 1]" });
        }
        Ok(())
    }

    /// Stiffness of joint `j` under `kind` [N·m/rad].
    pub fn stiffness(&self, kind: Controller, j: usize) -> f64 {
        let k = if self.high_stiffness.len() == 1 { self.high_stiffness[0] } else { self.high_stiffness[j] };
        match kind {
            Controller::High => k,
            Controller::Low | Controller::LowWithFeedForward => k / self.low_ratio,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_gain_is_twenty_times_softer_by_default() {
        let g = Gains::default();
        g.validate(7).unwrap();
        assert_eq!(g.stiffness(Controller::High, 3), 1000.0);
        assert_eq!(g.stiffness(Controller::Low, 3), 50.0);
        assert_eq!(g.stiffness(Controller::LowWithFeedForward, 6), 50.0);
        assert!(Controller::LowWithFeedForward.uses_feedforward() && !Controller::Low.uses_feedforward());
        for k in Controller::ALL {
            assert_eq!(Controller::parse(k.as_str()), Some(k));
            assert_eq!(serde_json::to_value(k).unwrap(), serde_json::json!(k.as_str()));
        }
    }

    #[test]
    fn bad_gains_are_refused_with_the_value() {
        let g = Gains { high_stiffness: vec![1.0; 3], ..Gains::default() };
        assert!(g.validate(7).unwrap_err().to_string().contains("3 entries"));
        let g = Gains { damping: 1.5, ..Gains::default() };
        assert!(g.validate(7).unwrap_err().to_string().contains("1.5"));
        let g = Gains { high_stiffness: vec![f64::NAN], ..Gains::default() };
        assert!(g.validate(7).is_err());
    }
}
