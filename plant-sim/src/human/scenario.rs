//! Scenarios: the movements the simulated human demonstrates, as TOML files (`scenarios/default.toml`),
//! and a generator of N-movement libraries whose movements share corridors (for the scale benchmarks).
//!
//! ```toml
//! name = "default"
//! [human]                      # optional: the demonstrator's grip and imprecision (defaults below)
//! via_jitter = 0.02
//! [[movement]]
//! name = "reach-a"
//! points = [[...start...], [...via...], [...goal...]]   # joint space [rad]
//! durations = [0.9, 0.6, 0.9]                          # s, one per segment
//! ```

use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use protocol::msg::human::HumanParams;
use protocol::msg::robot::JointLimits;

/// A scenario file: the human's parameters and the movements.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    #[serde(default)]
    pub human: HumanParams,
    #[serde(rename = "movement")]
    pub movements: Vec<Movement>,
}

/// One scripted movement: via points in joint space (the first is the start, the last the goal) and the
/// nominal duration of each segment between them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Movement {
    pub name: String,
    /// Via points [rad], one row per point, one entry per joint.
    pub points: Vec<Vec<f64>>,
    /// Nominal segment durations [s], `points.len() - 1` of them.
    pub durations: Vec<f64>,
}

impl Movement {
    pub fn dof(&self) -> usize {
        self.points.first().map_or(0, Vec::len)
    }
    pub fn duration(&self) -> f64 {
        self.durations.iter().sum()
    }
}

/// `HumanParams` (the simulated demonstrator's grip and imprecision, `protocol::msg::human`) with every
/// per-joint vector resolved to one entry per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct ResolvedHuman {
    pub stiffness: Vec<f64>,
    pub damping: Vec<f64>,
    pub max_torque: Vec<f64>,
    pub tremor_torque: Vec<f64>,
    pub tremor_hz: [f64; 2],
    pub speed_variation: f64,
    pub via_jitter: f64,
    pub rest_before: f64,
    pub rest_after: f64,
}

/// The largest `via_jitter` a human may have [rad] (the default scenario's is 0.02).
pub const MAX_VIA_JITTER: f64 = 1.0;
/// The longest rest before or after a movement [s] (the default scenario's are 0.3 and 0.4).
pub const MAX_REST: f64 = 60.0;

/// Why a scenario or a path is unusable.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{0}")]
pub struct ScenarioError(pub String);

fn err<T>(msg: impl Into<String>) -> Result<T, ScenarioError> {
    Err(ScenarioError(msg.into()))
}

fn per_joint(name: &str, v: &[f64], dof: usize, min: f64) -> Result<Vec<f64>, ScenarioError> {
    let out = match v.len() {
        1 => vec![v[0]; dof],
        n if n == dof => v.to_vec(),
        n => return err(format!("human.{name} has {n} values; give one value or {dof} (one per joint)")),
    };
    if let Some(x) = out.iter().find(|x| !x.is_finite() || **x < min) {
        return err(format!("human.{name} has {x}; each value must be finite and at least {min}"));
    }
    Ok(out)
}

impl ResolvedHuman {
    /// `params` checked, with every per-joint vector resolved for a `dof`-joint arm.
    pub fn new(params: &HumanParams, dof: usize) -> Result<Self, ScenarioError> {
        let [lo, hi] = params.tremor_hz;
        if !(lo.is_finite() && hi.is_finite() && 0.0 < lo && lo <= hi) {
            return err(format!("human.tremor_hz is [{lo}, {hi}]; give 0 < low <= high, e.g. [8, 12]"));
        }
        if !(0.0..0.5).contains(&params.speed_variation) {
            return err(format!(
                "human.speed_variation is {}; it must be in [0, 0.5)",
                params.speed_variation
            ));
        }
        // The jitter is drawn uniformly from ±via_jitter, which needs a finite span (2·1e308 is not); a
        // human misses a via point by centimetres, not by a turn of the joint. A rest is part of the
        // guidance's length, which must end.
        for (name, v, max, unit) in [
            ("via_jitter", params.via_jitter, MAX_VIA_JITTER, "rad"),
            ("rest_before", params.rest_before, MAX_REST, "s"),
            ("rest_after", params.rest_after, MAX_REST, "s"),
        ] {
            if !(0.0..=max).contains(&v) {
                return err(format!("human.{name} is {v}; it must be in [0, {max}] {unit}"));
            }
        }
        Ok(ResolvedHuman {
            stiffness: per_joint("stiffness", &params.stiffness, dof, 0.0)?,
            damping: per_joint("damping", &params.damping, dof, 0.0)?,
            max_torque: per_joint("max_torque", &params.max_torque, dof, 0.0)?,
            tremor_torque: per_joint("tremor_torque", &params.tremor_torque, dof, 0.0)?,
            tremor_hz: params.tremor_hz,
            speed_variation: params.speed_variation,
            via_jitter: params.via_jitter,
            rest_before: params.rest_before,
            rest_after: params.rest_after,
        })
    }
}

