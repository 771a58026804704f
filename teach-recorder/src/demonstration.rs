//! From a raw recording to a demonstration: trim, check, write MCAP, fit the kinematic DMP, and the records
//! the database stores.
//!
//! - **Trimming**: the leading and trailing rest is dropped, rest meaning every joint within
//!   [`REST_TOLERANCE`] of where the recording starts (ends). It is a test on positions because positions
//!   are what every robot measures: a real LWR reports no velocity (FRI sends positions; the bridge's
//!   velocity is a finite difference of 0.01° counts, one count per 1 ms cycle reading 0.17 rad/s), so a
//!   velocity threshold would trim where a stray count falls. 1e-3 rad (≈ 0.06°, ≈ 0.8 mm at the flange)
//!   is six counts of the LWR's position sensors and above the tremor of a hand holding the arm still
//!   (≈ 0.1 mm), far below a reach's 0.3-1.5 rad. A person's reach leaves that tolerance 50-60 ms after it
//!   begins (a minimum-jerk 0.5 rad in 1 s: 60 ms), so [`TRIM_MARGIN`] (0.1 s) kept before the first and
//!   after the last state outside it gives the DMP ≈ 40-50 ms of rest at each end.
//! - **Checks**: gaps in the state sequence numbers are a *warning* while the recording lost at most
//!   [`MAX_LOST_FRACTION`] (1 %) of its states and no gap exceeds [`MAX_GAP_PERIODS`] (10 periods): the
//!   samples keep their true times, so the DMP fit interpolates across them. More is an *error*: the stream
//!   was congested or the robot stalled and the recording does not show the movement. Limit flags (position
//!   limit, velocity clamp, torque saturation) are *reported* per joint as warnings (the movement is still
//!   what the arm did, but the learner should know). A movement shorter than [`MIN_DURATION`] (0.2 s
//!   outside the rest tolerance) or none at all is an *error*.
//! - **Loses no data**: the raw recording (every state received, untrimmed) is written to MCAP before any
//!   check can refuse it; the error then names the file.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use primitives::{Cmp, Dmp, DmpConfig, FitReport, Regression};
use protocol::msg::db::{NewCmp, NewDemonstration, Provenance};
use protocol::msg::robot::{limit_flag, RobotState};
use protocol::msg::teach::{Checks, DemonstrationStats, FitSummary, LimitHits, Source};
use protocol::recording::McapWriter;

use crate::error::TeachError;

/// Rest tolerance of trimming [rad], every joint (see the module doc).
pub const REST_TOLERANCE: f64 = 1e-3;
/// Kept before the first and after the last state outside the rest tolerance [s].
pub const TRIM_MARGIN: f64 = 0.1;
/// Shortest demonstration after trimming [s].
pub const MIN_DURATION: f64 = 0.2;
/// Largest fraction of lost states (sequence gaps) that is only a warning.
pub const MAX_LOST_FRACTION: f64 = 0.01;
/// Largest single gap that is only a warning [control periods].
pub const MAX_GAP_PERIODS: u64 = 10;

/// Every state received between start and stop, in sequence order, plus what the recorder noticed.
#[derive(Clone, Debug)]
pub struct RawRecording {
    pub source: Source,
    /// The topic the states are written under in the MCAP file (the state key for live recordings).
    pub topic: String,
    pub states: Vec<RobotState>,
    /// Things the recorder noticed on the way (the robot went silent, could not return to hold, …).
    pub warnings: Vec<String>,
}

/// A finished demonstration: statistics, the fitted DMP and the database records.
#[derive(Clone, Debug)]
pub struct Finalized {
    pub stats: DemonstrationStats,
    pub dmp: Dmp,
    pub report: FitReport,
    /// Absolute path of the MCAP file.
    pub mcap_path: PathBuf,
}

