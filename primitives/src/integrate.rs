//! Numerical integration of the transformation system (eqs. 10-11; eqs. 3-4 for κ = 1).
//!
//! With `T = κ τ_dmp`, each DoF obeys the linear system
//!
//! ```text
//! ẏ = v / T,    v̇ = (α_z (β_z (g − y) − v) + f(x(t))) / T,
//! ```
//!
//! whose only non-linearity, the forcing term `f`, depends on the phase alone. The phase is never
//! integrated: it is the closed form `x(t) = exp(−α_x t / T)` ([`crate::phase`]), so the forcing term is a
//! known function of time and each step needs it at the start (cached from the previous step), and for
//! RK4 also at the midpoint and the end of the step.
//!
//! * [`Integrator::SemiImplicitEuler`]: `v ← v + dt·v̇(y, v, f(t))`, then `y ← y + dt·v_new / T`.
//!   First order (global error ∝ dt: 2.5e−4 rad on the 2 s, 7-DoF test reach at dt = 1 ms, measured by
//!   the test `euler_error_is_first_order`), one forcing evaluation per step; stable for
//!   `dt·√(α_z β_z)/T < 2`.
//! * [`Integrator::Rk4`]: classical fourth-order Runge–Kutta on `(y, v)` with `f` at `t`, `t + dt/2`
//!   (shared by stages 2 and 3) and `t + dt`. Global error ∝ dt⁴ (9e−12 rad on the same reach at 1 ms,
//!   1.5e−10 at 2 ms), two new forcing evaluations per step. The default of the runners.
//!
//! [`crate::Dmp::rollout`] additionally pairs RK4 steps over two samples so that the middle sample is the
//! midpoint (one forcing evaluation per sample, see there).
//!
//! The functions here work on slices (one entry per DoF) and never allocate; slices whose length is a
//! multiple of `LANES` (the runners pad their state with zeros) run entirely in fixed-size, vectorised chunks.

use serde::{Deserialize, Serialize};

/// Which scheme advances `(y, v)` over one step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Semi-implicit (symplectic) Euler: first order, one forcing evaluation per step.
    SemiImplicitEuler,
    /// Classical Runge–Kutta 4: fourth order, two forcing evaluations per step.
    #[default]
    Rk4,
}

/// DoF processed per fixed-size (vectorisable) chunk; callers pad their state to a multiple of this.
pub(crate) const LANES: usize = 8;

/// The constants of the transformation system for one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct System {
    pub alpha_z: f64,
    /// `α_z β_z`.
    stiffness: f64,
    /// `T = κ τ_dmp` (s).
    pub scaled_duration: f64,
    /// `1 / T`.
    inv_duration: f64,
}

impl System {
    /// The system for `T = κ τ_dmp`.
    pub fn new(alpha_z: f64, beta_z: f64, scaled_duration: f64) -> Self {
        Self { alpha_z, stiffness: alpha_z * beta_z, scaled_duration, inv_duration: 1.0 / scaled_duration }
    }

    /// Physical acceleration `ÿ = v̇ / T` at one DoF's state (what [`System::outputs`] computes per lane).
    #[inline(always)]
    pub fn acceleration(&self, y: f64, v: f64, g: f64, f: f64) -> f64 {
        self.v_dot(y, v, g, f) * self.inv_duration
    }

    /// `1 / T`.
    #[inline(always)]
    pub fn inv_duration(&self) -> f64 {
        self.inv_duration
    }

    /// `T v̇ = α_z (β_z (g − y) − v) + f` (eq. 10), returned as `v̇`.
    #[inline(always)]
    fn v_dot(&self, y: f64, v: f64, g: f64, f: f64) -> f64 {
        (self.stiffness * (g - y) - self.alpha_z * v + f) * self.inv_duration
    }

