//! The input of a motion-database build: demonstrations with their κ = 1 state trajectories and the
//! feed-forward torques learned at each κ, concatenated into the sample matrix X of eq. 15.

use crate::error::{Error, Result};

/// The feed-forward torque of one demonstration at one time scale κ, one row per state sample.
#[derive(Debug, Clone, PartialEq)]
pub struct TorqueTrajectory {
    /// Task time multiplier κ (eqs. 10-12): the movement lasts κ times as long as at κ = 1.
    pub time_scale: f64,
    /// N·m, row-major n × d: row i is the torque DMP at κ evaluated at the phase of state sample i.
    pub torques: Vec<f64>,
}

/// One demonstration as the motion database sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Demonstration {
    /// Unique name (the library's demonstration or CMP name).
    pub name: String,
    /// Row-major n × 2d state vectors of eq. 16, interleaved `[q1, q̇1, q2, q̇2, …, qd, q̇d]` (rad, rad/s),
    /// sampled from the kinematic trajectory at κ = 1 every Δ seconds (`BuildParameters::sampling_interval_s`).
    pub states: Vec<f64>,
    /// The phase x of each sample (eq. 7), n values. Used to associate torques; kept as a per-node mean.
    pub phases: Vec<f64>,
    /// The feed-forward torques at each learned κ, each n × d.
    pub torques: Vec<TorqueTrajectory>,
}

/// A validated set of demonstrations, stored contiguously: the sample matrix X of eq. 15 (n × 2d row-major),
/// the phases, and per κ the n × d torque matrix. Demonstration j owns rows `offsets[j]..offsets[j + 1]`.
#[derive(Debug, Clone)]
pub struct MotionLibrary {
    pub(crate) dof: usize,
    pub(crate) names: Vec<String>,
    pub(crate) seen: std::collections::HashSet<String>,
    pub(crate) offsets: Vec<usize>,
    pub(crate) states: Vec<f64>,
    pub(crate) phases: Vec<f64>,
    /// Sorted ascending.
    pub(crate) time_scales: Vec<f64>,
    /// `torques[k]` is the n × d matrix at `time_scales[k]`.
    pub(crate) torques: Vec<Vec<f64>>,
}

fn check_finite(demonstration: &str, what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(Error::NonFinite {
            demonstration: demonstration.to_owned(),
            what: what.to_owned(),
            index,
            value: values[index],
        }),
    }
}

impl MotionLibrary {
    /// Validates and concatenates demonstrations (consuming them, so that peak memory stays near one copy).
    ///
    /// The number of joints d is taken from the data: `states.len() = 2 d n` with n = `phases.len()`; all
    /// demonstrations must agree on d and on the set of κ (each κ once, finite and > 0).
    pub fn new(demonstrations: Vec<Demonstration>) -> Result<Self> {
        let first = demonstrations.first().ok_or(Error::EmptyLibrary)?;
        let n0 = first.phases.len();
        if n0 == 0 {
            return Err(Error::EmptyDemonstration { demonstration: first.name.clone() });
        }
        if first.states.len() % (2 * n0) != 0 || first.states.is_empty() {
            return Err(Error::DimensionMismatch {
                demonstration: first.name.clone(),
                what: "states".into(),
                expected: 2 * n0 * (first.states.len() / (2 * n0)).max(1),
                found: first.states.len(),
                rule: format!(
                    "a positive multiple of 2 × {n0}: n × 2d with n = {n0} phases and d ≥ 1 joints"
                ),
            });
        }
        let dof = first.states.len() / (2 * n0);
        let time_scales: Vec<f64> = first.torques.iter().map(|t| t.time_scale).collect();
        let mut library = MotionLibrary::with_layout(dof, &time_scales)?;
        let total: usize = demonstrations.iter().map(|d| d.phases.len()).sum();
        library.reserve(total);
        for demonstration in demonstrations {
            library.push(demonstration)?;
        }
        Ok(library)
    }

