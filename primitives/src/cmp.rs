//! Compliant movement primitives (section II-B of the paper): a kinematic DMP plus, for each learned time
//! multiplier κ, a torque DMP, all driven by one phase.
//!
//! **Shared phase.** Every torque DMP is stored with the kinematic `τ_dmp` and `α_x` and is run at time
//! scale κ, so at wall-clock time `t` both see `x = exp(−α_x t / (κ τ_dmp))` (eq. 12) — bit-identical.
//! [`Cmp::fit_torque`] learns a torque trajectory recorded at κ exactly like a position trajectory, with
//! time divided by κ (eq. 13 with the τ factors of eqs. 10-11), and with `τ_dmp` fixed to the kinematic one.
//!
//! **κ keys.** Torque DMPs live in a vector sorted by κ; two κ within a relative [`KAPPA_TOLERANCE`]
//! (1e−6) are the same key, so `0.1 + 0.2` finds the DMP stored under `0.3`. κ serializes as a plain
//! number (serde_json writes the shortest representation that reads back to the same f64).
//!
//! **Format.** JSON via serde, with `format_version` (= [`FORMAT_VERSION`]); newer versions are rejected
//! with [`PrimitivesError::UnsupportedFormatVersion`].

use serde::{Deserialize, Serialize};

use crate::dmp::{check_version, Dmp, DmpConfig, FORMAT_VERSION};
use crate::error::{time_scale as check_time_scale, PrimitivesError, Result};
use crate::fit::{FitReport, MIN_SAMPLES};
use crate::integrate::Integrator;
use crate::phase::Phase;
use crate::regression::Regression;
use crate::runner::{check_dt, Transform};
use crate::samples::Samples;

/// Relative tolerance under which two time multipliers κ are the same key.
pub const KAPPA_TOLERANCE: f64 = 1e-6;

/// Torque samples recorded at κ must span `κ τ_dmp` within this fraction (5 %: a recording may start or
/// stop a few control periods early or late, but not cover a different movement).
pub const TORQUE_SPAN_TOLERANCE: f64 = 0.05;

/// Relative tolerance on `τ_dmp` when inserting an already fitted torque DMP.
const DURATION_TOLERANCE: f64 = 1e-6;

fn same_kappa(a: f64, b: f64) -> bool {
    (a - b).abs() <= KAPPA_TOLERANCE * a.abs().max(b.abs())
}

/// A kinematic DMP with torque DMPs keyed by κ, sharing one phase.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CmpData", into = "CmpData")]
pub struct Cmp {
    kinematic: Dmp,
    /// Sorted by κ, no two within [`KAPPA_TOLERANCE`].
    torques: Vec<(f64, Dmp)>,
}

impl Cmp {
    /// A CMP with no torque DMPs yet.
    pub fn new(kinematic: Dmp) -> Self {
        Self { kinematic, torques: Vec::new() }
    }

    /// Fits the kinematic DMP ([`Dmp::fit`]) and wraps it.
    pub fn fit<S: Samples + ?Sized>(
        times: &[f64],
        positions: &S,
        config: &DmpConfig,
        method: Regression,
    ) -> Result<(Self, FitReport)> {
        let (dmp, report) = Dmp::fit(times, positions, config, method)?;
        Ok((Self::new(dmp), report))
    }

    /// The kinematic DMP.
    pub fn kinematic(&self) -> &Dmp {
        &self.kinematic
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.kinematic.dof()
    }

    /// Duration of the movement at κ: `κ τ_dmp` (s).
    pub fn duration(&self, kappa: f64) -> f64 {
        kappa * self.kinematic.duration()
    }

    /// The learned κ, ascending.
    pub fn kappas(&self) -> Vec<f64> {
        self.torques.iter().map(|(k, _)| *k).collect()
    }

    /// Torque DMPs with their κ, ascending.
    pub fn torques(&self) -> impl Iterator<Item = (f64, &Dmp)> {
        self.torques.iter().map(|(k, d)| (*k, d))
    }

