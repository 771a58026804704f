//! Import of recordings made on a real robot (or anywhere else): CSV with columns `time, q1..qn` (an
//! optional header line; seconds and radians), or MCAP with a JointState-like channel —
//! `sensor_msgs/msg/JointState` (ROS 2, CDR; `header.stamp` as time, or the log time when the stamp is
//! zero) or reach's own `reach_msgs/msg/RobotState`. Samples are resampled to a uniform period by linear
//! interpolation, velocities by central differences, and then handled exactly like a live recording.

use std::path::Path;

use protocol::codec::{CdrMessage, CdrReader, CdrWriter};
use protocol::msg::robot::{RobotMode, RobotState};
use protocol::recording::McapFile;
use protocol::ProtocolError;

use protocol::msg::teach::Source;

use crate::demonstration::RawRecording;
use crate::error::TeachError;

/// Default resampling period [s] (1 kHz, the robot's control rate).
pub const DEFAULT_PERIOD: f64 = 0.001;

/// The most joint positions (samples × joints) an import resamples a recording to: 12 minutes of 7 joints
/// at 1 kHz, about 400 MB of states. A demonstration lasts seconds; the span of a file's times must not
/// size the allocation.
pub const MAX_RESAMPLED_POSITIONS: usize = 5_000_000;

/// The most samples an import resamples a recording to, whatever its joint count: the same 12 minutes at
/// 1 kHz. A state holds seven vectors besides its joint values (about 300 bytes for one joint), so the
/// joint-position bound alone let a one-joint CSV of two lines ask for 5e6 states, over 1.5 GB.
pub const MAX_RESAMPLED_SAMPLES: usize = MAX_RESAMPLED_POSITIONS / 7;

/// Joint positions over time, as read from a file.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub times: Vec<f64>,
    pub q: Vec<Vec<f64>>,
}

fn bad(msg: String) -> TeachError {
    TeachError::Import(msg)
}

impl Table {
    /// Checks: ≥ 2 samples, equal widths, finite values, strictly increasing times.
    fn check(self, origin: &str) -> Result<Self, TeachError> {
        if self.times.len() < 2 {
            return Err(bad(format!(
                "{origin}: {} sample(s); a recording needs at least 2",
                self.times.len()
            )));
        }
        let dof = self.q[0].len();
        if dof == 0 {
            return Err(bad(format!("{origin}: no joint positions (expected columns time, q1..qn)")));
        }
        for (i, (t, row)) in self.times.iter().zip(&self.q).enumerate() {
            if row.len() != dof {
                return Err(bad(format!(
                    "{origin}: sample {i} has {} joints, sample 0 has {dof}",
                    row.len()
                )));
            }
            if !t.is_finite() || row.iter().any(|x| !x.is_finite()) {
                return Err(bad(format!("{origin}: sample {i} has a non-finite value")));
            }
            if i > 0 && *t <= self.times[i - 1] {
                return Err(bad(format!(
                    "{origin}: time goes from {} to {t} s at sample {i}; times must increase strictly",
                    self.times[i - 1]
                )));
            }
        }
        Ok(self)
    }

    /// Resample to a uniform `period` from the first to the last time (linear interpolation); refused when
    /// that would hold more than [`MAX_RESAMPLED_SAMPLES`] samples or [`MAX_RESAMPLED_POSITIONS`] joint
    /// positions.
    pub fn resample(&self, period: f64) -> Result<Table, TeachError> {
        let t0 = self.times[0];
        let t_end = *self.times.last().expect("checked non-empty");
        let dof = self.q[0].len();
        // Counted in f64 first: three lines of CSV may span 10^300 s (or overflow to infinity).
        let count = ((t_end - t0) / period + 1e-9).floor() + 1.0;
        if count > MAX_RESAMPLED_SAMPLES as f64 || count * dof as f64 > MAX_RESAMPLED_POSITIONS as f64 {
            return Err(bad(format!(
                "{} s of {dof} joints resampled every {period} s is {count:e} samples; import takes at most \
                 {MAX_RESAMPLED_SAMPLES} samples and {MAX_RESAMPLED_POSITIONS} joint positions (e.g. {:.0} s \
                 of 7 joints at 1 kHz): trim the recording or give a longer --period",
                t_end - t0,
                MAX_RESAMPLED_POSITIONS as f64 / 7.0 * DEFAULT_PERIOD
            )));
        }
        let n = count as usize;
        let mut seg = 0;
        let mut times = Vec::with_capacity(n);
        let mut q = Vec::with_capacity(n);
        for k in 0..n {
            let t = t0 + k as f64 * period;
            while seg + 2 < self.times.len() && self.times[seg + 1] < t {
                seg += 1;
            }
            let (ta, tb) = (self.times[seg], self.times[seg + 1]);
            let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            q.push(self.q[seg].iter().zip(&self.q[seg + 1]).map(|(a, b)| a + w * (b - a)).collect());
            times.push(t - t0);
        }
        Ok(Table { times, q })
    }