    /// An empty library for d = `dof` joints and the given time scales κ (any order; each once, finite,
    /// > 0), to be filled with [`MotionLibrary::push`] one demonstration at a time.
    pub fn with_layout(dof: usize, time_scales: &[f64]) -> Result<Self> {
        if dof == 0 {
            return Err(Error::InvalidParameter {
                name: "dof",
                value: "0".into(),
                expected: "at least 1 joint",
            });
        }
        let mut sorted = time_scales.to_vec();
        sorted.sort_by(f64::total_cmp);
        for &kappa in &sorted {
            if !(kappa.is_finite() && kappa > 0.0) {
                return Err(Error::InvalidTimeScale { demonstration: "(library layout)".into(), kappa });
            }
        }
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::TimeScaleSetMismatch {
                demonstration: "(library layout)".into(),
                expected: sorted.iter().copied().fold(Vec::new(), |mut v, k| {
                    if v.last() != Some(&k) {
                        v.push(k);
                    }
                    v
                }),
                found: sorted,
            });
        }
        Ok(MotionLibrary {
            dof,
            names: Vec::new(),
            seen: std::collections::HashSet::new(),
            offsets: vec![0],
            states: Vec::new(),
            phases: Vec::new(),
            torques: vec![Vec::new(); sorted.len()],
            time_scales: sorted,
        })
    }

    /// The state vectors with every velocity multiplied by `scale` (the clustering state of
    /// [`crate::BuildParameters::velocity_scale_s`]), n × 2d.
    pub(crate) fn clustering_states(&self, scale: f64) -> Vec<f64> {
        let mut states = self.states.clone();
        scale_velocities(&mut states, scale);
        states
    }

    /// Reserves room for `samples` more samples.
    pub fn reserve(&mut self, samples: usize) {
        self.states.reserve(samples * 2 * self.dof);
        self.phases.reserve(samples);
        for t in &mut self.torques {
            t.reserve(samples * self.dof);
        }
    }

    /// Validates one demonstration against the library's d and κ set and appends it.
    pub fn push(&mut self, demo: Demonstration) -> Result<()> {
        let name = demo.name;
        let n = demo.phases.len();
        if n == 0 {
            return Err(Error::EmptyDemonstration { demonstration: name });
        }
        let d = self.dof;
        if demo.states.len() != n * 2 * d {
            return Err(Error::DimensionMismatch {
                demonstration: name,
                what: "states".into(),
                expected: n * 2 * d,
                found: demo.states.len(),
                rule: format!("n × 2d with n = {n} phases and d = {d} joints, as in the first demonstration"),
            });
        }
        check_finite(&name, "states", &demo.states)?;
        check_finite(&name, "phases", &demo.phases)?;
        for t in &demo.torques {
            if !(t.time_scale.is_finite() && t.time_scale > 0.0) {
                return Err(Error::InvalidTimeScale { demonstration: name, kappa: t.time_scale });
            }
        }
        let mut found: Vec<f64> = demo.torques.iter().map(|t| t.time_scale).collect();
        found.sort_by(f64::total_cmp);
        if found != self.time_scales || found.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::TimeScaleSetMismatch {
                demonstration: name,
                expected: self.time_scales.clone(),
                found,
            });
        }
        for t in &demo.torques {
            if t.torques.len() != n * d {
                return Err(Error::DimensionMismatch {
                    demonstration: name,
                    what: format!("torques at κ = {}", t.time_scale),
                    expected: n * d,
                    found: t.torques.len(),
                    rule: format!("n × d with n = {n} samples and d = {d} joints"),
                });
            }
            check_finite(&name, &format!("torques at κ = {}", t.time_scale), &t.torques)?;
        }
        if !self.seen.insert(name.clone()) {
            return Err(Error::DuplicateDemonstration { name });
        }
        self.states.extend_from_slice(&demo.states);
        drop(demo.states);
        self.phases.extend_from_slice(&demo.phases);
        for t in demo.torques {
            let k = self.time_scales.iter().position(|&s| s == t.time_scale).expect("checked above");
            self.torques[k].extend_from_slice(&t.torques);
        }
        self.names.push(name);
        self.offsets.push(self.phases.len());
        Ok(())
    }

    /// Number of joints d.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Length of a state vector, 2d.
    pub fn state_dimension(&self) -> usize {
        2 * self.dof
    }

    /// Total number of samples n (columns of X in eq. 15).
    pub fn sample_count(&self) -> usize {
        self.phases.len()
    }

    /// Number of demonstrations.
    pub fn demonstration_count(&self) -> usize {
        self.names.len()
    }

    /// Demonstration names in input order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The learned time scales κ, ascending.
    pub fn time_scales(&self) -> &[f64] {
        &self.time_scales
    }

    /// Row range of demonstration `index` in X.
    pub fn rows(&self, index: usize) -> std::ops::Range<usize> {
        self.offsets[index]..self.offsets[index + 1]
    }

    /// The sample matrix X (eq. 15), n × 2d row-major.
    pub fn states(&self) -> &[f64] {
        &self.states
    }
}

/// Multiplies every velocity of interleaved `[q1, q̇1, …]` state vectors by `scale`.
pub(crate) fn scale_velocities(states: &mut [f64], scale: f64) {
    for v in states.iter_mut().skip(1).step_by(2) {
        *v *= scale;
    }
}