    fn index(&self, kappa: f64) -> Option<usize> {
        self.torques.iter().position(|(k, _)| same_kappa(*k, kappa))
    }

    fn not_learned(&self, kappa: f64) -> PrimitivesError {
        PrimitivesError::KappaNotLearned { kappa, learned: self.kappas() }
    }

    /// The torque DMP for κ (within [`KAPPA_TOLERANCE`]); the error lists the learned κ.
    pub fn torque(&self, kappa: f64) -> Result<&Dmp> {
        self.index(kappa).map(|i| &self.torques[i].1).ok_or_else(|| self.not_learned(kappa))
    }

    /// Removes and returns the torque DMP for κ.
    pub fn remove_torque(&mut self, kappa: f64) -> Option<Dmp> {
        self.index(kappa).map(|i| self.torques.remove(i).1)
    }

    /// Stores a torque DMP for κ, replacing (and returning) one already stored under that κ.
    ///
    /// The DMP must have one DoF per joint and the kinematic `α_x`. Its duration may be either the
    /// kinematic `τ_dmp` (a DMP meant to run at time scale κ) or `κ τ_dmp` (a DMP fitted with
    /// [`Dmp::fit`] on wall-clock samples recorded at κ, meant to run at time scale 1); the latter is stored
    /// rescaled to `τ_dmp` (the two are the same dynamical system: eqs. 10-12 depend on `κ τ_dmp` only).
    pub fn insert_torque(&mut self, kappa: f64, mut dmp: Dmp) -> Result<Option<Dmp>> {
        check_time_scale(kappa)?;
        self.check_torque(kappa, &mut dmp)?;
        Ok(self.insert_unchecked(kappa, dmp))
    }

    fn insert_unchecked(&mut self, kappa: f64, dmp: Dmp) -> Option<Dmp> {
        if let Some(i) = self.index(kappa) {
            return Some(std::mem::replace(&mut self.torques[i].1, dmp));
        }
        let at = self.torques.partition_point(|(k, _)| *k < kappa);
        self.torques.insert(at, (kappa, dmp));
        None
    }

    fn check_torque(&self, kappa: f64, dmp: &mut Dmp) -> Result<()> {
        let mismatch = |reason: String| PrimitivesError::PhaseMismatch { kappa, reason };
        if dmp.dof() != self.dof() {
            return Err(PrimitivesError::DofMismatch {
                what: format!("torque DMP for kappa = {kappa} (one DoF per joint)"),
                expected: self.dof(),
                got: dmp.dof(),
            });
        }
        let ax = self.kinematic.phase_system().alpha_x;
        if dmp.phase_system().alpha_x != ax {
            return Err(mismatch(format!(
                "alpha_x = {} but the kinematic DMP has alpha_x = {ax}; fit it with the same alpha_x",
                dmp.phase_system().alpha_x
            )));
        }
        let tau = self.kinematic.duration();
        let close = |a: f64, b: f64| (a - b).abs() <= DURATION_TOLERANCE * b;
        if close(dmp.duration(), tau) {
            Ok(())
        } else if close(dmp.duration(), kappa * tau) {
            dmp.rescale_duration(tau);
            Ok(())
        } else {
            Err(mismatch(format!(
                "duration {} s is neither the kinematic tau_dmp = {tau} s nor kappa * tau_dmp = {} s",
                dmp.duration(),
                kappa * tau
            )))
        }
    }

