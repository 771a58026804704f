//! From stored CMPs to the motion database's input (eqs. 15-16): each CMP's κ = 1 kinematic trajectory is
//! sampled every Δ seconds into state vectors [q1, q̇1, …, qd, q̇d], and each learned torque DMP is evaluated
//! at the same phases (at κ the phase x of sample i is reached at time κ·t_i), which is how torques are
//! associated with nodes ("associated by phase").

use primitives::{Cmp, Integrator};

use crate::error::{Error, Result};
use crate::{Demonstration, MotionLibrary, TorqueTrajectory};

/// RK4 step cap when sampling [s]: the same 1 ms the robot's control period uses.
const MAX_STEP: f64 = 1e-3;

/// The κ every CMP has learned (the torques the database can associate), sorted.
pub fn common_time_scales(cmps: &[(String, Cmp)]) -> Vec<f64> {
    let mut common: Option<Vec<f64>> = None;
    for (_, cmp) in cmps {
        let ks = cmp.kappas();
        common = Some(match common {
            None => ks,
            Some(c) => c
                .into_iter()
                .filter(|k| ks.iter().any(|x| (x - k).abs() <= primitives::KAPPA_TOLERANCE))
                .collect(),
        });
    }
    common.unwrap_or_default()
}

fn primitive_error(name: &str, e: primitives::PrimitivesError) -> Error {
    Error::InvalidValue {
        field: "cmp",
        value: name.to_string(),
        expected: format!("a CMP that rolls out: {e}"),
    }
}

/// Sample one CMP at interval `dt` into a motion-database demonstration with torques at `time_scales`.
pub fn sample_cmp(name: &str, cmp: &Cmp, dt: f64, time_scales: &[f64]) -> Result<Demonstration> {
    let kin = cmp.kinematic();
    let duration = kin.duration();
    let n = (duration / dt).floor() as usize + 1;
    let mut times: Vec<f64> = (0..n).map(|i| i as f64 * dt).collect();
    // End exactly at the demonstrated duration, so the last sample is the movement's final configuration.
    if duration - times[n - 1] > 1e-9 {
        times.push(duration);
    }
    let r =
        kin.rollout_at_times(1.0, &times, MAX_STEP, Integrator::Rk4).map_err(|e| primitive_error(name, e))?;
    let d = kin.dof();
    let mut states = Vec::with_capacity(times.len() * 2 * d);
    for i in 0..times.len() {
        for j in 0..d {
            states.push(r.positions[(i, j)]);
            states.push(r.velocities[(i, j)]);
        }
    }
    let mut torques = Vec::with_capacity(time_scales.len());
    for &kappa in time_scales {
        let dmp = cmp.torque(kappa).map_err(|e| primitive_error(name, e))?;
        let scaled: Vec<f64> = times.iter().map(|t| t * kappa).collect();
        let t = dmp
            .rollout_at_times(kappa, &scaled, MAX_STEP, Integrator::Rk4)
            .map_err(|e| primitive_error(name, e))?;
        let mut flat = Vec::with_capacity(times.len() * d);
        for i in 0..times.len() {
            for j in 0..d {
                flat.push(t.positions[(i, j)]);
            }
        }
        torques.push(TorqueTrajectory { time_scale: kappa, torques: flat });
    }
    Ok(Demonstration { name: name.to_string(), states, phases: r.phases, torques })
}

/// A CMP a library was built without, and why.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LeftOut {
    pub name: String,
    pub reason: String,
}

/// The motion library of the learned `cmps`, sampled every `dt` seconds, with torques at the κ all of
/// them learned; the κ, and the CMPs left out with the reason.
///
/// A CMP without any torque DMP (taught, not learned yet) is left out rather than emptying the κ list of
/// the whole library: the database associates torques with every node, so a movement without them cannot
/// be in it, and the others stay plannable. No learned CMP at all, or learned CMPs without a common κ,
/// is an error that says so.
pub fn library_from_cmps(cmps: &[(String, Cmp)], dt: f64) -> Result<(MotionLibrary, Vec<f64>, Vec<LeftOut>)> {
    if cmps.is_empty() {
        return Err(Error::EmptyLibrary);
    }
    let (learned, unlearned): (Vec<_>, Vec<_>) = cmps.iter().partition(|(_, c)| !c.kappas().is_empty());
    let left_out: Vec<LeftOut> = unlearned
        .iter()
        .map(|(name, _)| LeftOut { name: name.clone(), reason: "no torques learned yet".into() })
        .collect();
    if learned.is_empty() {
        let names = unlearned.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>().join(", ");
        return Err(Error::NothingLearned { names });
    }
    let learned: Vec<(String, Cmp)> = learned.into_iter().cloned().collect();
    let time_scales = common_time_scales(&learned);
    if time_scales.is_empty() {
        let learned = learned.iter().map(|(n, c)| format!("{n}: {:?}", c.kappas())).collect::<Vec<_>>();
        return Err(Error::NoCommonTimeScale { learned: learned.join("; ") });
    }
    let demos = learned
        .iter()
        .map(|(name, cmp)| sample_cmp(name, cmp, dt, &time_scales))
        .collect::<Result<Vec<_>>>()?;
    Ok((MotionLibrary::new(demos)?, time_scales, left_out))
}

#[cfg(test)]
mod tests {
    use super::*;
    use primitives::{DmpConfig, Regression};

    fn cmp(kappas: &[f64]) -> Cmp {
        let times: Vec<f64> = (0..60).map(|k| k as f64 * 0.02).collect();
        let q: Vec<Vec<f64>> = times.iter().map(|t| vec![t.sin(), 0.5 * t]).collect();
        let (mut c, _) = Cmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap();
        for &k in kappas {
            let slow: Vec<f64> = times.iter().map(|t| t * k).collect();
            let tau: Vec<Vec<f64>> = times.iter().map(|t| vec![1.0 + t, -t]).collect();
            c.fit_torque(k, &slow, &tau, &DmpConfig::default(), Regression::default()).unwrap();
        }
        c
    }

    #[test]
    fn a_cmp_without_torques_is_left_out_not_the_library_emptied() {
        let cmps = vec![
            ("a".to_string(), cmp(&[1.0, 2.0])),
            ("b".to_string(), cmp(&[1.0, 2.0, 3.0])),
            ("taught".to_string(), cmp(&[])),
        ];
        let (library, kappas, left_out) = library_from_cmps(&cmps, 0.01).unwrap();
        assert_eq!(kappas, vec![1.0, 2.0]);
        assert_eq!(library.names(), ["a", "b"]);
        assert_eq!(left_out, [LeftOut { name: "taught".into(), reason: "no torques learned yet".into() }]);
        let e = library_from_cmps(&cmps[2..], 0.01).unwrap_err();
        assert!(matches!(e, Error::NothingLearned { .. }) && e.to_string().contains("taught"), "{e}");
        let apart = vec![("a".to_string(), cmp(&[1.0])), ("b".to_string(), cmp(&[2.0]))];
        let e = library_from_cmps(&apart, 0.01).unwrap_err();
        assert!(e.to_string().contains("a: [1.0]") && e.to_string().contains("b: [2.0]"), "{e}");
    }
}