impl Finalized {
    pub fn new_demonstration(&self) -> NewDemonstration {
        NewDemonstration {
            name: self.stats.name.clone(),
            metadata: serde_json::to_value(&self.stats).expect("stats serialise"),
            recording: Some(self.stats.recording.clone()),
            kinematic_dmp: serde_json::to_value(&self.dmp).expect("DMPs serialise"),
        }
    }
    /// The demonstrated CMP: the kinematic DMP, no torques yet (the torque learner adds them).
    pub fn new_cmp(&self) -> NewCmp {
        NewCmp {
            name: self.stats.name.clone(),
            provenance: Provenance::Demonstrated { demonstration: self.stats.name.clone() },
            body: serde_json::to_value(Cmp::new(self.dmp.clone())).expect("CMPs serialise"),
            time_scales: vec![],
            fit_report: serde_json::to_value(&self.report).expect("fit reports serialise"),
        }
    }
}

/// A demonstration name: letters, digits, `-`, `_`, `.`, starting with a letter or digit, ≤ 100 chars
/// (it names a file and a database record).
pub fn check_name(name: &str) -> Result<(), TeachError> {
    let ok = !name.is_empty()
        && name.len() <= 100
        && name.chars().next().is_some_and(|c| c.is_ascii_alphanumeric())
        && name.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'));
    if ok {
        Ok(())
    } else {
        Err(TeachError::BadRequest(format!(
            "demonstration name {name:?} is not valid; use 1-100 letters, digits, '-', '_' or '.', starting with a letter or digit"
        )))
    }
}

/// What trimming keeps of a recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trim {
    /// The kept states, `first..=last`.
    pub first: usize,
    pub last: usize,
    /// How long the arm was outside the rest tolerance [s] (the kept span less its margins).
    pub moving: f64,
}

/// The kept range of `states`: from `margin` before the first state where some joint is more than
/// `tolerance` from the first state's position to `margin` after the last state where some joint is more
/// than `tolerance` from the last state's. `None` if the arm never left the tolerance.
pub fn trim_range(states: &[RobotState], tolerance: f64, margin: f64) -> Option<Trim> {
    let away = |s: &RobotState, rest: &[f64]| s.q.iter().zip(rest).any(|(q, r)| (q - r).abs() > tolerance);
    let (start, end) = (&states.first()?.q, &states.last()?.q);
    let first = states.iter().position(|s| away(s, start))?;
    let last = states.iter().rposition(|s| away(s, end))?;
    let mut a = first;
    while a > 0 && states[first].time - states[a - 1].time <= margin + 1e-9 {
        a -= 1;
    }
    let mut b = last.max(first);
    while b + 1 < states.len() && states[b + 1].time - states[last].time <= margin + 1e-9 {
        b += 1;
    }
    Some(Trim { first: a, last: b, moving: (states[last].time - states[first].time).max(0.0) })
}

/// Sequence gaps and limit flags of `states`.
pub fn check(states: &[RobotState]) -> Checks {
    let mut c = Checks::default();
    for w in states.windows(2) {
        let d = w[1].seq.saturating_sub(w[0].seq);
        if d > 1 {
            c.seq_gaps += 1;
            c.lost_states += d - 1;
            c.largest_gap = c.largest_gap.max(d - 1);
        }
    }
    let dof = states.first().map_or(0, RobotState::dof);
    for j in 0..dof {
        let mut h = LimitHits { joint: j, ..LimitHits::default() };
        for s in states {
            let f = s.limit_flags.get(j).copied().unwrap_or(0);
            h.position += u64::from(f & limit_flag::POSITION != 0);
            h.velocity += u64::from(f & limit_flag::VELOCITY != 0);
            h.torque += u64::from(f & limit_flag::TORQUE != 0);
        }
        if h.position + h.velocity + h.torque > 0 {
            c.limit_hits.push(h);
        }
    }
    c
}

/// The MCAP file for `name` under `data_dir`: `recordings/<name>.mcap`, or, when that exists and
/// `overwrite` is off, `recordings/<name>-2.mcap`, `-3`, … (an earlier raw recording is never replaced
/// unless asked). Returns (absolute, relative to data_dir).
pub fn recording_path(data_dir: &Path, name: &str, overwrite: bool) -> (PathBuf, String) {
    let mut rel = format!("recordings/{name}.mcap");
    let mut n = 2;
    while !overwrite && data_dir.join(&rel).exists() {
        rel = format!("recordings/{name}-{n}.mcap");
        n += 1;
    }
    (data_dir.join(&rel), rel)
}

