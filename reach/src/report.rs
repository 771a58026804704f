//! The report of `reach paper`: Table I in the paper's layout (mean and std per joint of (q − q_d)², sums,
//! in 1e-5 rad²) as CSV with the same columns and labels as the paper's (`data/paper_table1.csv`), and as
//! markdown beside the paper's values.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use protocol::msg::executor::{Controller, TrackingSummary};
use protocol::msg::learner::Target;

/// The paper's Table I (copied from the seed's reference data).
pub const PAPER_TABLE1: &str = include_str!("../data/paper_table1.csv");

/// One run's row pair of Table I.
#[derive(Clone, Debug, PartialEq)]
pub struct Row {
    pub task: String,
    pub controller: String,
    /// What the row fed forward: `none` (C_high, C_low), `commanded` (the paper's method) or
    /// `compensated` ([`Target::label`]).
    pub feedforward: String,
    pub kappa: f64,
    pub tracking: TrackingSummary,
}

impl Row {
    /// A row of `controller`'s run, which fed forward the torque learned as `target` if it feeds any.
    pub fn new(
        task: &str,
        controller: Controller,
        target: Option<Target>,
        kappa: f64,
        tracking: TrackingSummary,
    ) -> Self {
        let feedforward = match (controller.uses_feedforward(), target) {
            (true, Some(t)) => t.label(),
            _ => "none",
        };
        Row {
            task: task.into(),
            controller: controller.as_str().into(),
            feedforward: feedforward.into(),
            kappa,
            tracking,
        }
    }
}

/// The paper's value for (task, controller, κ, stat), as (per joint, sum).
pub fn paper_value(task: &str, controller: &str, kappa: f64, stat: &str) -> Option<(Vec<f64>, f64)> {
    PAPER_TABLE1.lines().filter(|l| !l.starts_with('#') && !l.starts_with("task,")).find_map(|l| {
        let f: Vec<&str> = l.split(',').collect();
        let k: f64 = f.get(2)?.parse().ok()?;
        if f[0] == task && f[1] == controller && (k - kappa).abs() < 1e-9 && f[3] == stat {
            let nums: Vec<f64> = f[4..].iter().filter_map(|x| x.parse().ok()).collect();
            let (sum, joints) = nums.split_last()?;
            Some((joints.to_vec(), *sum))
        } else {
            None
        }
    })
}

fn kappa_label(k: f64) -> String {
    if k.fract() == 0.0 {
        format!("{}", k as i64)
    } else {
        format!("{k}")
    }
}

/// Table I as CSV, the paper's header and labels (`q1..qn` for n joints).
pub fn table_csv(rows: &[Row]) -> String {
    let dof = rows.first().map_or(7, |r| r.tracking.mean.len());
    let mut s = String::from("task,controller,kappa,stat");
    for j in 1..=dof {
        let _ = write!(s, ",q{j}");
    }
    s.push_str(",sum,feedforward\n");
    for r in rows {
        for (stat, values, sum) in
            [("mean", &r.tracking.mean, r.tracking.sum_mean), ("std", &r.tracking.std, r.tracking.sum_std)]
        {
            let _ = write!(s, "{},{},{},{stat}", r.task, r.controller, kappa_label(r.kappa));
            for v in values {
                let _ = write!(s, ",{v:.4}");
            }
            let _ = writeln!(s, ",{sum:.4},{}", r.feedforward);
        }
    }
    s
}

/// Table I as markdown: our value and, beside it, the paper's.
pub fn table_markdown(rows: &[Row]) -> String {
    let dof = rows.first().map_or(7, |r| r.tracking.mean.len());
    let mut s = String::from("| task | controller | κ | stat |");
    for j in 1..=dof {
        let _ = write!(s, " q{j} |");
    }
    s.push_str(" Σ | paper Σ | feedforward |\n|---|---|---|---|");
    for _ in 0..dof {
        s.push_str("---|");
    }
    s.push_str("---|---|---|\n");
    for r in rows {
        for (stat, values, sum) in
            [("mean", &r.tracking.mean, r.tracking.sum_mean), ("std", &r.tracking.std, r.tracking.sum_std)]
        {
            let paper = paper_value(&r.task, &r.controller, r.kappa, stat);
            let _ = write!(s, "| {} | {} | {} | {stat} |", r.task, r.controller, kappa_label(r.kappa));
            for (j, v) in values.iter().enumerate() {
                match paper.as_ref().and_then(|(p, _)| p.get(j)) {
                    Some(p) => {
                        let _ = write!(s, " {v:.3} ({p}) |");
                    }
                    None => {
                        let _ = write!(s, " {v:.3} |");
                    }
                }
            }
            let paper_sum = paper.map_or("—".to_string(), |(_, p)| format!("{p}"));
            let _ = writeln!(s, " **{sum:.2}** | {paper_sum} | {} |", r.feedforward);
        }
    }
    s
}

/// Write `table1.csv`, `table1.md` (with `summary` above the table) and the paper's `paper_table1.csv` into
/// `dir`; returns the files written.
pub fn write(dir: &Path, rows: &[Row], summary: &str) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let md = format!(
        "# reach — the paper's experiment\n\n{summary}\n\n## Table I (ours, and in parentheses the paper's; 1e-5 rad²)\n\n{}",
        table_markdown(rows)
    );
    let files =
        [("table1.csv", table_csv(rows)), ("table1.md", md), ("paper_table1.csv", PAPER_TABLE1.to_string())];
    let mut written = Vec::new();
    for (name, text) in files {
        let path = dir.join(name);
        std::fs::write(&path, text)?;
        written.push(path);
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(task: &str, c: &str) -> Row {
        Row {
            task: task.into(),
            controller: c.into(),
            feedforward: if c == "C_low+tau_ff" { "commanded" } else { "none" }.into(),
            kappa: 1.0,
            tracking: TrackingSummary {
                samples: 10,
                mean: vec![1.0; 7],
                std: vec![0.5; 7],
                sum_mean: 7.0,
                sum_std: 3.5,
                max_abs_error: vec![0.0; 7],
                max_tracking_error: 0.0,
            },
        }
    }

    #[test]
    fn csv_has_the_papers_columns_and_labels() {
        let paper_header = PAPER_TABLE1.lines().find(|l| l.starts_with("task,")).unwrap();
        let ours = table_csv(&[row("Task1", "C_low+tau_ff")]);
        let mut lines = ours.lines();
        // The paper's columns, then which torque the row fed forward.
        assert_eq!(lines.next().unwrap(), format!("{paper_header},feedforward"));
        let mean = lines.next().unwrap();
        assert!(
            mean.starts_with("Task1,C_low+tau_ff,1,mean,1.0000") && mean.ends_with(",7.0000,commanded"),
            "{mean}"
        );
        assert!(lines.next().unwrap().starts_with("Task1,C_low+tau_ff,1,std,0.5000"));
    }

    #[test]
    fn the_papers_values_are_found_beside_ours() {
        assert_eq!(paper_value("Task1", "C_high", 1.0, "mean").unwrap().1, 5.64);
        assert_eq!(paper_value("Task21", "C_low+tau_ff", 3.0, "std").unwrap().1, 51.3);
        assert!(paper_value("Task9", "C_high", 1.0, "mean").is_none());
        let md = table_markdown(&[row("Task1", "C_high")]);
        assert!(md.contains("| Task1 | C_high | 1 | mean | 1.000 (0.306) |"), "{md}");
        assert!(md.contains("**7.00** | 5.64 | none |"), "{md}");
    }
}