    /// One semi-implicit Euler step of length `dt` with forcing `f0` at the start of the step.
    #[inline]
    pub fn euler_step(&self, y: &mut [f64], v: &mut [f64], goal: &[f64], f0: &[f64], dt: f64) {
        let h = dt * self.inv_duration;
        let one = |y: &mut f64, v: &mut f64, g: f64, f: f64| {
            *v += dt * self.v_dot(*y, *v, g, f);
            *y += h * *v;
        };
        let n = y.len();
        let (v, goal, f0) = (&mut v[..n], &goal[..n], &f0[..n]);
        let split = n - n % LANES;
        let (y_l, y_r) = y.split_at_mut(split);
        let (v_l, v_r) = v.split_at_mut(split);
        let lanes = y_l
            .chunks_exact_mut(LANES)
            .zip(v_l.chunks_exact_mut(LANES))
            .zip(goal.chunks_exact(LANES).zip(f0.chunks_exact(LANES)));
        for ((y, v), (g, f)) in lanes {
            let (y, v): (&mut [f64; LANES], &mut [f64; LANES]) =
                (y.try_into().unwrap(), v.try_into().unwrap());
            let (g, f): (&[f64; LANES], &[f64; LANES]) = (g.try_into().unwrap(), f.try_into().unwrap());
            for l in 0..LANES {
                one(&mut y[l], &mut v[l], g[l], f[l]);
            }
        }
        for (((y, v), &g), &f) in y_r.iter_mut().zip(v_r).zip(&goal[split..]).zip(&f0[split..]) {
            one(y, v, g, f);
        }
    }

    /// One RK4 step of length `dt` with forcing `f0`, `fm`, `f1` at the start, middle and end.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn rk4_step(
        &self,
        y: &mut [f64],
        v: &mut [f64],
        goal: &[f64],
        f0: &[f64],
        fm: &[f64],
        f1: &[f64],
        dt: f64,
    ) {
        let inv_t = self.inv_duration;
        let half = 0.5 * dt;
        let sixth = dt / 6.0;
        let one = |y: &mut f64, v: &mut f64, g: f64, f0: f64, fm: f64, f1: f64| {
            let (y0, v0) = (*y, *v);
            let k1y = v0 * inv_t;
            let k1v = self.v_dot(y0, v0, g, f0);
            let (y2, v2) = (y0 + half * k1y, v0 + half * k1v);
            let k2y = v2 * inv_t;
            let k2v = self.v_dot(y2, v2, g, fm);
            let (y3, v3) = (y0 + half * k2y, v0 + half * k2v);
            let k3y = v3 * inv_t;
            let k3v = self.v_dot(y3, v3, g, fm);
            let (y4, v4) = (y0 + dt * k3y, v0 + dt * k3v);
            let k4y = v4 * inv_t;
            let k4v = self.v_dot(y4, v4, g, f1);
            *y = y0 + sixth * (k1y + 2.0 * (k2y + k3y) + k4y);
            *v = v0 + sixth * (k1v + 2.0 * (k2v + k3v) + k4v);
        };
        let n = y.len();
        let (v, goal, f0, fm, f1) = (&mut v[..n], &goal[..n], &f0[..n], &fm[..n], &f1[..n]);
        let split = n - n % LANES;
        for c in (0..split).step_by(LANES) {
            let r = c..c + LANES;
            let y: &mut [f64; LANES] = (&mut y[r.clone()]).try_into().unwrap();
            let v: &mut [f64; LANES] = (&mut v[r.clone()]).try_into().unwrap();
            let g: &[f64; LANES] = goal[r.clone()].try_into().unwrap();
            let (a, m, b): (&[f64; LANES], &[f64; LANES], &[f64; LANES]) = (
                f0[r.clone()].try_into().unwrap(),
                fm[r.clone()].try_into().unwrap(),
                f1[r].try_into().unwrap(),
            );
            for l in 0..LANES {
                one(&mut y[l], &mut v[l], g[l], a[l], m[l], b[l]);
            }
        }
        for j in split..n {
            one(&mut y[j], &mut v[j], goal[j], f0[j], fm[j], f1[j]);
        }
    }

    /// Physical velocity `ẏ = v / T` and acceleration `ÿ = v̇ / T` at the current state.
    #[inline]
    pub fn outputs(&self, y: &[f64], v: &[f64], goal: &[f64], f: &[f64], yd: &mut [f64], ydd: &mut [f64]) {
        let inv_t = self.inv_duration;
        let n = y.len();
        if n == LANES {
            // Up to 8 DoF (the common case, padded state): fixed-size arrays, no loop over chunks (≈ 60
            // instead of 120 instructions per call; it runs once or twice per rollout sample).
            let lanes = |s: &[f64]| -> [f64; LANES] { s[..LANES].try_into().expect("lanes") };
            let (yc, vc, g, fc) = (lanes(y), lanes(v), lanes(goal), lanes(f));
            let yd: &mut [f64; LANES] = (&mut yd[..LANES]).try_into().expect("lanes");
            let ydd: &mut [f64; LANES] = (&mut ydd[..LANES]).try_into().expect("lanes");
            for l in 0..LANES {
                yd[l] = vc[l] * inv_t;
                ydd[l] = self.v_dot(yc[l], vc[l], g[l], fc[l]) * inv_t;
            }
            return;
        }
        let (v, goal, f, yd, ydd) = (&v[..n], &goal[..n], &f[..n], &mut yd[..n], &mut ydd[..n]);
        let split = n - n % LANES;
        for c in (0..split).step_by(LANES) {
            let r = c..c + LANES;
            let (yc, vc): (&[f64; LANES], &[f64; LANES]) =
                (y[r.clone()].try_into().unwrap(), v[r.clone()].try_into().unwrap());
            let (g, fc): (&[f64; LANES], &[f64; LANES]) =
                (goal[r.clone()].try_into().unwrap(), f[r.clone()].try_into().unwrap());
            let yd: &mut [f64; LANES] = (&mut yd[r.clone()]).try_into().unwrap();
            let ydd: &mut [f64; LANES] = (&mut ydd[r]).try_into().unwrap();
            for l in 0..LANES {
                yd[l] = vc[l] * inv_t;
                ydd[l] = self.v_dot(yc[l], vc[l], g[l], fc[l]) * inv_t;
            }
        }
        for j in split..n {
            yd[j] = v[j] * inv_t;
            ydd[j] = self.v_dot(y[j], v[j], goal[j], f[j]) * inv_t;
        }
    }
}

