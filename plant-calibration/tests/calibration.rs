//! The plant's defaults are the calibration's choice: run the default grid on the default scenario and
//! check that the best candidate is what `PlantSettings::default()` uses.

use plant_calibration::{calibrate, movements, paper_means, Candidate, CONTROLLERS, TASKS};
use plant_sim::controller::DampingReference;
use plant_sim::friction::FrictionLaw;
use plant_sim::human::Scenario;
use plant_sim::model::PlantSettings;

const GAINS: [f64; 12] = [0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 50.0, 100.0];

#[test]
fn the_defaults_are_the_best_candidate_on_the_calibration_rows() {
    let scenario =
        Scenario::parse(include_str!("../../scenarios/default.toml"), "the default scenario").unwrap();
    let moves = movements(&scenario).unwrap();
    let base = PlantSettings::default();
    let candidates = Candidate::grid(
        &[DampingReference::MeasuredVelocity, DampingReference::SetpointVelocity],
        &[FrictionLaw::Lugre, FrictionLaw::Smooth],
        &GAINS,
    );
    let ranked = calibrate(&base, &candidates, &moves).unwrap();
    assert_eq!(ranked.len(), candidates.len());
    let best = &ranked[0];
    assert!(best.failure.is_none() && best.misfit.is_finite());
    assert_eq!(best.candidate.damping_reference, base.damping_reference, "{:?}", best.candidate);
    assert_eq!(best.candidate.torque_loop_gain, base.model.torque_loop_gain, "{:?}", best.candidate);
    // The two friction laws are indistinguishable on these rows (the runs never stop mid-movement);
    // the default (LuGre, for its stiction and hysteresis) is within 1 % of the best.
    let default_law = ranked
        .iter()
        .find(|e| e.candidate == Candidate { friction_law: base.model.friction_law, ..best.candidate })
        .unwrap();
    assert!(default_law.misfit <= best.misfit * 1.01, "{} vs {}", default_law.misfit, best.misfit);
    // Every completed candidate measured all 28 calibration figures, positive and finite.
    let paper = paper_means().unwrap();
    for e in ranked.iter().filter(|e| e.failure.is_none()) {
        assert_eq!(e.means.len(), TASKS.len());
        for (t, row) in e.means.iter().enumerate() {
            assert_eq!(row.len(), CONTROLLERS.len());
            for (c, joints) in row.iter().enumerate() {
                assert_eq!(joints.len(), paper[t][c].len());
                assert!(joints.iter().all(|x| x.is_finite() && *x > 0.0), "{:?}", e.candidate);
            }
        }
    }
    // C_low errs more than C_high in every completed candidate: the gains reach the plant.
    for e in ranked.iter().filter(|e| e.failure.is_none()) {
        for row in &e.means {
            assert!(row[1].iter().sum::<f64>() > 10.0 * row[0].iter().sum::<f64>(), "{:?}", e.candidate);
        }
    }
}
