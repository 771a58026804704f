//! The discrete multi-DoF dynamic movement primitive (eqs. 3-8 of the paper, with κ of eqs. 10-12).
//!
//! Per degree of freedom, with `T = κ τ_dmp` (κ = [`time_scale`](DmpRunner::time_scale), 1 for eqs. 3-7):
//!
//! ```text
//! T v̇ = α_z (β_z (g − y) − v) + f(x)          (eq. 3 / 10)
//! T ẏ = v                                     (eq. 4 / 11)
//! T ẋ = −α_x x,  x(0) = 1                     (eq. 7 / 12, shared by all DoF)
//! f(x) = x · Σ w_i ψ_i(x) / Σ ψ_i(x)          (eq. 5 with a phase factor, see below)
//! ψ_i(x) = exp(−h_i (x − c_i)²)               (eq. 6)
//! ```
//!
//! ## The forcing term: why `x · (Σ w ψ / Σ ψ)` and absolute weights
//!
//! Eq. 5 as printed has no phase factor. Then `f` stays at roughly `w_{N−1}` when the phase has decayed, and
//! `y` converges to `g + w_{N−1}/(α_z β_z)` instead of `g`. Multiplying by `x` fixes this: the normalised
//! activations sum to 1, so `|f(x)| ≤ x · max_i |w_i|`, which decays as `e^{−α_x t/T}`; the remaining
//! linear system is a stable second-order system (critically damped for `β_z = α_z/4`) driven by an
//! exponentially vanishing input, hence `y → g`, `ẏ → 0` from any state.
//!
//! The other common form, `f(x) · (g − y0)`, makes the weights relative to the amplitude. It is not used:
//! when `g ≈ y0` (a movement that returns to its start, or a joint that hardly moves) the learned weights
//! are divided by a tiny `g − y0` and blow up, and moving the goal slightly then scales or flips the whole
//! shape. Here the weights are in absolute units (those of `α_z β_z · y`), so `g = y0` needs no special
//! case and moving the goal by `δ` moves the trajectory by at most `|δ|` (the linear part is critically
//! damped and does not overshoot), never more.
//!
//! ## Learning targets (eq. 8)
//!
//! From the two equations above, the target for sample `k` is
//! `f_target = T² ÿ + α_z T ẏ − α_z β_z (g − y)`. The printed eq. 8 (and eq. 13) carries one factor `τ`
//! fewer on `ÿ` and `ẏ` and writes `α_y, β_y` for `α_z, β_z`; the form used here is the one consistent with
//! eqs. 3-4 (and eqs. 10-11), which a rollout then reproduces. Torque trajectories (eq. 13) are learned in
//! exactly the same way, with wall-clock time divided by κ ([`crate::Cmp::fit_torque`]).
//!
//! Times are taken relative to the first sample; `τ_dmp` is the demonstrated duration (last − first time
//! stamp), `y0` the first sample, `g` the last one, and the start velocity the differentiated one at `t = 0`
//! (or zero, see [`InitialVelocity`]).

use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

use crate::basis::Basis;
use crate::derivative::Stencils;
use crate::error::{positive, time_scale as check_time_scale, PrimitivesError, Result};
use crate::integrate::{Integrator, Propagator, System};
use crate::phase::Phase;
use crate::regression::{fit_weights, Design, Regression};
use crate::runner::DmpRunner;
use crate::samples::{to_columns, validate_times, Samples};

/// Serialization format version of [`Dmp`] and [`crate::Cmp`] written by this build.
pub const FORMAT_VERSION: u32 = 1;

/// Fewest samples a fit accepts (three-point derivatives need three).
pub const MIN_SAMPLES: usize = 3;

/// Largest RK4 step of the fit report's rollout and of the paired steps of [`Dmp::rollout`], as `ω h` with
/// `ω = √(α_z β_z) / (κ τ_dmp)` the natural frequency of the transformation system (h = 4.2 ms for a 2 s
/// movement with the defaults). At `ω h = 0.05` RK4's global error is ~1e−9 of the amplitude (measured:
/// 2.4e−9 rad at 4 ms on the 2 s test reach), far below any fit error.
pub const RK4_OMEGA_STEP: f64 = 0.05;

/// How the DMP's initial velocity is chosen when fitting.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialVelocity {
    /// The differentiated velocity at the first sample (reproduces movements that start in motion).
    #[default]
    FromData,
    /// Start at rest (robust when the first samples are noisy, e.g. measured torques).
    Zero,
}

/// Constants of a DMP and of its fit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DmpConfig {
    /// Number of basis functions `N` (≥ 1). Default 50.
    pub n_basis: usize,
    /// `α_z` of eq. 3. Default 48.
    pub alpha_z: f64,
    /// `β_z` of eq. 3. Default 12 (= α_z/4: critically damped).
    pub beta_z: f64,
    /// `α_x` of eq. 7. Default 2.
    pub alpha_x: f64,
    /// Width factor: `h_i = 1/(overlap · (c_i − c_{i+1}))²` ([`crate::basis`]). Default 1.
    pub basis_overlap: f64,
    /// Initial velocity of the fitted DMP. Default [`InitialVelocity::FromData`].
    pub initial_velocity: InitialVelocity,
}

impl Default for DmpConfig {
    fn default() -> Self {
        Self {
            n_basis: 50,
            alpha_z: 48.0,
            beta_z: 12.0,
            alpha_x: 2.0,
            basis_overlap: 1.0,
            initial_velocity: InitialVelocity::FromData,
        }
    }
}

impl DmpConfig {
    /// Checks every constant (`n_basis ≥ 1`, the others finite and > 0).
    pub fn validate(&self) -> Result<()> {
        if self.n_basis == 0 {
            return Err(PrimitivesError::ZeroBasis);
        }
        positive("alpha_z", self.alpha_z)?;
        positive("beta_z", self.beta_z)?;
        positive("alpha_x", self.alpha_x)?;
        positive("basis_overlap", self.basis_overlap)?;
        Ok(())
    }
}

/// How well a fitted DMP reproduces its data: an RK4 rollout at the data's time stamps vs the samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The estimator used.
    pub method: Regression,
    /// Number of samples fitted.
    pub n_samples: usize,
    /// Number of basis functions.
    pub n_basis: usize,
    /// Root-mean-square reproduction error per DoF (units of the data).
    pub rmse: Vec<f64>,
    /// Largest absolute reproduction error per DoF.
    pub max_error: Vec<f64>,
}