fn stats_json_schema() -> serde_json::Value {
    serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "reach/DemonstrationStats",
        "type": "object",
        "properties": {
            "name": {"type": "string"},
            "recording": {"type": "string"},
            "dof": {"type": "integer"},
            "raw_samples": {"type": "integer"},
            "samples": {"type": "integer"},
            "duration": {"type": "number", "description": "s, after trimming"},
            "start_time": {"type": "number"}, "end_time": {"type": "number"},
            "start_seq": {"type": "integer"}, "end_seq": {"type": "integer"},
            "rest_tolerance": {"type": "number", "description": "rad"}, "trim_margin": {"type": "number"},
            "fit": {"type": "object"}, "checks": {"type": "object"}, "source": {"type": ["object", "null"]},
            "warnings": {"type": "array", "items": {"type": "string"}},
            "status": {"type": "string", "enum": ["accepted", "rejected"]},
            "error": {"type": ["string", "null"]}
        }
    })
}

/// Trim, check, write the MCAP recording (always, raw and untrimmed), fit the kinematic DMP.
///
/// On a refused recording the error says why and names the MCAP file that holds the raw data.
pub fn finalize(
    name: &str,
    raw: &RawRecording,
    data_dir: &Path,
    overwrite: bool,
) -> Result<Finalized, TeachError> {
    check_name(name)?;
    let (mcap_path, rel) = recording_path(data_dir, name, overwrite);
    let checks = check(&raw.states);
    let mut stats = DemonstrationStats {
        name: name.into(),
        source: Some(raw.source.clone()),
        recording: rel,
        dof: raw.states.first().map_or(0, RobotState::dof),
        raw_samples: raw.states.len(),
        rest_tolerance: REST_TOLERANCE,
        trim_margin: TRIM_MARGIN,
        warnings: raw.warnings.clone(),
        ..DemonstrationStats::default()
    };
    let outcome = evaluate(raw, &checks, &mut stats);
    stats.checks = checks;
    let error = outcome.as_ref().err().map(|e| e.to_string());
    write_mcap(&mcap_path, raw, &stats, error.as_deref())?;
    match outcome {
        Ok((dmp, report)) => Ok(Finalized { stats, dmp, report, mcap_path }),
        Err(e) => {
            let msg = format!(
                "{e} (the raw recording, {} states, is in {})",
                raw.states.len(),
                mcap_path.display()
            );
            Err(match e {
                TeachError::Fit(_) | TeachError::InvalidRecording(_) => TeachError::InvalidRecording(msg),
                other => other,
            })
        }
    }
}

/// Checks, trimming and the fit; fills `stats`.
fn evaluate(
    raw: &RawRecording,
    checks: &Checks,
    stats: &mut DemonstrationStats,
) -> Result<(Dmp, FitReport), TeachError> {
    let states = &raw.states;
    if states.len() < 2 {
        return Err(TeachError::InvalidRecording(format!(
            "the recording has {} state(s); was the robot publishing (reach/robot/{{robot}}/state) and guided between start and stop?",
            states.len()
        )));
    }
    let expected = states.last().map_or(0, |s| s.seq) - states[0].seq + 1;
    if checks.lost_states > 0 {
        let what = format!(
            "{} state(s) lost in {} gap(s) of the sequence numbers (largest {} periods) out of {expected}",
            checks.lost_states, checks.seq_gaps, checks.largest_gap
        );
        if checks.lost_states as f64 > MAX_LOST_FRACTION * expected as f64
            || checks.largest_gap > MAX_GAP_PERIODS
        {
            return Err(TeachError::InvalidRecording(format!(
                "{what}: more than {}% or a gap longer than {MAX_GAP_PERIODS} periods; the state stream was congested or the recorder fell behind, record again",
                MAX_LOST_FRACTION * 100.0
            )));
        }
        stats.warnings.push(format!("{what}; the fit interpolates across them"));
    }
    for h in &checks.limit_hits {
        stats.warnings.push(format!(
            "joint {} reported limits: position {} periods, velocity clamp {}, torque saturation {}",
            h.joint, h.position, h.velocity, h.torque
        ));
    }
    let Some(Trim { first: a, last: b, moving }) = trim_range(states, REST_TOLERANCE, TRIM_MARGIN) else {
        return Err(TeachError::InvalidRecording(format!(
            "no joint moved more than {REST_TOLERANCE} rad from where it started in {} states; nothing to keep",
            states.len()
        )));
    };
    let kept = &states[a..=b];
    stats.samples = kept.len();
    stats.start_time = kept[0].time;
    stats.end_time = kept[kept.len() - 1].time;
    stats.start_seq = kept[0].seq;
    stats.end_seq = kept[kept.len() - 1].seq;
    stats.duration = stats.end_time - stats.start_time;
    if moving < MIN_DURATION {
        return Err(TeachError::InvalidRecording(format!(
            "the arm moved for {moving:.3} s (outside {REST_TOLERANCE} rad of where it starts and ends); a demonstration needs at least {MIN_DURATION} s of movement"
        )));
    }
    let times: Vec<f64> = kept.iter().map(|s| s.time - stats.start_time).collect();
    let q: Vec<Vec<f64>> = kept.iter().map(|s| s.q.clone()).collect();
    let (dmp, report) = Dmp::fit(&times, &q, &DmpConfig::default(), Regression::default())?;
    stats.fit = FitSummary {
        rmse: report.rmse.clone(),
        max_error: report.max_error.clone(),
        worst_rmse: report.worst_rmse(),
        worst_max_error: report.worst_max_error(),
        n_basis: report.n_basis,
    };
    Ok((dmp, report))
}

