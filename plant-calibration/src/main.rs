//! `plant-calibrate`: choose the simulated LWR 4+'s unpublished settings on Table I's calibration rows
//! and print the fit (`docs/plant.md`, "Calibration").

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use plant_calibration::{calibrate, controller_label, movements, paper_means, Candidate, CONTROLLERS, TASKS};
use plant_sim::controller::DampingReference;
use plant_sim::friction::FrictionLaw;
use plant_sim::human::Scenario;
use plant_sim::model::PlantSettings;

/// The teaching scenario `reach paper` embeds.
const DEFAULT_SCENARIO: &str = include_str!("../../scenarios/default.toml");

/// Runs Task1 and Task2 under C_high and C_low at κ = 1 for every candidate plant (damping reference ×
/// friction law × torque-loop gain) and ranks the candidates by their misfit to the paper's calibration
/// rows: the RMS of log10(ours / paper) over the 28 per-joint means. The C_low + τ_ff and synthesized rows
/// are never used. Prints the ranking and the best candidate's rows beside the paper's.
#[derive(Parser, Debug)]
#[command(name = "plant-calibrate", version)]
struct Args {
    /// Teaching scenario whose first two movements are Task1 and Task2 (default: the embedded default).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Plant configuration (TOML) holding every setting the calibration does not choose (default: the
    /// plant's defaults).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Torque-loop gains K_T to try.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2,3,5,7,10,15,20,30,50,100")]
    torque_loop_gains: Vec<f64>,
    /// Damping references to try.
    #[arg(long, value_delimiter = ',', value_enum, default_value = "measured-velocity,setpoint-velocity")]
    damping_references: Vec<DampingReference>,
    /// Friction laws to try.
    #[arg(long, value_delimiter = ',', value_enum, default_value = "lugre,smooth")]
    friction_laws: Vec<FrictionLaw>,
    /// Base seed of the plants' noise and friction drift.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// How many of the ranked candidates to print.
    #[arg(long, default_value_t = 10)]
    top: usize,
    /// Write the best candidate as a plant configuration file (for `plant-sim run --config`, `reach paper
    /// --plant`).
    #[arg(long)]
    write_config: Option<PathBuf>,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    let scenario = match &args.scenario {
        Some(p) => Scenario::load(p).with_context(|| format!("reading {}", p.display()))?,
        None => Scenario::parse(DEFAULT_SCENARIO, "the default scenario")?,
    };
    let mut base = match &args.config {
        Some(p) => PlantSettings::from_file(p)?,
        None => PlantSettings::default(),
    };
    base.seed = args.seed;
    if let Some(g) = args.torque_loop_gains.iter().find(|g| !(g.is_finite() && **g >= 0.0)) {
        anyhow::bail!("--torque-loop-gains: {g} is not a gain ≥ 0");
    }
    let candidates = Candidate::grid(&args.damping_references, &args.friction_laws, &args.torque_loop_gains);
    let moves = movements(&scenario)?;
    let ranked = calibrate(&base, &candidates, &moves)?;
    let paper = paper_means()?;
    let sum = |v: &[f64]| v.iter().sum::<f64>();

    println!(
        "# plant calibration on {} ({} = Task1, {} = Task2): {} candidates, \
         misfit = RMS log10(ours/paper) over 28 means",
        scenario.name,
        moves[0].0,
        moves[1].0,
        ranked.len()
    );
    println!(
        "rank | damping reference | friction | K_T | misfit | Σ C_high T1/T2 | Σ C_low T1/T2 | \
         C_low/C_high T1/T2"
    );
    println!(
        "paper | | | | | {:.2} / {:.2} | {:.1} / {:.1} | {:.1} / {:.1}",
        sum(&paper[0][0]),
        sum(&paper[1][0]),
        sum(&paper[0][1]),
        sum(&paper[1][1]),
        sum(&paper[0][1]) / sum(&paper[0][0]),
        sum(&paper[1][1]) / sum(&paper[1][0])
    );
    for (i, e) in ranked.iter().take(args.top).enumerate() {
        if let Some(why) = &e.failure {
            println!(
                "{} | {:?} | {:?} | {} | — | {why}",
                i + 1,
                e.candidate.damping_reference,
                e.candidate.friction_law,
                e.candidate.torque_loop_gain
            );
            continue;
        }
        let m = &e.means;
        println!(
            "{} | {:?} | {:?} | {} | {:.3} | {:.2} / {:.2} | {:.1} / {:.1} | {:.1} / {:.1}",
            i + 1,
            e.candidate.damping_reference,
            e.candidate.friction_law,
            e.candidate.torque_loop_gain,
            e.misfit,
            sum(&m[0][0]),
            sum(&m[1][0]),
            sum(&m[0][1]),
            sum(&m[1][1]),
            sum(&m[0][1]) / sum(&m[0][0]),
            sum(&m[1][1]) / sum(&m[1][0])
        );
    }
    let best = &ranked[0];
    if best.failure.is_some() {
        anyhow::bail!("no candidate completed its runs");
    }
    println!("\n# best candidate, per joint: ours (paper) [1e-5 rad²]");
    for (t, task) in TASKS.iter().enumerate() {
        for (c, controller) in CONTROLLERS.iter().enumerate() {
            let cells: Vec<String> =
                best.means[t][c].iter().zip(&paper[t][c]).map(|(o, p)| format!("{o:.3} ({p})")).collect();
            println!("{task} | {} | {}", controller_label(*controller), cells.join(" | "));
        }
    }
    if let Some(path) = &args.write_config {
        std::fs::write(path, best.candidate.apply(&base).to_toml())
            .with_context(|| format!("writing {}", path.display()))?;
        println!("\nwrote {}", path.display());
    }
    Ok(())
}