/// One step of fixed length `dt` as the affine map it is: the transformation system is linear with constant
/// coefficients, so both schemes map `(y, v)` to
///
/// ```text
/// y' = a_yy y + a_yv v + b_y · (f0, fm, f1) + c_y g,    v' = a_vy y + a_vv v + b_v · (f0, fm, f1) + c_v g
/// ```
///
/// (`fm = f1 = 0` weights for Euler). The coefficients are the step itself applied to unit inputs, so the
/// map is the same step, evaluated with a different association of the same terms: results agree with
/// [`System::rk4_step`] / [`System::euler_step`] to a few ulp per step (test
/// `propagator_equals_the_step`), and the errors do not grow along a rollout (the map is a contraction,
/// critically damped). Why: the staged RK4 step is a chain of 8 dependent multiply-adds per DoF from one
/// state to the next, the map 2 (`a_yy y + a_yv v` plus terms that do not depend on the state), so
/// uniform-step rollouts are no longer bound by the latency of that chain, and it needs half the
/// arithmetic (10 instead of ~24 multiply-adds per DoF and step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Propagator {
    a: [f64; 4],
    /// Coefficients of `f0`, `fm`, `f1` for `y'`, then for `v'`.
    b: [f64; 6],
    /// Coefficients of the goal for `y'` and `v'`.
    c: [f64; 2],
}