/// Check one movement's shape (and, given limits, that every via point is inside them with `margin`).
pub fn check_movement(
    m: &Movement,
    limits: Option<&[JointLimits]>,
    margin: f64,
) -> Result<(), ScenarioError> {
    let name = &m.name;
    if m.points.len() < 2 {
        return err(format!(
            "movement {name:?} has {} point(s); it needs a start and a goal",
            m.points.len()
        ));
    }
    let dof = m.dof();
    if dof == 0 {
        return err(format!("movement {name:?}: its points are empty"));
    }
    if m.durations.len() != m.points.len() - 1 {
        return err(format!(
            "movement {name:?} has {} points and {} durations; give one duration per segment ({})",
            m.points.len(),
            m.durations.len(),
            m.points.len() - 1
        ));
    }
    if let Some(d) = m.durations.iter().find(|d| !(d.is_finite() && **d > 0.0)) {
        return err(format!("movement {name:?} has a segment duration {d}; durations must be > 0 s"));
    }
    for (i, p) in m.points.iter().enumerate() {
        if p.len() != dof {
            return err(format!("movement {name:?}: point {i} has {} joints, point 0 has {dof}", p.len()));
        }
        if let Some(x) = p.iter().find(|x| !x.is_finite()) {
            return err(format!("movement {name:?}: point {i} has {x}"));
        }
        if let Some(limits) = limits {
            if limits.len() != dof {
                return err(format!("movement {name:?} has {dof} joints, the robot {}", limits.len()));
            }
            for (j, (x, l)) in p.iter().zip(limits).enumerate() {
                if *x < l.lower + margin || *x > l.upper - margin {
                    return err(format!(
                        "movement {name:?}: point {i} joint {j} is {x} rad, outside [{}, {}] (limits with a {margin} rad margin)",
                        l.lower + margin,
                        l.upper - margin
                    ));
                }
            }
        }
    }
    Ok(())
}

impl Scenario {
    pub fn parse(text: &str, origin: &str) -> Result<Self, ScenarioError> {
        let s: Scenario = toml::from_str(text).map_err(|e| ScenarioError(format!("{origin}: {e}")))?;
        if s.movements.is_empty() {
            return err(format!("{origin}: no [[movement]]; a scenario needs at least one"));
        }
        let dof = s.movements[0].dof();
        for (i, m) in s.movements.iter().enumerate() {
            check_movement(m, None, 0.0).map_err(|e| ScenarioError(format!("{origin}: {e}")))?;
            if m.dof() != dof {
                return err(format!(
                    "{origin}: movement {:?} has {} joints, the first {dof}",
                    m.name,
                    m.dof()
                ));
            }
            if s.movements[..i].iter().any(|o| o.name == m.name) {
                return err(format!("{origin}: two movements are named {:?}", m.name));
            }
        }
        ResolvedHuman::new(&s.human, dof).map_err(|e| ScenarioError(format!("{origin}: {e}")))?;
        Ok(s)
    }

    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ScenarioError(format!("cannot read scenario {}: {e}", path.display())))?;
        Self::parse(&text, &path.display().to_string())
    }

    pub fn movement(&self, name: &str) -> Result<&Movement, ScenarioError> {
        self.movements.iter().find(|m| m.name == name).ok_or_else(|| {
            let names: Vec<&str> = self.movements.iter().map(|m| m.name.as_str()).collect();
            ScenarioError(format!(
                "scenario {:?} has no movement {name:?} (it has {})",
                self.name,
                names.join(", ")
            ))
        })
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("scenarios serialise to TOML")
    }
}

/// The largest angle between a generated movement and its corridor [rad] (15°): two movements of one
/// corridor then cross at up to ~21°, where their velocities (0.5-0.8 rad/s) differ by ≤ 0.3 rad/s, 0.036
/// in the motion database's clustering state at its default velocity scale (0.125 s), below its split
/// threshold 0.05, so that they can share the crossing's node.
pub const MAX_CROSSING_ANGLE: f64 = 15.0 * std::f64::consts::PI / 180.0;
/// How far a generated movement's pace departs from the nominal one (each segment's duration × [0.85, 1.15]).
pub const PACE_VARIATION: f64 = 0.15;
/// Mean joint-space speed of a generated movement's first and last segments [rad/s]: a quintic segment
/// peaks at 1.875x its mean, 1.5 rad/s, inside the LWR 4+'s 1.7-2.3 rad/s joint speed limits.
const OUTER_SPEED: f64 = 0.8;