    /// States (seq = index, mode teach) with velocities by central differences.
    pub fn to_states(&self) -> Vec<RobotState> {
        let n = self.times.len();
        let dof = self.q[0].len();
        (0..n)
            .map(|k| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                let dt = self.times[b] - self.times[a];
                let mut s = RobotState::zeroed(dof);
                s.seq = k as u64;
                s.time = self.times[k];
                s.mode = RobotMode::Teach;
                s.q.copy_from_slice(&self.q[k]);
                s.q_desired.copy_from_slice(&self.q[k]);
                for j in 0..dof {
                    s.qd[j] = (self.q[b][j] - self.q[a][j]) / dt;
                }
                s
            })
            .collect()
    }
}

/// Read `time, q1..qn` CSV (comma, semicolon or whitespace separated; `#` comments; one optional header).
pub fn read_csv(path: &Path) -> Result<Table, TeachError> {
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read {origin}: {e}")))?;
    parse_csv(&text, &origin)
}

pub fn parse_csv(text: &str, origin: &str) -> Result<Table, TeachError> {
    let mut times = Vec::new();
    let mut q = Vec::new();
    let mut width = None;
    let mut seen_data = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line
            .split(|c: char| c == ',' || c == ';' || c.is_whitespace())
            .filter(|c| !c.is_empty())
            .collect();
        let parsed: Result<Vec<f64>, _> = cells.iter().map(|c| c.parse::<f64>()).collect();
        let values = match parsed {
            Ok(v) => v,
            Err(_) if !seen_data && width.is_none() => {
                // The header line.
                width = Some(cells.len());
                continue;
            }
            Err(_) => {
                let (col, cell) = cells
                    .iter()
                    .enumerate()
                    .find(|(_, c)| c.parse::<f64>().is_err())
                    .expect("one cell failed");
                return Err(bad(format!(
                    "{origin}:{}: column {} is {cell:?}, not a number (expected time, q1..qn in s and rad)",
                    i + 1,
                    col + 1
                )));
            }
        };
        seen_data = true;
        let w = *width.get_or_insert(values.len());
        if values.len() != w {
            return Err(bad(format!("{origin}:{}: {} columns, expected {w}", i + 1, values.len())));
        }
        if w < 2 {
            return Err(bad(format!("{origin}:{}: {w} column(s); expected time, q1..qn", i + 1)));
        }
        times.push(values[0]);
        q.push(values[1..].to_vec());
    }
    Table { times, q }.check(origin)
}

/// `sensor_msgs/msg/JointState` (ROS 2), as far as import needs it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointState {
    pub stamp_sec: i32,
    pub stamp_nanosec: u32,
    pub frame_id: String,
    pub name: Vec<String>,
    pub position: Vec<f64>,
    pub velocity: Vec<f64>,
    pub effort: Vec<f64>,
}

impl CdrMessage for JointState {
    const TYPE_NAME: &'static str = "sensor_msgs/msg/JointState";
    const SCHEMA: &'static str = "\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";
    fn write_fields(&self, w: &mut CdrWriter) {
        w.u32(self.stamp_sec as u32);
        w.u32(self.stamp_nanosec);
        w.string(&self.frame_id);
        w.u32(self.name.len() as u32);
        for n in &self.name {
            w.string(n);
        }
        w.f64_seq(&self.position);
        w.f64_seq(&self.velocity);
        w.f64_seq(&self.effort);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        self.stamp_sec = r.u32("header.stamp.sec")? as i32;
        self.stamp_nanosec = r.u32("header.stamp.nanosec")?;
        r.string_into("header.frame_id", &mut self.frame_id)?;
        let n = r.u32("name")? as usize;
        if n > 4096 {
            return Err(ProtocolError::invalid(Self::TYPE_NAME, format!("{n} joint names")));
        }
        self.name.clear();
        for _ in 0..n {
            let mut s = String::new();
            r.string_into("name", &mut s)?;
            self.name.push(s);
        }
        r.f64_seq_into("position", &mut self.position)?;
        r.f64_seq_into("velocity", &mut self.velocity)?;
        r.f64_seq_into("effort", &mut self.effort)
    }
}

/// Schemas import understands.
const SUPPORTED: [&str; 2] = [JointState::TYPE_NAME, RobotState::TYPE_NAME];