impl Propagator {
    /// One step of one DoF: `(y, v) → (y', v')` with goal terms `(gy, gv)` and forcing `f0, fm, f1` (the
    /// same association of terms as [`Propagator::step`], hence the same results).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn step_one(&self, y: f64, v: f64, gy: f64, gv: f64, f0: f64, fm: f64, f1: f64) -> (f64, f64) {
        let [ayy, ayv, avy, avv] = self.a;
        let [by0, bym, by1, bv0, bvm, bv1] = self.b;
        (
            ayy * y + ayv * v + (gy + by0 * f0 + bym * fm + by1 * f1),
            avy * y + avv * v + (gv + bv0 * f0 + bvm * fm + bv1 * f1),
        )
    }

    /// The goal's terms `(c_y g, c_v g)` of one DoF.
    #[inline(always)]
    pub fn goal_term(&self, g: f64) -> (f64, f64) {
        (self.c[0] * g, self.c[1] * g)
    }

    /// The map of `system`'s RK4 step (Euler when `rk4` is false) of length `dt`.
    pub fn new(system: &System, dt: f64, rk4: bool) -> Self {
        let step = |y: f64, v: f64, g: f64, f0: f64, fm: f64, f1: f64| {
            let (mut y, mut v) = ([y], [v]);
            if rk4 {
                system.rk4_step(&mut y, &mut v, &[g], &[f0], &[fm], &[f1], dt);
            } else {
                system.euler_step(&mut y, &mut v, &[g], &[f0], dt);
            }
            (y[0], v[0])
        };
        let (yy, vy) = step(1.0, 0.0, 0.0, 0.0, 0.0, 0.0);
        let (yv, vv) = step(0.0, 1.0, 0.0, 0.0, 0.0, 0.0);
        let (yg, vg) = step(0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
        let (y0, v0) = step(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
        let (ym, vm) = step(0.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let (y1, v1) = step(0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        Self { a: [yy, yv, vy, vv], b: [y0, ym, y1, v0, vm, v1], c: [yg, vg] }
    }

    /// The state-independent part of the step for goal `g`: `(c_y g, c_v g)` per DoF, computed once per run.
    pub fn goal_terms(&self, goal: &[f64], gy: &mut [f64], gv: &mut [f64]) {
        for ((g, gy), gv) in goal.iter().zip(gy.iter_mut()).zip(gv.iter_mut()) {
            *gy = self.c[0] * g;
            *gv = self.c[1] * g;
        }
    }

    /// One step; all slices have the same length, a multiple of [`LANES`] (padded state).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn step(
        &self,
        y: &mut [f64],
        v: &mut [f64],
        gy: &[f64],
        gv: &[f64],
        f0: &[f64],
        fm: &[f64],
        f1: &[f64],
    ) {
        debug_assert!(y.len().is_multiple_of(LANES));
        if y.len() == LANES {
            // Up to 8 DoF (the common case): one chunk, no outer loop. (With an outer loop over chunks,
            // the compiler vectorises across chunks with shuffles and leaves a scalar loop for the single
            // chunk: 255 instructions per step instead of ~100.)
            let lanes = |s: &[f64]| -> [f64; LANES] { s.try_into().unwrap() };
            let (ny, nv) =
                self.lanes(&lanes(y), &lanes(v), &lanes(gy), &lanes(gv), &lanes(f0), &lanes(fm), &lanes(f1));
            y.copy_from_slice(&ny);
            v.copy_from_slice(&nv);
            return;
        }
        for c in 0..y.len() / LANES {
            let r = c * LANES..(c + 1) * LANES;
            let lanes = |s: &[f64]| -> [f64; LANES] { s[r.clone()].try_into().unwrap() };
            let (ny, nv) =
                self.lanes(&lanes(y), &lanes(v), &lanes(gy), &lanes(gv), &lanes(f0), &lanes(fm), &lanes(f1));
            y[r.clone()].copy_from_slice(&ny);
            v[r].copy_from_slice(&nv);
        }
    }

    /// The map on one chunk of lanes.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn lanes(
        &self,
        y: &[f64; LANES],
        v: &[f64; LANES],
        gy: &[f64; LANES],
        gv: &[f64; LANES],
        f0: &[f64; LANES],
        fm: &[f64; LANES],
        f1: &[f64; LANES],
    ) -> ([f64; LANES], [f64; LANES]) {
        let [ayy, ayv, avy, avv] = self.a;
        let [by0, bym, by1, bv0, bvm, bv1] = self.b;
        let ny = std::array::from_fn(|l| {
            ayy * y[l] + ayv * v[l] + (gy[l] + by0 * f0[l] + bym * fm[l] + by1 * f1[l])
        });
        let nv = std::array::from_fn(|l| {
            avy * y[l] + avv * v[l] + (gv[l] + bv0 * f0[l] + bvm * fm[l] + bv1 * f1[l])
        });
        (ny, nv)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Without forcing, the critically damped system (β_z = α_z/4) has the closed-form solution
    /// `y(t) = g + (y0 − g)(1 + ωt) e^{−ωt}` with `ω = α_z / (2T)`.
    fn exact(t: f64, y0: f64, g: f64, omega: f64) -> f64 {
        g + (y0 - g) * (1.0 + omega * t) * (-omega * t).exp()
    }

    #[test]
    fn both_schemes_converge_to_the_closed_form() {
        let sys = System::new(48.0, 12.0, 2.0);
        let omega = 48.0 / 4.0;
        let zero = [0.0];
        let run = |dt: f64, rk: bool| {
            let (mut y, mut v) = ([1.0], [0.0]);
            let n = (1.0 / dt).round() as usize;
            for _ in 0..n {
                if rk {
                    sys.rk4_step(&mut y, &mut v, &zero, &zero, &zero, &zero, dt);
                } else {
                    sys.euler_step(&mut y, &mut v, &zero, &zero, dt);
                }
            }
            (y[0] - exact(1.0, 1.0, 0.0, omega)).abs()
        };
        // Euler: first order, halving dt halves the error (ratio 2 ± 10 %).
        let (e1, e2) = (run(1e-3, false), run(5e-4, false));
        assert!((1.8..2.2).contains(&(e1 / e2)), "Euler ratio {}", e1 / e2);
        // RK4: fourth order, ratio 16 (± 15 % since the errors are near 1e-12 already).
        let (r1, r2) = (run(1e-2, true), run(5e-3, true));
        assert!((13.5..18.5).contains(&(r1 / r2)), "RK4 ratio {}", r1 / r2);
        assert!(r1 < 1e-7);
    }

    /// The affine map of a fixed step equals the staged step to rounding, for both schemes, with the
    /// defaults at 2 ms over 1000 steps (|y| ≤ 1, |v| ≤ 10, |f| ≤ 500): measured largest differences
    /// 1.0e−15 (RK4) / 2.2e−15 (Euler) in y and 1.1e−14 / 2.4e−14 in v; asserted 1e−14 / 1e−13.
    #[test]
    fn propagator_equals_the_step() {
        let sys = System::new(48.0, 12.0, 2.0);
        for rk4 in [true, false] {
            let p = Propagator::new(&sys, 2e-3, rk4);
            let mut state = ([0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES], [0.0f64; LANES]);
            let goal: [f64; LANES] = std::array::from_fn(|l| 0.3 - 0.1 * l as f64);
            let (mut gy, mut gv) = ([0.0; LANES], [0.0; LANES]);
            p.goal_terms(&goal, &mut gy, &mut gv);
            for l in 0..LANES {
                state.0[l] = 0.1 * l as f64 - 0.4;
                state.1[l] = 5.0 - l as f64;
                state.2[l] = state.0[l];
                state.3[l] = state.1[l];
            }
            let mut worst = (0.0f64, 0.0f64);
            for k in 0..1000 {
                let f = |t: f64| -> [f64; LANES] {
                    std::array::from_fn(|l| 500.0 * (3.0 * t + l as f64).sin() * (-t).exp())
                };
                let (t0, t1) = (k as f64 * 2e-3, (k + 1) as f64 * 2e-3);
                let (f0, fm, f1) = (f(t0), f(0.5 * (t0 + t1)), f(t1));
                let (y, v, ys, vs) = &mut state;
                p.step(y, v, &gy, &gv, &f0, &fm, &f1);
                if rk4 {
                    sys.rk4_step(ys, vs, &goal, &f0, &fm, &f1, 2e-3);
                } else {
                    sys.euler_step(ys, vs, &goal, &f0, 2e-3);
                }
                for l in 0..LANES {
                    worst.0 = worst.0.max((y[l] - ys[l]).abs());
                    worst.1 = worst.1.max((v[l] - vs[l]).abs());
                }
            }
            assert!(worst.0 < 1e-14 && worst.1 < 1e-13, "rk4 {rk4}: {worst:?}");
        }
    }
}