    /// Learns the torque DMP for κ from torques sampled at wall-clock `times` of a run at κ (spanning
    /// `κ τ_dmp` within [`TORQUE_SPAN_TOLERANCE`]), eq. 13. `config.alpha_x` must equal the kinematic
    /// one; `τ_dmp` is taken from the kinematic DMP so the phase is shared exactly. Replaces any torque DMP
    /// already stored for κ. The report compares the torque DMP run at κ with the samples.
    pub fn fit_torque<S: Samples + ?Sized>(
        &mut self,
        kappa: f64,
        times: &[f64],
        torques: &S,
        config: &DmpConfig,
        method: Regression,
    ) -> Result<FitReport> {
        check_time_scale(kappa)?;
        config.validate()?;
        let ax = self.kinematic.phase_system().alpha_x;
        if config.alpha_x != ax {
            return Err(PrimitivesError::PhaseMismatch {
                kappa,
                reason: format!(
                    "config.alpha_x = {} but the kinematic DMP has alpha_x = {ax}",
                    config.alpha_x
                ),
            });
        }
        crate::samples::validate_times(times, MIN_SAMPLES)?;
        let expected = kappa * self.kinematic.duration();
        let span = times[times.len() - 1] - times[0];
        if (span - expected).abs() > TORQUE_SPAN_TOLERANCE * expected {
            return Err(PrimitivesError::DurationMismatch {
                kappa,
                span,
                expected,
                tolerance_percent: TORQUE_SPAN_TOLERANCE * 100.0,
            });
        }
        let (dmp, report) = Dmp::fit_scaled(
            times,
            torques,
            config,
            method,
            kappa,
            Some(self.kinematic.duration()),
            "torque",
        )?;
        if dmp.dof() != self.dof() {
            return Err(PrimitivesError::DofMismatch {
                what: format!("torque samples for kappa = {kappa} (one column per joint)"),
                expected: self.dof(),
                got: dmp.dof(),
            });
        }
        self.insert_unchecked(kappa, dmp);
        Ok(report)
    }

