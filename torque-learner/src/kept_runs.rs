//! The C_high runs a learner keeps so that one run can be learned from again with another [`Target`]
//! (`LearnRequest::reuse_runs`): the paper's commanded torque and our compensated one from the very same
//! execution, which is what makes the two methods comparable row by row.
//!
//! A run is reusable for a request only if everything that shaped it is the same: the CMP's name, its
//! kinematic DMP (a re-taught movement is a different reference), κ and the run options (gains, reset,
//! approach). Bounded in memory to [`KEPT_RUNS_BYTES`], oldest dropped first.
//!
//! [`Target`]: protocol::msg::learner::Target

use std::collections::VecDeque;
use std::sync::{Arc, Mutex};

use primitives::{Dmp, KAPPA_TOLERANCE};
use protocol::msg::executor::{RunOptions, RunSamples};
use protocol::msg::learner::KEPT_RUNS_BYTES;

/// One completed C_high run and what it was run for.
#[derive(Debug)]
pub struct KeptRun {
    pub cmp: String,
    pub kinematic: Dmp,
    pub kappa: f64,
    pub options: RunOptions,
    /// The executor job and database run it was.
    pub job: u64,
    pub run_id: Option<i64>,
    /// Σ of Table I's means of the run [1e-5 rad²].
    pub high_sum_mean: f64,
    pub samples: RunSamples,
}

impl KeptRun {
    /// The memory its samples hold [bytes]: every signal is 8-byte numbers.
    pub fn bytes(&self) -> usize {
        let s = &self.samples;
        8 * (s.seq.len()
            + s.time.len()
            + s.q_desired.len()
            + s.q.len()
            + s.tau_commanded.len()
            + s.tau_ff.len()
            + s.tracking_error.len())
    }

    fn is_for(&self, cmp: &str, kinematic: &Dmp, kappa: f64, options: &RunOptions) -> bool {
        self.cmp == cmp
            && (self.kappa - kappa).abs() <= KAPPA_TOLERANCE * self.kappa.abs().max(kappa.abs())
            && self.options == *options
            && self.kinematic == *kinematic
    }
}

/// The newest C_high runs within a memory budget, shared (a run's samples are megabytes: never copied).
#[derive(Debug)]
pub struct KeptRuns {
    runs: Mutex<VecDeque<Arc<KeptRun>>>,
    budget: usize,
}

impl Default for KeptRuns {
    /// Within [`KEPT_RUNS_BYTES`].
    fn default() -> Self {
        Self::with_budget(KEPT_RUNS_BYTES)
    }
}

impl KeptRuns {
    /// Runs kept within `budget` bytes of samples (the newest is kept whatever its size).
    pub fn with_budget(budget: usize) -> Self {
        Self { runs: Mutex::default(), budget }
    }

    /// Keeps `run`, replacing an older one made for the same request and dropping the oldest beyond the
    /// budget.
    pub fn keep(&self, run: Arc<KeptRun>) {
        let mut runs = self.runs.lock().unwrap_or_else(|p| p.into_inner());
        runs.retain(|r| !r.is_for(&run.cmp, &run.kinematic, run.kappa, &run.options));
        runs.push_back(run);
        let mut bytes: usize = runs.iter().map(|r| r.bytes()).sum();
        while runs.len() > 1 && bytes > self.budget {
            bytes -= runs.pop_front().map_or(0, |r| r.bytes());
        }
    }

    /// The kept run of `cmp` (with this kinematic DMP) at κ under `options`.
    pub fn find(&self, cmp: &str, kinematic: &Dmp, kappa: f64, options: &RunOptions) -> Option<Arc<KeptRun>> {
        let runs = self.runs.lock().unwrap_or_else(|p| p.into_inner());
        runs.iter().rev().find(|r| r.is_for(cmp, kinematic, kappa, options)).cloned()
    }

    /// The κ kept for `cmp`, whatever their options (for error messages).
    pub fn kappas_of(&self, cmp: &str) -> Vec<f64> {
        let runs = self.runs.lock().unwrap_or_else(|p| p.into_inner());
        let mut k: Vec<f64> = runs.iter().filter(|r| r.cmp == cmp).map(|r| r.kappa).collect();
        k.sort_by(f64::total_cmp);
        k
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use primitives::{DmpConfig, Regression};

    fn dmp(end: f64) -> Dmp {
        let times: Vec<f64> = (0..50).map(|k| k as f64 * 0.02).collect();
        let q: Vec<Vec<f64>> = times.iter().map(|t| vec![end * t]).collect();
        Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default()).unwrap().0
    }