/// Generate a library of `movements` reaching movements for a robot with `limits`, as people teach them:
/// ⌈movements / 3⌉ corridors (a midpoint and a direction, placed at random in the middle of the workspace,
/// 0.3 rad long), movements 3k, 3k + 1 and 3k + 2 on corridor k. Each movement crosses its corridor at the midpoint at its own angle (up to
/// [`MAX_CROSSING_ANGLE`] off the corridor, toward a random perpendicular), so the movements of one corridor
/// intersect there and run near each other around it without sharing a via point; each starts and ends at
/// random on either side and has its own pace ([`PACE_VARIATION`]). The human's tremor, via-point jitter
/// and speed variation are added at each demonstration. Seeded: the same arguments give the same library.
pub fn generate(movements: usize, seed: u64, limits: &[JointLimits]) -> Result<Scenario, ScenarioError> {
    if movements == 0 {
        return err("--movements must be at least 1");
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dof = limits.len();
    // Keep every point within the middle 60 % of each joint's range.
    let span: Vec<(f64, f64)> = limits
        .iter()
        .map(|l| {
            let c = 0.5 * (l.lower + l.upper);
            let h = 0.3 * (l.upper - l.lower);
            (c - h, c + h)
        })
        .collect();
    let clamp = |j: usize, x: f64| x.clamp(span[j].0, span[j].1);
    let unit = |v: Vec<f64>| -> Vec<f64> {
        let norm = v.iter().map(|d| d * d).sum::<f64>().sqrt().max(1e-9);
        v.iter().map(|d| d / norm).collect()
    };
    let corridors: Vec<(Vec<f64>, Vec<f64>)> = (0..movements.div_ceil(3))
        .map(|_| {
            let mid: Vec<f64> =
                (0..dof).map(|j| rng.random_range(0.6 * span[j].0..0.6 * span[j].1)).collect();
            let dir = unit((0..dof).map(|_| rng.random_range(-1.0..1.0)).collect());
            (mid, dir)
        })
        .collect();
    let round = |v: Vec<f64>| v.into_iter().map(|x| (x * 1e4).round() / 1e4).collect::<Vec<_>>();
    let distance = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
    let ms = (0..movements)
        .map(|i| {
            // Three movements to a corridor, in order: the first two cross as the paper's Fig. 4 pair
            // (Task1 and Task2 of `reach paper`).
            let (mid, corridor) = &corridors[i / 3];
            // The movement's own direction: the corridor's turned by `angle` toward a random perpendicular.
            let r: Vec<f64> = (0..dof).map(|_| rng.random_range(-1.0..1.0)).collect();
            let along: f64 = r.iter().zip(corridor).map(|(a, b)| a * b).sum();
            let perpendicular = unit(r.iter().zip(corridor).map(|(a, b)| a - along * b).collect());
            let angle = rng.random_range(0.0..MAX_CROSSING_ANGLE);
            let dir: Vec<f64> =
                (0..dof).map(|j| angle.cos() * corridor[j] + angle.sin() * perpendicular[j]).collect();
            let entry: Vec<f64> = (0..dof).map(|j| clamp(j, mid[j] - 0.15 * dir[j])).collect();
            let exit: Vec<f64> = (0..dof).map(|j| clamp(j, mid[j] + 0.15 * dir[j])).collect();
            let reach = rng.random_range(0.4..0.8);
            let start: Vec<f64> = (0..dof)
                .map(|j| clamp(j, entry[j] - reach * dir[j] + rng.random_range(-0.25..0.25)))
                .collect();
            let goal: Vec<f64> = (0..dof)
                .map(|j| clamp(j, exit[j] + reach * dir[j] + rng.random_range(-0.25..0.25)))
                .collect();
            let pace = 1.0 + rng.random_range(-PACE_VARIATION..PACE_VARIATION);
            let outer = |a: &[f64], b: &[f64]| {
                (pace * (distance(a, b) / OUTER_SPEED).max(0.6) * 100.0).round() / 100.0
            };
            let durations =
                vec![outer(&start, &entry), (pace * 0.6 * 100.0).round() / 100.0, outer(&exit, &goal)];
            Movement {
                name: format!("reach-{i:03}"),
                points: vec![round(start), round(entry), round(exit), round(goal)],
                durations,
            }
        })
        .collect();
    Ok(Scenario {
        name: format!("generated-{movements}-seed-{seed}"),
        description: format!(
            "{movements} reaching movements crossing on {} corridors (plant-sim human generate --movements {movements} --seed {seed})",
            corridors.len()
        ),
        human: HumanParams::default(),
        movements: ms,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lwr_limits() -> Vec<JointLimits> {
        crate::plant::joint_limits(&robot_model::RobotModel::lwr4plus())
    }

    #[test]
    fn the_default_scenario_parses_and_stays_inside_the_limits() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/default.toml");
        let s = Scenario::load(&path).unwrap();
        assert_eq!(s.movements.len(), 6);
        for m in &s.movements {
            check_movement(m, Some(&lwr_limits()), 0.1).unwrap();
            assert!((2.0..=3.0).contains(&m.duration()), "{}: {} s", m.name, m.duration());
        }
        // Task1 and Task2 share their middle section (the paper's Fig. 4 pair). The others cross it or run
        // beside it without sharing a via point, but for the way back, which passes the same corridor
        // the other way: its via points are the pair's, in reverse order.
        let (a, b) = (&s.movements[0], &s.movements[1]);
        assert_eq!(a.points[1..3], b.points[1..3]);
        let backwards: Vec<Vec<f64>> = a.points[1..3].iter().rev().cloned().collect();
        for (i, m) in s.movements.iter().enumerate().skip(2) {
            for o in &s.movements[..i] {
                let shared = m.points.iter().any(|p| o.points.contains(p));
                assert!(!shared || m.points[1..3] == backwards[..], "{} and {}", m.name, o.name);
            }
        }
    }

    #[test]
    fn generated_libraries_round_trip_and_respect_limits() {
        let s = generate(10, 3, &lwr_limits()).unwrap();
        assert_eq!(s.movements.len(), 10);
        let back = Scenario::parse(&s.to_toml(), "generated").unwrap();
        assert_eq!(back.movements.len(), 10);
        for m in &back.movements {
            check_movement(m, Some(&lwr_limits()), 0.1).unwrap();
        }
        // Movements 0 and 1 (Task1 and Task2) cross their corridor's midpoint at different angles: no
        // shared via point, entry and exit on either side of the same midpoint, and an angle between them
        // of at most twice the largest crossing angle.
        let (a, b) = (&back.movements[0], &back.movements[1]);
        assert_ne!(a.points[1], b.points[1]);
        let mid = |m: &Movement| -> Vec<f64> {
            m.points[1].iter().zip(&m.points[2]).map(|(x, y)| 0.5 * (x + y)).collect()
        };
        let gap: f64 = mid(a).iter().zip(mid(b)).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt();
        assert!(gap < 5e-4, "midpoints {gap} rad apart");
        let dir =
            |m: &Movement| -> Vec<f64> { m.points[2].iter().zip(&m.points[1]).map(|(x, y)| x - y).collect() };
        let (da, db) = (dir(a), dir(b));
        let dot: f64 = da.iter().zip(&db).map(|(x, y)| x * y).sum();
        let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let angle = (dot / (norm(&da) * norm(&db))).clamp(-1.0, 1.0).acos();
        assert!(angle > 1e-3 && angle <= 2.0 * MAX_CROSSING_ANGLE + 1e-3, "crossing at {angle} rad");
        assert_eq!(generate(10, 3, &lwr_limits()).unwrap(), s, "seeded");
    }

    /// Found with the guide body's fuzz target: a `via_jitter` of 1e308 made the jitter's uniform range infinite,
    /// and drawing from it panicked the guidance.
    #[test]
    fn a_jitter_or_rest_out_of_range_is_refused_before_a_path_is_drawn() {
        let ok = HumanParams::default();
        ResolvedHuman::new(&ok, 7).unwrap();
        for (params, field) in [
            (HumanParams { via_jitter: 1e308, ..ok.clone() }, "via_jitter"),
            (HumanParams { via_jitter: f64::NAN, ..ok.clone() }, "via_jitter"),
            (HumanParams { rest_before: 1e300, ..ok.clone() }, "rest_before"),
            (HumanParams { rest_after: -1.0, ..ok.clone() }, "rest_after"),
        ] {
            let e = ResolvedHuman::new(&params, 7).unwrap_err();
            assert!(e.0.contains(field), "{e}");
        }
    }

    #[test]
    fn bad_scenarios_are_clear_errors() {
        let e = Scenario::parse("name = \"x\"\n", "x.toml").unwrap_err();
        assert!(e.0.contains("movement"), "{e}");
        let e = Scenario::parse(
            "name = \"x\"\n[[movement]]\nname = \"a\"\npoints = [[0.0, 0.0], [1.0, 1.0]]\ndurations = [1.0, 2.0]\n",
            "x.toml",
        )
        .unwrap_err();
        assert!(e.0.contains("one duration per segment"), "{e}");
        let e = Scenario::parse(
            "name = \"x\"\n[human]\nstiffness = [1.0, 2.0, 3.0]\n[[movement]]\nname = \"a\"\npoints = [[0.0, 0.0], [1.0, 1.0]]\ndurations = [1.0]\n",
            "x.toml",
        )
        .unwrap_err();
        assert!(e.0.contains("human.stiffness has 3 values"), "{e}");
    }
}