    /// JSON text of this CMP (with `format_version`).
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Reads a CMP written by [`Cmp::to_json`]; a newer `format_version` is rejected with
    /// [`PrimitivesError::UnsupportedFormatVersion`] before any other field is interpreted.
    pub fn from_json(text: &str) -> Result<Self> {
        let value: serde_json::Value = serde_json::from_str(text)?;
        check_version(&value, "CMP")?;
        Ok(serde_json::from_value(value)?)
    }
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct TorqueEntry {
    kappa: f64,
    dmp: Dmp,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
struct CmpData {
    format_version: u32,
    kinematic: Dmp,
    torques: Vec<TorqueEntry>,
}

impl From<Cmp> for CmpData {
    fn from(c: Cmp) -> Self {
        CmpData {
            format_version: FORMAT_VERSION,
            kinematic: c.kinematic,
            torques: c.torques.into_iter().map(|(kappa, dmp)| TorqueEntry { kappa, dmp }).collect(),
        }
    }
}

impl TryFrom<CmpData> for Cmp {
    type Error = PrimitivesError;

    fn try_from(d: CmpData) -> Result<Self> {
        if d.format_version > FORMAT_VERSION {
            return Err(PrimitivesError::UnsupportedFormatVersion {
                what: "CMP",
                found: d.format_version,
                supported: FORMAT_VERSION,
            });
        }
        let mut cmp = Cmp::new(d.kinematic);
        for TorqueEntry { kappa, mut dmp } in d.torques {
            check_time_scale(kappa)?;
            cmp.check_torque(kappa, &mut dmp)?;
            if cmp.index(kappa).is_some() {
                return Err(PrimitivesError::InvalidData {
                    what: "CMP",
                    reason: format!("two torque DMPs for kappa = {kappa}; keep one per kappa"),
                });
            }
            cmp.insert_unchecked(kappa, dmp);
        }
        Ok(cmp)
    }
}

/// Steps a CMP at one κ in real time: the kinematic DMP and the torque DMP for κ advance in lockstep on one
/// phase. Allocation-free after [`CmpRunner::new`]; exposes the desired `q`, `q̇` and `τ_ff` of eq. 14.
#[derive(Debug, Clone)]
pub struct CmpRunner {
    kappa: f64,
    integrator: Integrator,
    phase_system: Phase,
    duration: f64,
    time: f64,
    phase: f64,
    kinematic: Transform,
    torque: Transform,
}

impl CmpRunner {
    /// A runner at the start of `cmp` at κ (which must have a torque DMP), with RK4.
    pub fn new(cmp: &Cmp, kappa: f64) -> Result<Self> {
        Self::with_integrator(cmp, kappa, Integrator::Rk4)
    }

    /// A runner with an explicit integrator.
    pub fn with_integrator(cmp: &Cmp, kappa: f64, integrator: Integrator) -> Result<Self> {
        check_time_scale(kappa)?;
        let torque = cmp.torque(kappa)?;
        Ok(Self {
            kappa,
            integrator,
            phase_system: cmp.kinematic.phase_system(),
            duration: cmp.kinematic.duration(),
            time: 0.0,
            phase: 1.0,
            kinematic: Transform::new(&cmp.kinematic, kappa),
            torque: Transform::new(torque, kappa),
        })
    }

    /// Advances both DMPs by `dt ≥ 0` seconds on the shared phase. `cmp` must be the CMP the runner was
    /// created from. Allocation-free (except when returning an error).
    #[inline]
    pub fn step(&mut self, cmp: &Cmp, dt: f64) -> Result<()> {
        check_dt(dt)?;
        let torque = cmp.torque(self.kappa)?;
        self.kinematic.check(&cmp.kinematic, "kinematic DMP")?;
        self.torque.check(torque, "torque DMP")?;
        if dt == 0.0 {
            return Ok(());
        }
        let t_new = self.time + dt;
        let x_mid = match self.integrator {
            Integrator::Rk4 => self.phase_system.at_time(self.time + 0.5 * dt, self.duration, self.kappa),
            Integrator::SemiImplicitEuler => 0.0,
        };
        let x_next = self.phase_system.at_time(t_new, self.duration, self.kappa);
        // Past the end of the movement the feed-forward torque keeps its value at the end: the arm rests at
        // the goal, and the torque that held it there closed the run it was learned from. The torque DMP's
        // forcing term beyond its data is an extrapolation (measured on the stages' fixture: 24-48 N·m off
        // by 1.5 κ τ_dmp, the run's last torque not being at rest).
        let torque_runs = !self.is_finished();
        self.kinematic.advance(&cmp.kinematic, self.integrator, x_mid, x_next, dt);
        if torque_runs {
            self.torque.advance(torque, self.integrator, x_mid, x_next, dt);
        }
        self.time = t_new;
        self.phase = x_next;
        Ok(())
    }

    /// Back to the start of the movement.
    pub fn reset(&mut self) {
        self.time = 0.0;
        self.phase = 1.0;
        self.kinematic.reset();
        self.torque.reset();
    }

    /// Desired joint positions `q_d`.
    pub fn position(&self) -> &[f64] {
        self.kinematic.position()
    }

    /// Desired joint velocities `q̇_d` (rad/s at κ).
    pub fn velocity(&self) -> &[f64] {
        self.kinematic.velocity()
    }

    /// Desired joint accelerations `q̈_d`.
    pub fn acceleration(&self) -> &[f64] {
        self.kinematic.acceleration()
    }

    /// Feed-forward torques `τ_ff` of eq. 14 for this κ (held at their value at the end once the movement
    /// is finished).
    pub fn feedforward_torque(&self) -> &[f64] {
        self.torque.position()
    }

    /// Shared phase `x`.
    pub fn phase(&self) -> f64 {
        self.phase
    }

    /// Seconds since the start.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// κ.
    pub fn time_scale(&self) -> f64 {
        self.kappa
    }

    /// `κ τ_dmp`.
    pub fn duration(&self) -> f64 {
        self.kappa * self.duration
    }

    /// True once `time() ≥ κ τ_dmp`.
    pub fn is_finished(&self) -> bool {
        self.time >= self.duration() * (1.0 - 1e-12)
    }
}
