//! Calibration of the simulated LWR 4+ on the paper's Table I.
//!
//! Three of the plant's settings have no published value for the LWR 4+ (`docs/plant.md`): where the
//! impedance law's damping acts, the gain K_T of the joint torque loop (which divides the drive friction the
//! link feels by 1 + K_T) and the friction law. They are chosen here, and only here, on the **calibration
//! rows** of Table I: the per-joint means of C_high and C_low for Task1 and Task2 (28 figures). The C_low +
//! τ_ff rows and the synthesized rows are never read: they are what the model predicts.
//!
//! Each candidate plant runs the scenario's first two movements (the scripted paths at their nominal pace,
//! fitted as DMPs with the teach recorder's defaults) at κ = 1 under C_high and C_low, through the
//! executor's own run logic ([`executor::run::execute`]) against the plant in process
//! ([`robot::InProcessRobot`]). Its misfit is the root mean square of log10(ours / paper) over the 28
//! figures: a factor of 10 on every figure is a misfit of 1, whichever joint it is on.

pub mod robot;

use executor::reference::Reference;
use executor::run::execute;
use plant_sim::controller::DampingReference;
use plant_sim::friction::FrictionLaw;
use plant_sim::human::{HumanPath, ResolvedHuman, Scenario};
use plant_sim::model::PlantSettings;
use primitives::{Dmp, DmpConfig, Regression};
use protocol::msg::executor::{Controller, RunOptions, RunOutcome};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use robot::InProcessRobot;

/// The paper's Table I, as `reach paper`'s report carries it.
const PAPER_TABLE1: &str = include_str!("../../reach/data/paper_table1.csv");

/// The tasks and controllers whose rows calibrate.
pub const TASKS: [&str; 2] = ["Task1", "Task2"];
pub const CONTROLLERS: [Controller; 2] = [Controller::High, Controller::Low];

/// Why a calibration cannot run.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    #[error("scenario: {0}")]
    Scenario(String),
    #[error("the calibration needs the scenario's first two movements (Task1, Task2); it has {0}")]
    TooFewMovements(usize),
    #[error("fitting {movement}: {error}")]
    Fit { movement: String, error: String },
    #[error("the plant settings: {0}")]
    Plant(String),
    #[error("{movement} under {controller:?}: {error}")]
    Run { movement: String, controller: Controller, error: String },
    #[error("the paper's table has no {0} row")]
    Paper(String),
}

/// A value for each setting the calibration chooses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    pub damping_reference: DampingReference,
    pub friction_law: FrictionLaw,
    pub torque_loop_gain: f64,
}

impl Candidate {
    /// `base` with this candidate's settings.
    pub fn apply(&self, base: &PlantSettings) -> PlantSettings {
        let mut s = base.clone();
        s.damping_reference = self.damping_reference;
        s.model.friction_law = self.friction_law;
        s.model.torque_loop_gain = self.torque_loop_gain;
        s
    }

    /// Every combination of the given values.
    pub fn grid(references: &[DampingReference], laws: &[FrictionLaw], gains: &[f64]) -> Vec<Candidate> {
        let mut out = Vec::new();
        for &damping_reference in references {
            for &friction_law in laws {
                for &torque_loop_gain in gains {
                    out.push(Candidate { damping_reference, friction_law, torque_loop_gain });
                }
            }
        }
        out
    }
}

/// Per-joint means of the squared tracking error [1e-5 rad²], indexed [task][controller][joint].
pub type Means = Vec<Vec<Vec<f64>>>;

/// The paper's calibration rows, in the order of [`Means`].
pub fn paper_means() -> Result<Means, CalibrationError> {
    TASKS
        .iter()
        .map(|task| {
            CONTROLLERS
                .iter()
                .map(|c| {
                    let label = controller_label(*c);
                    PAPER_TABLE1
                        .lines()
                        .filter(|l| !l.starts_with('#'))
                        .map(|l| l.split(',').collect::<Vec<_>>())
                        .find(|f| {
                            f.len() > 5 && f[0] == *task && f[1] == label && f[2] == "1" && f[3] == "mean"
                        })
                        .map(|f| f[4..f.len() - 1].iter().filter_map(|x| x.parse().ok()).collect())
                        .ok_or_else(|| CalibrationError::Paper(format!("{task} {label} κ 1 mean")))
                })
                .collect()
        })
        .collect()
}

/// Table I's label of a controller.
pub fn controller_label(c: Controller) -> &'static str {
    match c {
        Controller::High => "C_high",
        Controller::Low => "C_low",
        Controller::LowWithFeedForward => "C_low+tau_ff",
    }
}

