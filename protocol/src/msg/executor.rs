//! The executor's stream: one [`TrackingSample`] per control period of a run, published live (decimated)
//! on `reach/executor/{robot}/tracking` and written, every period, to the run's MCAP recording.

use crate::codec::{CdrMessage, CdrReader, CdrWriter};
use crate::error::ProtocolError;

/// One control period of a run: what was asked, what the arm did, the torques, and e(t) of eq. 20.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrackingSample {
    /// The executor's job id of the run.
    pub job: u64,
    /// The robot state seq this row belongs to.
    pub seq: u64,
    /// Time since the movement started [s].
    pub time: f64,
    /// Movement duration κ τ_dmp [s] (progress = time / duration).
    pub duration: f64,
    /// q_d [rad].
    pub q_desired: Vec<f64>,
    /// Measured q [rad].
    pub q: Vec<f64>,
    /// The torque the robot's impedance law commanded in the period that ended at this state [N·m].
    pub tau_commanded: Vec<f64>,
    /// The feed-forward torque sent with this period's command [N·m] (zero without feed-forward).
    pub tau_ff: Vec<f64>,
    /// e(t) = Σ_j (q_j − q_d,j)² (eq. 20) [rad²].
    pub tracking_error: f64,
}

impl TrackingSample {
    pub fn zeroed(dof: usize) -> Self {
        Self {
            q_desired: vec![0.0; dof],
            q: vec![0.0; dof],
            tau_commanded: vec![0.0; dof],
            tau_ff: vec![0.0; dof],
            ..Self::default()
        }
    }
}

impl CdrMessage for TrackingSample {
    const TYPE_NAME: &'static str = "reach_msgs/msg/TrackingSample";
    const SCHEMA: &'static str = "\
# one control period of an executor run
uint64 job                # executor job id
uint64 seq                # robot state seq
float64 time              # s since the movement started
float64 duration          # s, the movement's duration (kappa * tau_dmp)
float64[] q_desired       # rad
float64[] q               # rad, measured
float64[] tau_commanded   # N.m, the robot's impedance law in the period that ended at this state
float64[] tau_ff          # N.m, feed-forward sent with this period's command
float64 tracking_error    # rad^2, e(t) of eq. 20
";
    fn write_fields(&self, w: &mut CdrWriter) {
        w.u64(self.job);
        w.u64(self.seq);
        w.f64(self.time);
        w.f64(self.duration);
        w.f64_seq(&self.q_desired);
        w.f64_seq(&self.q);
        w.f64_seq(&self.tau_commanded);
        w.f64_seq(&self.tau_ff);
        w.f64(self.tracking_error);
    }
    fn read_fields(&mut self, r: &mut CdrReader<'_>) -> Result<(), ProtocolError> {
        self.job = r.u64("job")?;
        self.seq = r.u64("seq")?;
        self.time = r.f64("time")?;
        self.duration = r.f64("duration")?;
        r.f64_seq_into("q_desired", &mut self.q_desired)?;
        r.f64_seq_into("q", &mut self.q)?;
        r.f64_seq_into("tau_commanded", &mut self.tau_commanded)?;
        r.f64_seq_into("tau_ff", &mut self.tau_ff)?;
        self.tracking_error = r.f64("tracking_error")?;
        let n = self.q.len();
        for (name, len) in [
            ("q_desired", self.q_desired.len()),
            ("tau_commanded", self.tau_commanded.len()),
            ("tau_ff", self.tau_ff.len()),
        ] {
            if len != n {
                return Err(ProtocolError::invalid(
                    Self::TYPE_NAME,
                    format!("`{name}` has {len} entries, `q` has {n}"),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::{decode_cdr, encode_cdr};

    #[test]
    fn round_trips_and_refuses_ragged_rows() {
        let mut s = TrackingSample::zeroed(3);
        s.job = 4;
        s.seq = 99;
        s.time = 0.25;
        s.duration = 2.0;
        s.q = vec![0.1, 0.2, 0.3];
        s.tracking_error = 1e-4;
        let mut w = CdrWriter::new();
        let bytes = encode_cdr(&s, &mut w).to_vec();
        assert_eq!(decode_cdr::<TrackingSample>(&bytes).unwrap(), s);
        s.tau_ff.pop();
        let bytes = encode_cdr(&s, &mut w).to_vec();
        let err = decode_cdr::<TrackingSample>(&bytes).unwrap_err().to_string();
        assert!(err.contains("tau_ff"), "{err}");
    }
}