impl FitReport {
    /// Worst RMSE over all DoF.
    pub fn worst_rmse(&self) -> f64 {
        self.rmse.iter().copied().fold(0.0, f64::max)
    }

    /// Worst absolute error over all DoF and samples.
    pub fn worst_max_error(&self) -> f64 {
        self.max_error.iter().copied().fold(0.0, f64::max)
    }
}

/// A sampled trajectory of a DMP. Matrices have one row per sample and one column per DoF (the same layout
/// [`Dmp::fit`] accepts, so a rollout can be fitted again).
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Sample times (s, from the start of the movement, wall clock at the rollout's κ).
    pub times: Vec<f64>,
    /// Phase `x` at each sample.
    pub phases: Vec<f64>,
    /// `y` (units of the data).
    pub positions: DMatrix<f64>,
    /// `ẏ` (units per second).
    pub velocities: DMatrix<f64>,
    /// `ÿ` (units per second²).
    pub accelerations: DMatrix<f64>,
}

impl Rollout {
    /// Samples every `dt` from 0, at `phases`, from column-major `[positions, velocities, accelerations]`
    /// (`dof` columns of `phases.len()` samples each).
    fn uniform(dt: f64, phases: Vec<f64>, dof: usize, [y, yd, ydd]: [Vec<f64>; 3]) -> Self {
        let n = phases.len();
        Rollout {
            times: (0..n).map(|k| k as f64 * dt).collect(),
            phases,
            positions: DMatrix::from_vec(n, dof, y),
            velocities: DMatrix::from_vec(n, dof, yd),
            accelerations: DMatrix::from_vec(n, dof, ydd),
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// True when there are no samples.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Position of sample `k` as a vector.
    pub fn position(&self, k: usize) -> Vec<f64> {
        self.positions.row(k).iter().copied().collect()
    }
}

/// A fitted discrete DMP for any number of degrees of freedom.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "DmpData", into = "DmpData")]
pub struct Dmp {
    alpha_z: f64,
    beta_z: f64,
    phase: Phase,
    basis: Basis,
    duration: f64,
    dof: usize,
    start: Vec<f64>,
    start_velocity: Vec<f64>,
    goal: Vec<f64>,
    /// `weights[i * dof + j]`: basis `i`, DoF `j`.
    weights: Vec<f64>,
    /// The same weights, each row padded with zeros to `stride` (a multiple of [`LANES`]) so that the hot
    /// loop accumulates fixed-size, vectorisable chunks in registers.
    padded: Vec<f64>,
    stride: usize,
}

/// Width of the fixed-size accumulator of the forcing term (DoF are processed in chunks of this many).
use crate::integrate::LANES;

impl Dmp {
    /// Learns a DMP from positions sampled at `times` (strictly increasing, uniform or not).
    ///
    /// Velocities and accelerations come from three-point finite differences ([`crate::derivative`]);
    /// targets follow eq. 8 (see the module doc); weights are learned by `method`. Returns the DMP and a
    /// [`FitReport`] of its reproduction error.
    pub fn fit<S: Samples + ?Sized>(
        times: &[f64],
        samples: &S,
        config: &DmpConfig,
        method: Regression,
    ) -> Result<(Dmp, FitReport)> {
        Self::fit_scaled(times, samples, config, method, 1.0, None, "position")
    }

    /// Like [`Dmp::fit`] with known velocities and accelerations (no finite differences).
    pub fn fit_with_derivatives<S: Samples + ?Sized>(
        times: &[f64],
        positions: &S,
        velocities: &S,
        accelerations: &S,
        config: &DmpConfig,
        method: Regression,
    ) -> Result<(Dmp, FitReport)> {
        config.validate()?;
        validate_times(times, MIN_SAMPLES)?;
        let (dof, y) = to_columns(times, positions, "position", None)?;
        let (_, yd) = to_columns(times, velocities, "velocity", Some(dof))?;
        let (_, ydd) = to_columns(times, accelerations, "acceleration", Some(dof))?;
        let t0 = times[0];
        let rel: Vec<f64> = times.iter().map(|t| t - t0).collect();
        let duration = rel[rel.len() - 1];
        fit_columns(&rel, duration, dof, &y, &yd, &ydd, config, method)
    }

    /// Fit on time stamps divided by `time_divisor` (κ for torque data recorded at κ), optionally with a
    /// prescribed `τ_dmp` (so that a torque DMP shares the kinematic phase exactly).
    pub(crate) fn fit_scaled<S: Samples + ?Sized>(
        times: &[f64],
        samples: &S,
        config: &DmpConfig,
        method: Regression,
        time_divisor: f64,
        duration: Option<f64>,
        what: &'static str,
    ) -> Result<(Dmp, FitReport)> {
        config.validate()?;
        validate_times(times, MIN_SAMPLES)?;
        let (dof, y) = to_columns(times, samples, what, None)?;
        let n = times.len();
        let t0 = times[0];
        let rel: Vec<f64> = times.iter().map(|t| (t - t0) / time_divisor).collect();
        // Scaling may merge stamps that were distinct only in the last bits.
        validate_times(&rel, MIN_SAMPLES)?;
        let duration = duration.unwrap_or(rel[n - 1]);
        let (mut yd, mut ydd) = (Vec::with_capacity(dof * n), Vec::with_capacity(dof * n));
        let stencils = Stencils::new(&rel);
        for y in y.chunks_exact(n) {
            stencils.append(y, &mut yd, &mut ydd);
        }
        fit_columns(&rel, duration, dof, &y, &yd, &ydd, config, method)
    }

    /// Demonstrated duration `τ_dmp` (s at κ = 1).
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// Number of degrees of freedom.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// Start position `y0`.
    pub fn start(&self) -> &[f64] {
        &self.start
    }

    /// Start velocity `ẏ(0)` at κ = 1 (units/s); at κ the run starts with `ẏ(0)/κ`.
    pub fn start_velocity(&self) -> &[f64] {
        &self.start_velocity
    }

    /// Goal `g`.
    pub fn goal(&self) -> &[f64] {
        &self.goal
    }

    /// Moves the goal (the weights are absolute, so this shifts the end of the movement by the same amount
    /// without rescaling its shape).
    pub fn set_goal(&mut self, goal: &[f64]) -> Result<()> {
        check_vector("goal", goal, self.dof)?;
        self.goal.copy_from_slice(goal);
        Ok(())
    }

    /// `α_z` of eq. 3.
    pub fn alpha_z(&self) -> f64 {
        self.alpha_z
    }

    /// `β_z` of eq. 3.
    pub fn beta_z(&self) -> f64 {
        self.beta_z
    }

    /// The phase system (eq. 7).
    pub fn phase_system(&self) -> Phase {
        self.phase
    }

    /// The basis functions (eq. 6).
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// Number of basis functions.
    pub fn n_basis(&self) -> usize {
        self.basis.len()
    }

    /// Weights `w_i` of eq. 5 as an `n_basis × dof` matrix.
    pub fn weights(&self) -> DMatrix<f64> {
        DMatrix::from_row_slice(self.basis.len(), self.dof, &self.weights)
    }

    /// Sets `τ_dmp` to `duration` keeping the dynamical system: a DMP with duration `D` run at κ is the
    /// DMP with duration `duration` run at `κ D / duration` (eqs. 10-12 depend on `κ τ_dmp` only). The
    /// start velocity (units/s at κ = 1) is rescaled accordingly.
    pub(crate) fn rescale_duration(&mut self, duration: f64) {
        let ratio = self.duration / duration;
        for v in &mut self.start_velocity {
            *v *= ratio;
        }
        self.duration = duration;
    }

    /// Phase at `time` seconds when run at `time_scale` κ (eq. 12, closed form).
    pub fn phase_at(&self, time: f64, time_scale: f64) -> f64 {
        self.phase.at_time(time, self.duration, time_scale)
    }

    /// Time at which the phase reaches `phase` when run at `time_scale` κ.
    pub fn time_at_phase(&self, phase: f64, time_scale: f64) -> f64 {
        self.phase.time_at(phase, self.duration, time_scale)
    }

    /// The forcing term `f(x)` (eq. 5 with phase factor) for every DoF; allocates (for inspection).
    pub fn forcing_term(&self, phase: f64) -> Vec<f64> {
        let mut scratch = vec![0.0; self.basis.len()];
        let mut out = vec![0.0; self.dof];
        self.forcing_term_into(phase, &mut scratch, &mut out);
        out
    }

    /// Allocation-free forcing term: `scratch.len() ≥ n_basis()`, `out.len() == dof()`.
    #[inline]
    pub fn forcing_term_into(&self, phase: f64, scratch: &mut [f64], out: &mut [f64]) {
        self.forcing_term_near(phase, None, scratch, out);
    }

    /// [`Dmp::forcing_term_into`] with a search hint for the active basis functions; returns the new hint.
    #[inline]
    pub(crate) fn forcing_term_near(
        &self,
        phase: f64,
        hint: Option<usize>,
        scratch: &mut [f64],
        out: &mut [f64],
    ) -> usize {
        let band = self.basis.activate_near(phase, hint, scratch);
        self.combine(band.lo, &scratch[band.lo..=band.hi], phase / band.sum, out);
        band.peak
    }

    /// The weights as rows of `stride` values per basis function (zeros beyond `dof`), and `stride`.
    pub(crate) fn padded_weights(&self) -> (&[f64], usize) {
        (&self.padded, self.stride)
    }

    /// `out = scale · Σ_a activations[a] · w_{lo + a}` in fixed-size chunks of DoF (vectorisable).
    #[inline]
    pub(crate) fn combine(&self, lo: usize, activations: &[f64], scale: f64, out: &mut [f64]) {
        let stride = self.stride;
        let rows = &self.padded[lo * stride..(lo + activations.len()) * stride];
        if stride == LANES {
            // Up to LANES DoF (the common case): fixed-size accumulators, rows of known length. Two of
            // them, for even and odd functions: with one, each lane's sum was a chain of ≈ 9 dependent
            // additions per sample and the fit report's forcing sums waited on it (fifth pass).
            let row = |w: &[f64]| -> [f64; LANES] { w.try_into().expect("padded weight row") };
            let (mut even, mut odd) = ([0.0f64; LANES], [0.0f64; LANES]);
            let (pairs, rest) = (rows.chunks_exact(2 * LANES), activations.chunks_exact(2));
            let tail = rest.remainder();
            for (w, a) in pairs.zip(rest) {
                let (w0, w1) = (row(&w[..LANES]), row(&w[LANES..]));
                for l in 0..LANES {
                    even[l] += a[0] * w0[l];
                    odd[l] += a[1] * w1[l];
                }
            }
            if let [a] = tail {
                let w = row(&rows[rows.len() - LANES..]);
                for l in 0..LANES {
                    even[l] += a * w[l];
                }
            }
            for ((o, e), d) in out.iter_mut().zip(even).zip(odd) {
                *o = (e + d) * scale;
            }
            return;
        }
        for (c, out) in out.chunks_mut(LANES).enumerate() {
            let mut acc = [0.0f64; LANES];
            for (row, &a) in rows.chunks_exact(stride).zip(activations) {
                let w = &row[c * LANES..(c + 1) * LANES];
                for (acc, &w) in acc.iter_mut().zip(w) {
                    *acc += a * w;
                }
            }
            for (o, a) in out.iter_mut().zip(acc) {
                *o = a * scale;
            }
        }
    }

    /// Samples the movement every `dt` seconds from 0 to `κ τ_dmp` (the last sample at or just after it),
    /// integrated with RK4.
    ///
    /// When `2 dt` is within [`RK4_OMEGA_STEP`]` / ω` (dt ≤ 2 ms for a 2 s movement at κ = 1), each RK4
    /// step spans two samples and uses the sample in between as its midpoint, so the forcing term is
    /// evaluated once per sample (half the cost of RK4 steps of `dt`); position and velocity at the middle
    /// sample are the cubic Hermite interpolants of the step's ends (error `(2dt)⁴/384·|y⁽⁴⁾|`, ~1e−12 rad),
    /// the acceleration there follows from eq. 10. Otherwise RK4 steps of `dt`. Either way the result
    /// agrees with a fine-step rollout to ~1e−9 of the amplitude (test `rollouts_agree`).
    pub fn rollout(&self, time_scale: f64, dt: f64) -> Result<Rollout> {
        let end = check_time_scale(time_scale)? * self.duration;
        let omega = (self.alpha_z * self.beta_z).sqrt() / (time_scale * self.duration);
        if 2.0 * dt * omega <= RK4_OMEGA_STEP {
            let steps = step_count(dt, end)?;
            Ok(self.rollout_paired(time_scale, dt, steps))
        } else {
            self.rollout_with(time_scale, dt, end, Integrator::Rk4)
        }
    }

    /// RK4 over pairs of samples `k → k+2` with the forcing at `k+1` as midpoint (see [`Dmp::rollout`]).
    ///
    /// Computed in the layout of the result (column-major): the forcing term at every sample first
    /// ([`crate::forcing`], one basis function at a time); then the chains of paired steps of all DoF side
    /// by side ([`chain`]: every step has the same length `2 dt`, so each is the affine map of
    /// [`Propagator`]), writing y and v at the even samples into the DoF's columns; then, column by column,
    /// the outputs (the middle samples by cubic Hermite interpolation, velocities, accelerations of
    /// eq. 10). The DoF are independent (eq. 10 couples them only through the shared phase), so this is
    /// the arithmetic of stepping all DoF together, without staging rows and transposing them (fifth pass,
    /// docs/BENCHMARKS.md).
    fn rollout_paired(&self, time_scale: f64, dt: f64, steps: usize) -> Rollout {
        let (n, dof) = (steps + 1, self.dof);
        let t_scaled = time_scale * self.duration;
        let system = System::new(self.alpha_z, self.beta_z, t_scaled);
        let h = 2.0 * dt;
        let propagator = Propagator::new(&system, h, true);
        let phases = self.phase.at_grid(dt, 0.0, n, self.duration, time_scale);
        let forcing = crate::forcing::forcing_along(self, &phases);
        let (mut positions, mut velocities, mut accelerations) =
            (vec![0.0; n * dof], vec![0.0; n * dof], vec![0.0; n * dof]);
        let inv_t = system.inv_duration();
        // 1.5 / h and h / 8 once: a division per DoF and pair (≈ 4 % of the rollout's time on this machine,
        // third pass) became a multiplication (the results move by an ulp).
        let (slope, eighth) = (1.5 / h, h / 8.0);
        let pairs = steps / 2;
        // The chains of steps first, all DoF side by side ([`chain`]); v is kept at the even
        // samples of the velocity columns for the output pass below.
        // v = κ τ ẏ and ẏ(0) = start_velocity / κ, so v(0) = τ · start_velocity for every κ.
        let mut ends: Vec<(f64, f64)> =
            (0..dof).map(|j| (self.start[j], self.start_velocity[j] * self.duration)).collect();
        let f = &forcing;
        chain(&propagator, n, 2, &self.goal, &mut ends, &mut positions, &mut velocities, |j, s| {
            let c = j * n + 2 * s;
            (f[c], f[c + 1], f[c + 2])
        });
        // Then the outputs, DoF by DoF and every pair independent of the others: at the middle sample
        // the cubic Hermite on [0, h] at h/2 with slopes ẏ = v / T and the acceleration from eq. 10 with
        // the interpolated state (v = T ẏ); at the even samples ẏ = v / T and eq. 10.
        for j in 0..dof {
            let column = j * n..(j + 1) * n;
            let (f, y_out, yd_out, ydd_out) = (
                &forcing[column.clone()],
                &mut positions[column.clone()],
                &mut velocities[column.clone()],
                &mut accelerations[column],
            );
            let g = self.goal[j];
            ydd_out[0] = system.acceleration(y_out[0], yd_out[0], g, f[0]);
            yd_out[0] *= inv_t;
            for p in 0..pairs {
                let k = 2 * p;
                let (y0, y1, v1) = (y_out[k], y_out[k + 2], yd_out[k + 2]);
                // yd_out[k] already holds ẏ (converted by the previous pair or above).
                let (m0, m1) = (yd_out[k], v1 * inv_t);
                let ym = 0.5 * (y0 + y1) + eighth * (m0 - m1);
                let ydm = slope * (y1 - y0) - 0.25 * (m0 + m1);
                y_out[k + 1] = ym;
                yd_out[k + 1] = ydm;
                ydd_out[k + 1] = system.acceleration(ym, ydm * t_scaled, g, f[k + 1]);
                yd_out[k + 2] = m1;
                ydd_out[k + 2] = system.acceleration(y1, v1, g, f[k + 2]);
            }
        }
        if steps % 2 == 1 {
            // The last sample by one RK4 step of dt, as a runner would take it.
            let k = steps - 1;
            let mut st = crate::runner::Transform::new(self, time_scale);
            for (j, &(y, v)) in ends.iter().enumerate() {
                (st.y[j], st.v[j], st.f_now[j]) = (y, v, forcing[j * n + k]);
            }
            let xm = self.phase.at_time((k as f64 + 0.5) * dt, self.duration, time_scale);
            st.advance(self, Integrator::Rk4, xm, phases[k + 1], dt);
            for j in 0..dof {
                positions[j * n + k + 1] = st.y[j];
                velocities[j * n + k + 1] = st.yd[j];
                accelerations[j * n + k + 1] = st.ydd[j];
            }
        }
        Rollout::uniform(dt, phases, dof, [positions, velocities, accelerations])
    }

    /// Steps of `dt` of `integrator` from 0 to `steps · dt` (the body of [`Dmp::rollout_with`]): what a
    /// [`DmpRunner`] stepped to `k · dt` computes, but with the phases (RK4 midpoints included) from
    /// vectorised passes over the grid, the forcing term along them ([`crate::forcing`]), and every step
    /// (all of length `dt`) applied as its affine map ([`Propagator`], a few ulp from the staged step),
    /// DoF side by side ([`chain`]). Fifth pass: 1000 Euler steps 153-164 → 89-95 µs (criterion, A/B,
    /// docs/BENCHMARKS.md).
    fn rollout_uniform(&self, time_scale: f64, dt: f64, steps: usize, integrator: Integrator) -> Rollout {
        let (n, dof) = (steps + 1, self.dof);
        let system = System::new(self.alpha_z, self.beta_z, time_scale * self.duration);
        let rk4 = integrator == Integrator::Rk4;
        let propagator = Propagator::new(&system, dt, rk4);
        let phases = self.phase.at_grid(dt, 0.0, n, self.duration, time_scale);
        let mids = if rk4 { self.phase.at_grid(dt, 0.5, steps, self.duration, time_scale) } else { vec![] };
        // The forcing term at every sample and midpoint first ([`crate::forcing`]: the same cutoff band
        // and exponential as the runner's evaluation), then the chains of steps ([`chain`]) and the
        // outputs column by column, as in [`Dmp::rollout`].
        let (forcing, mid_forcing) =
            (crate::forcing::forcing_along(self, &phases), crate::forcing::forcing_along(self, &mids));
        let (mut positions, mut velocities, mut accelerations) =
            (vec![0.0; n * dof], vec![0.0; n * dof], vec![0.0; n * dof]);
        // v = κ τ ẏ and ẏ(0) = start_velocity / κ, so v(0) = τ · start_velocity for every κ.
        let mut state: Vec<(f64, f64)> =
            (0..dof).map(|j| (self.start[j], self.start_velocity[j] * self.duration)).collect();
        let (f, fm) = (&forcing, &mid_forcing);
        chain(&propagator, n, 1, &self.goal, &mut state, &mut positions, &mut velocities, |j, s| {
            let c = j * n + s;
            // Euler's map has no midpoint or end terms (their coefficients are zero).
            (f[c], if rk4 { fm[j * steps + s] } else { 0.0 }, f[c + 1])
        });
        let inv_t = system.inv_duration();
        for j in 0..dof {
            let column = j * n..(j + 1) * n;
            let (f, y, v, ydd) = (
                &forcing[column.clone()],
                &positions[column.clone()],
                &mut velocities[column.clone()],
                &mut accelerations[column],
            );
            for (((ydd, v), &y), &f) in ydd.iter_mut().zip(v.iter_mut()).zip(y).zip(f) {
                *ydd = system.acceleration(y, *v, self.goal[j], f);
                *v *= inv_t;
            }
        }
        Rollout::uniform(dt, phases, dof, [positions, velocities, accelerations])
    }

    /// Samples every `dt` seconds from 0 to `end_time` (may exceed `κ τ_dmp`) with steps of `dt` of the
    /// chosen integrator.
    pub fn rollout_with(
        &self,
        time_scale: f64,
        dt: f64,
        end_time: f64,
        integrator: Integrator,
    ) -> Result<Rollout> {
        check_time_scale(time_scale)?;
        positive("dt", dt)?;
        if !(end_time.is_finite() && end_time >= 0.0) {
            return Err(PrimitivesError::InvalidParameter {
                name: "end_time",
                value: end_time,
                expected: "finite and >= 0",
            });
        }
        let steps = step_count(dt, end_time)?;
        Ok(self.rollout_uniform(time_scale, dt, steps, integrator))
    }

    /// Samples at the given `times` (strictly increasing, ≥ 0), integrating from `t = 0` with steps of at
    /// most `max_step`.
    pub fn rollout_at_times(
        &self,
        time_scale: f64,
        times: &[f64],
        max_step: f64,
        integrator: Integrator,
    ) -> Result<Rollout> {
        check_time_scale(time_scale)?;
        positive("max_step", max_step)?;
        validate_times(times, 1)?;
        if times[0] < 0.0 {
            return Err(PrimitivesError::InvalidParameter {
                name: "first sample time",
                value: times[0],
                expected: ">= 0 (times are measured from the start of the movement)",
            });
        }
        let mut runner = DmpRunner::with_integrator(self, time_scale, integrator)?;
        let mut out = RolloutWriter::new(times.len(), self.dof);
        for &t in times {
            advance(&mut runner, self, t, max_step);
            out.push(&runner);
        }
        Ok(out.finish())
    }
}

impl Dmp {
    /// Assembles a DMP from validated parts (builds the padded weight rows).
    #[allow(clippy::too_many_arguments)]
    fn assemble(
        alpha_z: f64,
        beta_z: f64,
        phase: Phase,
        basis: Basis,
        duration: f64,
        start: Vec<f64>,
        start_velocity: Vec<f64>,
        goal: Vec<f64>,
        weights: Vec<f64>,
    ) -> Self {
        let dof = start.len();
        let stride = crate::runner::padded_len(dof);
        let mut padded = vec![0.0; basis.len() * stride];
        for (row, w) in padded.chunks_exact_mut(stride).zip(weights.chunks_exact(dof)) {
            row[..dof].copy_from_slice(w);
        }
        Dmp {
            alpha_z,
            beta_z,
            phase,
            basis,
            duration,
            dof,
            start,
            start_velocity,
            goal,
            weights,
            padded,
            stride,
        }
    }
}

/// Steps of equal length for every DoF, side by side: from `state[j]` = (y, v) at sample 0, step `s`
/// goes from sample `s · span` to `(s + 1) · span` with the forcing `(f0, fm, f1) = inputs(j, s)` (start,
/// RK4 midpoint, end) as the affine map of [`Propagator`], writing y and v at every sample it reaches into
/// the DoF's columns (`positions[j * n + k]`, `velocities[j * n + k]`, and sample 0 too); the last (y, v)
/// stays in `state`.
///
/// Each DoF's chain is 3 dependent operations per step and nothing else, so interleaving the DoF hides
/// that latency (fifth pass, the paired rollout, fastest of 400: one DoF at a time with the outputs in
/// the same loop 96-98 µs, chain and outputs in separate loops 90-93 µs, the DoF's chains side by side
/// 86-89 µs).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn chain(
    propagator: &Propagator,
    n: usize,
    span: usize,
    goal: &[f64],
    state: &mut [(f64, f64)],
    positions: &mut [f64],
    velocities: &mut [f64],
    inputs: impl Fn(usize, usize) -> (f64, f64, f64),
) {
    let goal_terms: Vec<(f64, f64)> = goal.iter().map(|&g| propagator.goal_term(g)).collect();
    for (j, &(y, v)) in state.iter().enumerate() {
        (positions[j * n], velocities[j * n]) = (y, v);
    }
    for s in 0..n.saturating_sub(1) / span {
        let k = (s + 1) * span;
        for (j, (state, &(gy, gv))) in state.iter_mut().zip(&goal_terms).enumerate() {
            let (f0, fm, f1) = inputs(j, s);
            *state = propagator.step_one(state.0, state.1, gy, gv, f0, fm, f1);
            (positions[j * n + k], velocities[j * n + k]) = *state;
        }
    }
}

/// Number of `dt` steps to reach `end_time` (the last sample at or just after it; an `end_time` within
/// 1e−9 relative of a multiple of `dt` counts as that multiple).
fn step_count(dt: f64, end_time: f64) -> Result<usize> {
    let steps = end_time / dt;
    let steps =
        if (steps - steps.round()).abs() <= 1e-9 * steps.max(1.0) { steps.round() } else { steps.ceil() };
    if steps > 1e8 {
        return Err(PrimitivesError::InvalidParameter {
            name: "dt",
            value: dt,
            expected: "at most 1e8 steps up to end_time",
        });
    }
    Ok(steps as usize)
}

/// Integrates `runner` from its current time to `target` in equal steps of at most `max_step`.
pub(crate) fn advance(runner: &mut DmpRunner, dmp: &Dmp, target: f64, max_step: f64) {
    let start = runner.time();
    let span = target - start;
    if span <= 0.0 {
        return;
    }
    let n = (span / max_step).ceil().max(1.0) as usize;
    for s in 1..n {
        runner.step_to(dmp, start + span * s as f64 / n as f64);
    }
    runner.step_to(dmp, target);
}

/// Collects runner samples into a [`Rollout`] (for [`Dmp::rollout_at_times`]; the uniform rollouts write
/// their columns directly).
///
/// Samples arrive as the runners' zero-padded state (length = the weight stride, a multiple of [`LANES`])
/// and are staged as whole 8-lane chunks (one fixed-size copy per chunk instead of a `memcpy` call per
/// vector); `finish` transposes them into the column-major matrices, one sequential column at a time into
/// uninitialised storage (`Vec::extend` of an exact-size iterator: no zeroing pass, no capacity checks).
/// (Fourth pass, when every rollout went through it: this replaced `extend_from_slice` of unpadded rows
/// plus `DMatrix::from_fn`, ≈ 260 k → ≈ 150 k of 1.6 M instructions per 1000 samples.)
pub(crate) struct RolloutWriter {
    dof: usize,
    /// Chunks of `LANES` per sample (`stride / LANES`).
    chunks: usize,
    times: Vec<f64>,
    phases: Vec<f64>,
    positions: Vec<[f64; LANES]>,
    velocities: Vec<[f64; LANES]>,
    accelerations: Vec<[f64; LANES]>,
}

impl RolloutWriter {
    pub fn new(n: usize, dof: usize) -> Self {
        let chunks = crate::runner::padded_len(dof) / LANES;
        Self {
            dof,
            chunks,
            times: Vec::with_capacity(n),
            phases: Vec::with_capacity(n),
            positions: Vec::with_capacity(n * chunks),
            velocities: Vec::with_capacity(n * chunks),
            accelerations: Vec::with_capacity(n * chunks),
        }
    }