/// The desired movements of Task1 and Task2: the scenario's first two scripted paths at their nominal
/// pace (no pace variation, no via-point jitter), sampled at 1 ms and fitted as DMPs as the teach recorder
/// fits a demonstration.
pub fn movements(scenario: &Scenario) -> Result<Vec<(String, Dmp)>, CalibrationError> {
    if scenario.movements.len() < 2 {
        return Err(CalibrationError::TooFewMovements(scenario.movements.len()));
    }
    let dof = scenario.movements[0].dof();
    let mut human = ResolvedHuman::new(&scenario.human, dof).map_err(|e| CalibrationError::Scenario(e.0))?;
    human.speed_variation = 0.0;
    human.via_jitter = 0.0;
    human.rest_before = 0.0;
    human.rest_after = 0.0;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    scenario.movements[..2]
        .iter()
        .map(|m| {
            let path = HumanPath::new(m, &m.points[0], &human, &mut rng);
            let dt = 1e-3;
            let q = path.sample(dt);
            let times: Vec<f64> = (0..q.len()).map(|k| k as f64 * dt).collect();
            let (dmp, _) = Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default())
                .map_err(|e| CalibrationError::Fit { movement: m.name.clone(), error: e.to_string() })?;
            Ok((m.name.clone(), dmp))
        })
        .collect()
}

/// The calibration rows a plant with `settings` produces on `movements` (each run on a fresh plant, its
/// seed `settings.seed` + the run's index).
pub fn measure(settings: &PlantSettings, movements: &[(String, Dmp)]) -> Result<Means, CalibrationError> {
    let options = RunOptions { reset_to_start: true, ..RunOptions::default() };
    let mut index = 0;
    movements
        .iter()
        .map(|(name, dmp)| {
            CONTROLLERS
                .iter()
                .map(|&controller| {
                    let run_err =
                        |error: String| CalibrationError::Run { movement: name.clone(), controller, error };
                    let seeded =
                        PlantSettings { seed: settings.seed.wrapping_add(index), ..settings.clone() };
                    index += 1;
                    let mut robot =
                        InProcessRobot::new(seeded).map_err(|e| CalibrationError::Plant(e.to_string()))?;
                    let mut reference =
                        Reference::kinematic(dmp.clone(), 1.0).map_err(|e| run_err(e.to_string()))?;
                    let result = execute(&mut robot, &mut reference, controller, &options)
                        .map_err(|e| run_err(e.to_string()))?;
                    match result.outcome {
                        RunOutcome::Completed => Ok(result.tracking.mean),
                        other => Err(run_err(format!("{other:?}"))),
                    }
                })
                .collect()
        })
        .collect()
}

/// Root mean square of log10(ours / paper) over every figure.
pub fn misfit(ours: &Means, paper: &Means) -> f64 {
    let logs: Vec<f64> = ours
        .iter()
        .flatten()
        .flatten()
        .zip(paper.iter().flatten().flatten())
        .map(|(o, p)| (o.max(f64::MIN_POSITIVE) / p).log10())
        .collect();
    (logs.iter().map(|l| l * l).sum::<f64>() / logs.len() as f64).sqrt()
}

/// One candidate's outcome.
#[derive(Clone, Debug)]
pub struct Evaluation {
    pub candidate: Candidate,
    /// Empty when a run did not complete.
    pub means: Means,
    /// Infinite when a run did not complete.
    pub misfit: f64,
    /// Why a run did not complete (the arm left the executor's error bound, say): such a plant is
    /// ranked last, not an error of the calibration.
    pub failure: Option<String>,
}

/// Every candidate measured and scored, best (smallest misfit) first.
pub fn calibrate(
    base: &PlantSettings,
    candidates: &[Candidate],
    movements: &[(String, Dmp)],
) -> Result<Vec<Evaluation>, CalibrationError> {
    let paper = paper_means()?;
    let mut out = candidates
        .iter()
        .map(|c| match measure(&c.apply(base), movements) {
            Ok(means) => {
                Ok(Evaluation { candidate: *c, misfit: misfit(&means, &paper), means, failure: None })
            }
            Err(e @ CalibrationError::Run { .. }) => Ok(Evaluation {
                candidate: *c,
                means: Vec::new(),
                misfit: f64::INFINITY,
                failure: Some(e.to_string()),
            }),
            Err(e) => Err(e),
        })
        .collect::<Result<Vec<_>, CalibrationError>>()?;
    out.sort_by(|a, b| a.misfit.total_cmp(&b.misfit));
    Ok(out)
}