/// Read the joint positions of an MCAP channel: `topic`, or else the one channel with a supported schema.
/// Returns the table, the topic and its schema name.
pub fn read_mcap(path: &Path, topic: Option<&str>) -> Result<(Table, String, String), TeachError> {
    let file = McapFile::open(path).map_err(|e| bad(e.to_string()))?;
    read_mcap_file(&file, topic)
}

/// [`read_mcap`] of a file already opened (its path names it in errors).
pub fn read_mcap_file(file: &McapFile, topic: Option<&str>) -> Result<(Table, String, String), TeachError> {
    let origin = file.path().display().to_string();
    let channels = file.channels().map_err(|e| bad(e.to_string()))?;
    let listing = || {
        channels
            .iter()
            .map(|c| format!("{} ({})", c.topic, c.schema_name.as_deref().unwrap_or("no schema")))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let supported = |c: &&protocol::recording::ChannelInfo| {
        c.message_encoding == "cdr" && c.schema_name.as_deref().is_some_and(|s| SUPPORTED.contains(&s))
    };
    let channel = match topic {
        Some(t) => {
            let c = channels
                .iter()
                .find(|c| c.topic == t)
                .ok_or_else(|| bad(format!("{origin}: no channel {t:?}; it has {}", listing())))?;
            if !supported(&c) {
                return Err(bad(format!(
                    "{origin}: channel {t:?} has schema {:?} and encoding {:?}; import reads cdr {}",
                    c.schema_name,
                    c.message_encoding,
                    SUPPORTED.join(" or ")
                )));
            }
            c
        }
        None => {
            let found: Vec<_> = channels.iter().filter(supported).collect();
            match found.as_slice() {
                [one] => *one,
                [] => {
                    return Err(bad(format!(
                        "{origin}: no channel with a {} schema (cdr); it has {}",
                        SUPPORTED.join(" or "),
                        if channels.is_empty() { "no channels".into() } else { listing() }
                    )))
                }
                many => {
                    return Err(bad(format!(
                        "{origin}: several joint channels ({}); choose one with --topic",
                        many.iter().map(|c| c.topic.as_str()).collect::<Vec<_>>().join(", ")
                    )))
                }
            }
        }
    };
    let schema = channel.schema_name.clone().expect("supported channels have a schema");
    let topic = channel.topic.clone();
    let mut times = Vec::new();
    let mut q = Vec::new();
    if schema == RobotState::TYPE_NAME {
        let mut last_seq = None;
        for (_, s) in file.cdr_messages::<RobotState>(&topic).map_err(|e| bad(e.to_string()))? {
            // Lockstep robots republish a state while they wait: keep each seq once.
            if last_seq.is_some_and(|l| s.seq <= l) {
                continue;
            }
            last_seq = Some(s.seq);
            times.push(s.time);
            q.push(s.q);
        }
    } else {
        for (log_time, m) in file.cdr_messages::<JointState>(&topic).map_err(|e| bad(e.to_string()))? {
            let stamp = m.stamp_sec as f64 + m.stamp_nanosec as f64 * 1e-9;
            times.push(if m.stamp_sec == 0 && m.stamp_nanosec == 0 { log_time as f64 * 1e-9 } else { stamp });
            q.push(m.position);
        }
    }
    let table = Table { times, q }.check(&format!("{origin} channel {topic}"))?;
    Ok((table, topic, schema))
}

fn check_period(period: f64) -> Result<(), TeachError> {
    if period.is_finite() && (1e-5..=0.1).contains(&period) {
        Ok(())
    } else {
        Err(TeachError::BadRequest(format!(
            "resampling period {period} s; give 1e-5 .. 0.1 s (default 0.001)"
        )))
    }
}

/// A CSV file as a raw recording, resampled to `period`.
pub fn csv_recording(path: &Path, period: f64, topic: &str) -> Result<RawRecording, TeachError> {
    check_period(period)?;
    let origin = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read {origin}: {e}")))?;
    csv_text_recording(&text, &origin, period, topic)
}

/// [`csv_recording`] of a file's text; `origin` names it in errors and in the recording's source.
pub fn csv_text_recording(
    text: &str,
    origin: &str,
    period: f64,
    topic: &str,
) -> Result<RawRecording, TeachError> {
    check_period(period)?;
    let table = parse_csv(text, origin)?.resample(period)?;
    Ok(RawRecording {
        source: Source::Csv { file: origin.into(), period },
        topic: topic.into(),
        states: table.to_states(),
        warnings: vec![],
    })
}

/// An MCAP channel as a raw recording, resampled to `period`.
pub fn mcap_recording(
    path: &Path,
    channel: Option<&str>,
    period: f64,
    topic: &str,
) -> Result<RawRecording, TeachError> {
    check_period(period)?;
    let file = McapFile::open(path).map_err(|e| bad(e.to_string()))?;
    mcap_file_recording(&file, channel, period, topic)
}

/// [`mcap_recording`] of a file already opened.
pub fn mcap_file_recording(
    file: &McapFile,
    channel: Option<&str>,
    period: f64,
    topic: &str,
) -> Result<RawRecording, TeachError> {
    check_period(period)?;
    let (table, source_topic, schema) = read_mcap_file(file, channel)?;
    Ok(RawRecording {
        source: Source::Mcap { file: file.path().display().to_string(), topic: source_topic, schema, period },
        topic: topic.into(),
        states: table.resample(period)?.to_states(),
        warnings: vec![],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_with_header_comments_and_separators() {
        let t = parse_csv("# a recording\ntime,q1,q2\n0.0, 0.1, 0.2\n0.01;0.2;0.3\n0.02 0.3 0.4\n", "x.csv")
            .unwrap();
        assert_eq!(t.times, vec![0.0, 0.01, 0.02]);
        assert_eq!(t.q[2], vec![0.3, 0.4]);
        let r = t.resample(0.005).unwrap();
        assert_eq!(r.times.len(), 5);
        assert!((r.q[1][0] - 0.15).abs() < 1e-12);
        let s = r.to_states();
        assert!((s[2].qd[0] - 10.0).abs() < 1e-9);
    }

    /// Found by fuzzing: three lines spanning 30 300 s resampled at 1 ms asked for 30 million states and
    /// exhausted memory; the span of the times must not size the allocation.
    #[test]
    fn a_span_too_long_to_resample_is_an_error_not_an_allocation() {
        let t = parse_csv(" 3 3\n300 0\n30300 0 ", "x.csv").unwrap();
        let e = t.resample(DEFAULT_PERIOD).unwrap_err().to_string();
        assert!(e.contains("30297 s of 1 joints") && e.contains("5000000 joint positions"), "{e}");
        let t = parse_csv("0 1\n1e300 2\n", "x.csv").unwrap();
        assert!(t.resample(DEFAULT_PERIOD).is_err());
        let t = parse_csv("-1e308 1\n1e308 2\n", "x.csv").unwrap();
        assert!(t.resample(DEFAULT_PERIOD).is_err(), "a span that overflows to infinity");
        // Found by fuzzing: two lines of one joint spanning 3297 s, 3.3e6 positions (within their bound)
        // but as many states, each several vectors: over a gigabyte. Samples are bounded too.
        let t = parse_csv(" 3 3\n3300 0 ", "x.csv").unwrap();
        let e = t.resample(DEFAULT_PERIOD).unwrap_err().to_string();
        assert!(e.contains("3297 s of 1 joints") && e.contains("at most 714285 samples"), "{e}");
        // Within the bound: a minute of 7 joints.
        let t = parse_csv("0 0 0 0 0 0 0 0\n60 1 1 1 1 1 1 1\n", "x.csv").unwrap();
        assert_eq!(t.resample(DEFAULT_PERIOD).unwrap().times.len(), 60_001);
    }

    #[test]
    fn broken_csv_files_are_clear_errors() {
        let cases = [
            ("time,q1\n0,0.1\n0.1,abc\n", "x.csv:3: column 2 is \"abc\""),
            ("time,q1,q2\n0,0.1,0.2\n0.1,0.2\n", "x.csv:3: 2 columns, expected 3"),
            ("time,q1\n0,0.1\n0,0.2\n", "times must increase strictly"),
            ("time,q1\n0,0.1\n", "1 sample(s)"),
            ("", "0 sample(s)"),
            ("0\n1\n", "1 column(s)"),
            ("time,q1\n0,0.1\n0.1,inf\n", "non-finite"),
        ];
        for (text, expect) in cases {
            let e = parse_csv(text, "x.csv").unwrap_err().to_string();
            assert!(e.contains(expect), "{text:?}: {e}");
        }
    }

    #[test]
    fn joint_state_round_trips_through_cdr() {
        let m = JointState {
            stamp_sec: 12,
            stamp_nanosec: 5,
            frame_id: "base".into(),
            name: vec!["a".into(), "b".into()],
            position: vec![0.1, 0.2],
            velocity: vec![],
            effort: vec![1.0, 2.0],
        };
        let mut w = CdrWriter::new();
        let bytes = protocol::codec::encode_cdr(&m, &mut w).to_vec();
        assert_eq!(protocol::codec::decode_cdr::<JointState>(&bytes).unwrap(), m);
    }
}