    #[inline]
    pub fn push(&mut self, runner: &DmpRunner) {
        let st = runner.state();
        self.push_raw(runner.time(), runner.phase(), &st.y, &st.yd, &st.ydd);
    }

    /// Appends one sample; `y`, `yd`, `ydd` are padded (length `chunks · LANES`, zeros beyond `dof`).
    #[inline]
    pub fn push_raw(&mut self, time: f64, phase: f64, y: &[f64], yd: &[f64], ydd: &[f64]) {
        self.times.push(time);
        self.phases.push(phase);
        let lanes = |c: &[f64]| -> [f64; LANES] { c.try_into().expect("lanes") };
        if self.chunks == 1 {
            // Up to 8 DoF: one fixed-size copy per vector.
            self.positions.push(lanes(&y[..LANES]));
            self.velocities.push(lanes(&yd[..LANES]));
            self.accelerations.push(lanes(&ydd[..LANES]));
            return;
        }
        let n = self.chunks * LANES;
        for (rows, v) in
            [(&mut self.positions, y), (&mut self.velocities, yd), (&mut self.accelerations, ydd)]
        {
            rows.extend(v[..n].chunks_exact(LANES).map(lanes));
        }
    }

    pub fn finish(self) -> Rollout {
        let (n, dof, chunks) = (self.times.len(), self.dof, self.chunks);
        let matrix = |rows: &[[f64; LANES]]| {
            let mut data = Vec::with_capacity(n * dof);
            for j in 0..dof {
                // Lane as a constant (`column::<L>`): with a runtime lane the bounds check stayed in the
                // copy loop (9 instead of 6 instructions per entry).
                const COLUMN: [ColumnFn; LANES] = [
                    column::<0>,
                    column::<1>,
                    column::<2>,
                    column::<3>,
                    column::<4>,
                    column::<5>,
                    column::<6>,
                    column::<7>,
                ];
                COLUMN[j % LANES](&rows[j / LANES..], chunks, &mut data);
            }
            DMatrix::from_vec(n, dof, data)
        };
        Rollout {
            positions: matrix(&self.positions),
            velocities: matrix(&self.velocities),
            accelerations: matrix(&self.accelerations),
            times: self.times,
            phases: self.phases,
        }
    }
}

/// Copies one DoF of staged samples into a column ([`column`] for one lane).
type ColumnFn = fn(&[[f64; LANES]], usize, &mut Vec<f64>);

/// Appends lane `L` of every `chunks`-th row (one DoF of a [`RolloutWriter`]'s staged samples) to `out`.
fn column<const L: usize>(rows: &[[f64; LANES]], chunks: usize, out: &mut Vec<f64>) {
    if chunks == 1 {
        out.extend(rows.iter().map(|r| r[L]));
    } else {
        out.extend(rows.iter().step_by(chunks).map(|r| r[L]));
    }
}

/// The fit proper, on validated columns (`y[j * n + k]`) and relative times.
#[allow(clippy::too_many_arguments)]
fn fit_columns(
    times: &[f64],
    duration: f64,
    dof: usize,
    y: &[f64],
    yd: &[f64],
    ydd: &[f64],
    config: &DmpConfig,
    method: Regression,
) -> Result<(Dmp, FitReport)> {
    let n = times.len();
    positive("duration", duration)?;
    let phase = Phase::new(config.alpha_x)?;
    let basis = Basis::new(config.n_basis, config.alpha_x, config.basis_overlap)?;
    let (az, bz, tau) = (config.alpha_z, config.beta_z, duration);

    let start: Vec<f64> = (0..dof).map(|j| y[j * n]).collect();
    let goal: Vec<f64> = (0..dof).map(|j| y[j * n + n - 1]).collect();
    let start_velocity: Vec<f64> = match config.initial_velocity {
        InitialVelocity::FromData => (0..dof).map(|j| yd[j * n]).collect(),
        InitialVelocity::Zero => vec![0.0; dof],
    };

    // Targets of eq. 8 in the form consistent with eqs. 3-4: f = τ² ÿ + α_z τ ẏ − α_z β_z (g − y).
    // (Collected column by column into uninitialised capacity: no zeroing pass over the 7 × 1000 entries.)
    let mut targets = Vec::with_capacity(dof * n);
    for (j, &g) in goal.iter().enumerate() {
        let r = j * n..(j + 1) * n;
        let (y, yd, ydd) = (&y[r.clone()], &yd[r.clone()], &ydd[r]);
        targets.extend(
            y.iter()
                .zip(yd)
                .zip(ydd)
                .map(|((y, yd), ydd)| tau * tau * ydd + az * tau * yd - az * bz * (g - y)),
        );
    }
    let phases = phase.at_times(times, tau, 1.0);
    let design = Design::new(&basis, &phases);
    let weights = fit_weights(&basis, &design, &targets, dof, method)?;
    let dmp = Dmp::assemble(az, bz, phase, basis, duration, start, start_velocity, goal, weights);

    let (rmse, max_error) = reproduction_error(&dmp, &design, times, y);
    let report = FitReport { method, n_samples: n, n_basis: dmp.basis.len(), rmse, max_error };
    Ok((dmp, report))
}

/// RMSE and max error per DoF of an RK4 rollout at the data's time stamps (steps of at most
/// `RK4_OMEGA_STEP / ω`) against the data `y[j * n + k]`.
///
/// Equivalent to `rollout_at_times(1.0, times, max_step, Rk4)`, but cheaper: the forcing term at the
/// samples comes from the design ([`Design::forcing`], no new exponentials), and on a uniform grid whose
/// double spacing is within `max_step` each RK4 step spans two samples, so the sample in between *is* the
/// RK4 midpoint and no basis function is evaluated at all; the position at that middle sample is the cubic
/// Hermite interpolant of the two ends (error `(2h)⁴/384 · |y⁽⁴⁾|`, ≈ 1e−12 rad at 2 × 2 ms for the test
/// reach). Elsewhere (non-uniform grids, the last odd interval) each interval is integrated in substeps
/// with the midpoints evaluated.
fn reproduction_error(dmp: &Dmp, design: &Design, times: &[f64], y: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let (n, dof, tau) = (times.len(), dmp.dof, dmp.duration);
    let max_step = RK4_OMEGA_STEP * tau / (dmp.alpha_z * dmp.beta_z).sqrt();
    let system = System::new(dmp.alpha_z, dmp.beta_z, tau);
    let forcing = design.forcing(&dmp.weights, dof);
    // Padded to the weight stride (zeros beyond `dof`), so the paired steps run in fixed 8-wide chunks.
    let stride = dmp.stride;
    let padded = |v: &[f64]| {
        let mut p = vec![0.0; stride];
        p[..dof].copy_from_slice(v);
        p
    };
    let mut pos = padded(&dmp.start);
    let mut vel = padded(&dmp.start_velocity.iter().map(|v| v * tau).collect::<Vec<_>>());
    let goal = padded(&dmp.goal);
    let (mut f0, mut fm, mut f1) = (vec![0.0; stride], vec![0.0; stride], vec![0.0; stride]);
    let (mut pos0, mut vel0, mut middle) = (vec![0.0; dof], vec![0.0; dof], vec![0.0; dof]);
    let mut scratch = vec![0.0; dmp.basis.len()];
    let mut hint = None;
    let mut sq = vec![0.0; dof];
    let mut max_error = vec![0.0f64; dof];
    let mut record = |k: usize, pos: &[f64]| {
        for j in 0..dof {
            let e = (pos[j] - y[j * n + k]).abs();
            sq[j] += e * e;
            max_error[j] = max_error[j].max(e);
        }
    };
    // The forcing term at sample k, gathered from the design's columns into padded lanes.
    let sample_forcing = |k: usize, out: &mut [f64]| {
        for (j, o) in out.iter_mut().take(dof).enumerate() {
            *o = forcing[j * n + k];
        }
    };
    record(0, &pos);
    sample_forcing(0, &mut f0);
    let h = times[1] - times[0];
    let uniform = 2.0 * h <= max_step && times.windows(2).all(|w| ((w[1] - w[0]) - h).abs() <= 1e-9 * h);
    let mut k = 0;
    if uniform {
        // Every paired step has the length 2h (to the 1e−9 the grid check allows): its affine map, whose
        // state chain is 2 multiply-adds deep instead of 8 (see `Propagator`).
        let propagator = Propagator::new(&system, 2.0 * h, true);
        let (mut gy, mut gv) = (vec![0.0; stride], vec![0.0; stride]);
        propagator.goal_terms(&goal, &mut gy, &mut gv);
        while k + 2 < n {
            sample_forcing(k + 1, &mut fm);
            sample_forcing(k + 2, &mut f1);
            pos0.copy_from_slice(&pos[..dof]);
            vel0.copy_from_slice(&vel[..dof]);
            let step = times[k + 2] - times[k];
            propagator.step(&mut pos, &mut vel, &gy, &gv, &f0, &fm, &f1);
            // H / (8 τ) once per pair instead of a division per DoF.
            let c = step / (8.0 * tau);
            for j in 0..dof {
                // Cubic Hermite at the middle: (p0 + p1)/2 + H (ṗ0 − ṗ1)/8, with ṗ = v / τ.
                middle[j] = 0.5 * (pos0[j] + pos[j]) + c * (vel0[j] - vel[j]);
            }
            record(k + 1, &middle);
            record(k + 2, &pos);
            std::mem::swap(&mut f0, &mut f1);
            k += 2;
        }
    }
    while k + 1 < n {
        let (ta, tb) = (times[k], times[k + 1]);
        let sub = ((tb - ta) / max_step).ceil().max(1.0) as usize;
        for s in 0..sub {
            let t0 = ta + (tb - ta) * s as f64 / sub as f64;
            let t1 = if s + 1 == sub { tb } else { ta + (tb - ta) * (s + 1) as f64 / sub as f64 };
            let xm = dmp.phase.at_time(0.5 * (t0 + t1), tau, 1.0);
            hint = Some(dmp.forcing_term_near(xm, hint, &mut scratch, &mut fm));
            if s + 1 == sub {
                sample_forcing(k + 1, &mut f1);
            } else {
                let x1 = dmp.phase.at_time(t1, tau, 1.0);
                hint = Some(dmp.forcing_term_near(x1, hint, &mut scratch, &mut f1));
            }
            system.rk4_step(&mut pos, &mut vel, &goal, &f0, &fm, &f1, t1 - t0);
            std::mem::swap(&mut f0, &mut f1);
        }
        record(k + 1, &pos);
        k += 1;
    }
    let rmse = sq.iter().map(|s| (s / n as f64).sqrt()).collect();
    (rmse, max_error)
}

/// Checks a per-DoF vector: right length, all finite.
pub(crate) fn check_vector(what: &'static str, v: &[f64], dof: usize) -> Result<()> {
    if v.len() != dof {
        return Err(PrimitivesError::DofMismatch { what: what.to_string(), expected: dof, got: v.len() });
    }
    if let Some((j, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(PrimitivesError::NonFinite { what, index: 0, dof: j, value });
    }
    Ok(())
}

/// The serialized form of a [`Dmp`] (JSON-friendly: weights per DoF).
#[derive(Debug, Clone, Serialize, Deserialize)]
struct DmpData {
    format_version: u32,
    alpha_z: f64,
    beta_z: f64,
    alpha_x: f64,
    duration: f64,
    start: Vec<f64>,
    start_velocity: Vec<f64>,
    goal: Vec<f64>,
    centres: Vec<f64>,
    widths: Vec<f64>,
    /// `weights[j][i]`: DoF `j`, basis function `i`.
    weights: Vec<Vec<f64>>,
}

impl From<Dmp> for DmpData {
    fn from(d: Dmp) -> Self {
        let nb = d.basis.len();
        let weights = (0..d.dof).map(|j| (0..nb).map(|i| d.weights[i * d.dof + j]).collect()).collect();
        DmpData {
            format_version: FORMAT_VERSION,
            alpha_z: d.alpha_z,
            beta_z: d.beta_z,
            alpha_x: d.phase.alpha_x,
            duration: d.duration,
            start: d.start,
            start_velocity: d.start_velocity,
            goal: d.goal,
            centres: d.basis.centres().to_vec(),
            widths: d.basis.widths().to_vec(),
            weights,
        }
    }
}

impl TryFrom<DmpData> for Dmp {
    type Error = PrimitivesError;

    fn try_from(d: DmpData) -> Result<Self> {
        if d.format_version > FORMAT_VERSION {
            return Err(PrimitivesError::UnsupportedFormatVersion {
                what: "DMP",
                found: d.format_version,
                supported: FORMAT_VERSION,
            });
        }
        let invalid = |reason: String| PrimitivesError::InvalidData { what: "DMP", reason };
        for (name, v) in
            [("alpha_z", d.alpha_z), ("beta_z", d.beta_z), ("alpha_x", d.alpha_x), ("duration", d.duration)]
        {
            positive(name, v).map_err(|e| invalid(e.to_string()))?;
        }
        let basis = Basis::from_parts(d.centres, d.widths)?;
        let dof = d.start.len();
        if dof == 0 {
            return Err(invalid("no degrees of freedom (empty start)".into()));
        }
        for (what, v) in [("start", &d.start), ("start_velocity", &d.start_velocity), ("goal", &d.goal)] {
            check_vector(what, v, dof).map_err(|e| invalid(e.to_string()))?;
        }
        if d.weights.len() != dof {
            return Err(invalid(format!("weights for {} DoF, start has {dof}", d.weights.len())));
        }
        let nb = basis.len();
        let mut weights = vec![0.0; nb * dof];
        for (j, wj) in d.weights.iter().enumerate() {
            if wj.len() != nb {
                return Err(invalid(format!(
                    "DoF {j} has {} weights, need one per basis function ({nb})",
                    wj.len()
                )));
            }
            for (i, &w) in wj.iter().enumerate() {
                if !w.is_finite() {
                    return Err(invalid(format!("weight {i} of DoF {j} is {w}; weights must be finite")));
                }
                weights[i * dof + j] = w;
            }
        }
        Ok(Dmp::assemble(
            d.alpha_z,
            d.beta_z,
            Phase { alpha_x: d.alpha_x },
            basis,
            d.duration,
            d.start,
            d.start_velocity,
            d.goal,
            weights,
        ))
    }
}

impl Dmp {
    /// JSON text of this DMP (with `format_version`).
    pub fn to_json(&self) -> Result<String> {
        Ok(serde_json::to_string(self)?)
    }

    /// Reads a DMP written by [`Dmp::to_json`]; a newer `format_version` is rejected with
    /// [`PrimitivesError::UnsupportedFormatVersion`] before any other field is interpreted.
    pub fn from_json(text: &str) -> Result<Self> {
        let value: serde_json::Value = serde_json::from_str(text)?;
        check_version(&value, "DMP")?;
        Ok(serde_json::from_value(value)?)
    }
}

/// Reads `format_version` from a JSON object and rejects versions newer than [`FORMAT_VERSION`].
pub(crate) fn check_version(value: &serde_json::Value, what: &'static str) -> Result<()> {
    match value.get("format_version").and_then(|v| v.as_u64()) {
        Some(v) if v > FORMAT_VERSION as u64 => Err(PrimitivesError::UnsupportedFormatVersion {
            what,
            found: u32::try_from(v).unwrap_or(u32::MAX),
            supported: FORMAT_VERSION,
        }),
        Some(_) => Ok(()),
        None => {
            Err(PrimitivesError::InvalidData { what, reason: "missing or non-integer format_version".into() })
        }
    }
}