    fn run(cmp: &str, kinematic: &Dmp, kappa: f64, job: u64) -> Arc<KeptRun> {
        sized(cmp, kinematic, kappa, job, 0)
    }

    /// A run whose samples take `periods` × 16 bytes (time and tracking error).
    fn sized(cmp: &str, kinematic: &Dmp, kappa: f64, job: u64, periods: usize) -> Arc<KeptRun> {
        let samples = RunSamples {
            time: vec![0.0; periods],
            tracking_error: vec![0.0; periods],
            ..RunSamples::default()
        };
        Arc::new(KeptRun {
            cmp: cmp.into(),
            kinematic: kinematic.clone(),
            kappa,
            options: RunOptions::default(),
            job,
            run_id: Some(job as i64),
            high_sum_mean: 1.0,
            samples,
        })
    }

    #[test]
    fn a_run_is_found_only_for_what_it_was_run_for() {
        let (a, b) = (dmp(1.0), dmp(2.0));
        let kept = KeptRuns::default();
        kept.keep(run("a", &a, 1.0, 1));
        kept.keep(run("a", &a, 2.0, 2));
        let o = RunOptions::default();
        assert_eq!(kept.find("a", &a, 1.0 + 1e-9, &o).unwrap().job, 1);
        assert_eq!(kept.find("a", &a, 2.0, &o).unwrap().job, 2);
        assert!(kept.find("a", &a, 3.0, &o).is_none(), "another κ");
        assert!(kept.find("b", &a, 1.0, &o).is_none(), "another CMP");
        assert!(kept.find("a", &b, 1.0, &o).is_none(), "the movement was taught again");
        let other = RunOptions { reset_to_start: !o.reset_to_start, ..o.clone() };
        assert!(kept.find("a", &a, 1.0, &other).is_none(), "other run options");
        assert_eq!(kept.kappas_of("a"), vec![1.0, 2.0]);
        // A newer run for the same request replaces the older one.
        kept.keep(run("a", &a, 1.0, 3));
        assert_eq!(kept.find("a", &a, 1.0, &o).unwrap().job, 3);
        assert_eq!(kept.kappas_of("a"), vec![1.0, 2.0]);
    }

    #[test]
    fn the_oldest_runs_go_beyond_the_budget() {
        let a = dmp(1.0);
        // Four runs of 1600 bytes fit 6400 bytes; a fifth drops the first.
        let kept = KeptRuns::with_budget(6400);
        for k in 0..5 {
            let r = sized("a", &a, 1.0 + k as f64, k as u64, 100);
            assert_eq!(r.bytes(), 1600);
            kept.keep(r);
        }
        let o = RunOptions::default();
        assert!(kept.find("a", &a, 1.0, &o).is_none());
        assert_eq!(kept.find("a", &a, 2.0, &o).unwrap().job, 1);
        assert_eq!(kept.kappas_of("a"), vec![2.0, 3.0, 4.0, 5.0]);
        // A run larger than the budget is kept alone.
        kept.keep(sized("a", &a, 9.0, 9, 1000));
        assert_eq!(kept.kappas_of("a"), vec![9.0]);
    }

    /// The default budget keeps a 20-movement library's C_high runs at κ = 1, 2, 3 (2.4 s reaches plus
    /// their 0.3 s settle, 7 joints): every one of the 60 is still there to learn from again.
    #[test]
    fn the_default_budget_keeps_a_twenty_movement_library() {
        let a = dmp(1.0);
        let kept = KeptRuns::default();
        for m in 0..20 {
            for kappa in [1.0, 2.0, 3.0] {
                let periods = ((2.4 * kappa + 0.3) * 1000.0) as usize;
                // time, seq, tracking error and four 7-joint signals: 31 numbers a period.
                kept.keep(sized(&format!("m{m}"), &a, kappa, m, periods * 31 / 2));
            }
        }
        let o = RunOptions::default();
        for m in 0..20 {
            for kappa in [1.0, 2.0, 3.0] {
                assert!(kept.find(&format!("m{m}"), &a, kappa, &o).is_some(), "m{m} at κ = {kappa}");
            }
        }
    }
}