/// The MCAP recording: every raw state on `raw.topic` (CDR, `reach_msgs/msg/RobotState`), one JSON message
/// with the statistics on `<topic prefix>/teach/demonstration`, and a `demonstration` metadata record.
fn write_mcap(
    path: &Path,
    raw: &RawRecording,
    stats: &DemonstrationStats,
    error: Option<&str>,
) -> Result<(), TeachError> {
    let mut w = McapWriter::create(path)?;
    let states = w.add_cdr_channel::<RobotState>(&raw.topic)?;
    let info = w.add_json_channel("teach/demonstration", "reach/DemonstrationStats", &stats_json_schema())?;
    let ns = |t: f64| (t.max(0.0) * 1e9).round() as u64;
    for s in &raw.states {
        w.write_cdr(states, s, ns(s.time), ns(s.time))?;
    }
    let status = if error.is_some() { "rejected" } else { "accepted" };
    let mut value = serde_json::to_value(stats).expect("stats serialise");
    value["status"] = status.into();
    value["error"] = error.into();
    let t_end = raw.states.last().map_or(0, |s| ns(s.time));
    w.write_json(info, &value, t_end, t_end)?;
    let mut meta = BTreeMap::new();
    let text = |v: &serde_json::Value| match v {
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    if let serde_json::Value::Object(map) = &value {
        for (k, v) in map {
            meta.insert(k.clone(), text(v));
        }
    }
    w.write_metadata("demonstration", meta)?;
    w.finish()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-DoF recording at 1 kHz: `rest` s still, a 1 s minimum-jerk move of 0.5 rad, `rest` s still.
    pub(crate) fn synthetic(rest: f64) -> Vec<RobotState> {
        let n = ((2.0 * rest + 1.0) / 1e-3).round() as usize;
        (0..=n)
            .map(|k| {
                let t = k as f64 * 1e-3;
                let s = ((t - rest) / 1.0).clamp(0.0, 1.0);
                let mut st = RobotState::zeroed(2);
                st.seq = k as u64 + 100;
                st.time = t;
                st.q = vec![0.5 * (10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5)), 0.1];
                let sd = if (0.0..1.0).contains(&s) && t > rest {
                    30.0 * s * s - 60.0 * s.powi(3) + 30.0 * s.powi(4)
                } else {
                    0.0
                };
                st.qd = vec![0.5 * sd, 0.0];
                st
            })
            .collect()
    }

    fn raw(states: Vec<RobotState>) -> RawRecording {
        RawRecording {
            source: Source::Live { robot: "lwr".into(), topic: "reach/robot/lwr/state".into() },
            topic: "reach/robot/lwr/state".into(),
            states,
            warnings: vec![],
        }
    }

    #[test]
    fn trimming_drops_the_rest_but_keeps_the_margin() {
        let states = synthetic(0.5);
        let Trim { first: a, last: b, moving } = trim_range(&states, REST_TOLERANCE, TRIM_MARGIN).unwrap();
        assert!((moving - (1.0 - 2.0 * 0.0603)).abs() < 0.002, "{moving}");
        // q leaves 1e-3 rad at s ≈ 0.0603 (0.5·(10 s³ − 15 s⁴ + 6 s⁵) = 1e-3): 60.3 ms after the move starts, and enters it
        // 60.3 ms before it ends.
        let t0 = states[a].time;
        let t1 = states[b].time;
        assert!((t0 - (0.5 + 0.0603 - 0.1)).abs() < 0.002, "{t0}");
        assert!((t1 - (1.5 - 0.0603 + 0.1)).abs() < 0.002, "{t1}");
        assert!(trim_range(&synthetic(0.5)[..400], REST_TOLERANCE, TRIM_MARGIN).is_none());
    }

    #[test]
    fn a_good_recording_is_trimmed_fitted_and_written() {
        let dir = tempfile::tempdir().unwrap();
        let f = finalize("demo-1", &raw(synthetic(0.3)), dir.path(), false).unwrap();
        assert!(f.stats.duration > 0.9 && f.stats.duration < 1.1, "{}", f.stats.duration);
        assert!(f.stats.fit.worst_rmse < 1e-3, "{:?}", f.stats.fit);
        assert_eq!(f.stats.recording, "recordings/demo-1.mcap");
        assert!(f.mcap_path.exists());
        // A second recording of the same name never replaces the first file unless asked.
        let g = finalize("demo-1", &raw(synthetic(0.3)), dir.path(), false).unwrap();
        assert_eq!(g.stats.recording, "recordings/demo-1-2.mcap");
        let file = protocol::recording::McapFile::open(&g.mcap_path).unwrap();
        let states = file.cdr_messages::<RobotState>("reach/robot/lwr/state").unwrap();
        assert_eq!(states.len(), 1601);
        assert_eq!(file.metadata().unwrap()[0].1["status"], "accepted");
    }

    #[test]
    fn short_gappy_and_still_recordings_are_refused_but_written() {
        let dir = tempfile::tempdir().unwrap();
        // Too short: a 0.05 s twitch of 0.01 rad.
        let mut states = synthetic(0.3);
        for s in &mut states {
            s.q[0] = 0.01 * ((s.time - 0.3) / 0.05).clamp(0.0, 1.0);
        }
        let e = finalize("short", &raw(states), dir.path(), false).unwrap_err();
        assert_eq!(e.kind(), "invalid_recording");
        assert!(e.to_string().contains("at least 0.2 s") && e.to_string().contains("short.mcap"), "{e}");
        assert!(dir.path().join("recordings/short.mcap").exists());
        // Lost states: 50 in one gap.
        let mut states = synthetic(0.3);
        states.drain(700..750);
        let e = finalize("gappy", &raw(states), dir.path(), false).unwrap_err();
        assert!(e.to_string().contains("50 state(s) lost"), "{e}");
        // A small gap is a warning only.
        let mut states = synthetic(0.3);
        states.drain(700..703);
        let f = finalize("small-gap", &raw(states), dir.path(), false).unwrap();
        assert!(f.stats.warnings[0].contains("3 state(s) lost"), "{:?}", f.stats.warnings);
        // No motion.
        let e = finalize("still", &raw(synthetic(0.3)[..200].to_vec()), dir.path(), false).unwrap_err();
        assert!(e.to_string().contains("no joint moved"), "{e}");
        // Limits are reported.
        let mut states = synthetic(0.3);
        states[800].limit_flags[1] = limit_flag::POSITION | limit_flag::TORQUE;
        let f = finalize("limits", &raw(states), dir.path(), false).unwrap();
        assert_eq!(
            f.stats.checks.limit_hits,
            vec![LimitHits { joint: 1, position: 1, velocity: 0, torque: 1 }]
        );
        assert!(
            check_name("../etc").is_err() && check_name("").is_err() && check_name("reach-a_1.2").is_ok()
        );
    }
}
