//! A run's recordings:
//! - its MCAP file, written at the end: every period as a `reach_msgs/msg/TrackingSample` on the
//!   executor's tracking topic (the same message the live stream carries), and a `run` metadata record
//!   (CMP, controller, κ, gains, outcome, Table I sums). Foxglove and the Python `mcap` package read it
//!   with no code of ours;
//! - its stream to the database while it runs ([`RunStreamWriter`]), so that a run whose executor dies is
//!   still stored, as aborted, with its samples up to a bounded tail.

use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender};
use std::sync::Arc;
use std::time::{Duration, Instant};

use protocol::client::DbClient;
use protocol::msg::db::{RunBegin, RunChunk, STREAM_HEARTBEAT};
use protocol::msg::executor::{RunOutcome, RunSamples, TrackingSample};
use protocol::recording::{McapWriter, RecordingError};

use crate::run::RunResult;

/// Write `result` of job `job` to `path`; `topic` is the executor's tracking key; `start_unix_ns` is when
/// the movement started (log times are that plus each row's time).
pub fn write_run(
    path: &Path,
    topic: &str,
    job: u64,
    cmp: &str,
    result: &RunResult,
    gains_json: &str,
    start_unix_ns: u64,
) -> Result<usize, RecordingError> {
    let mut w = McapWriter::create(path)?;
    let channel = w.add_cdr_channel::<TrackingSample>(topic)?;
    let s = &result.samples;
    let duration = s.time.last().copied().unwrap_or(0.0);
    let mut row = TrackingSample::zeroed(s.dof);
    row.job = job;
    row.duration = duration;
    for k in 0..s.len() {
        row.seq = s.seq[k];
        row.time = s.time[k];
        row.q_desired.copy_from_slice(s.row(&s.q_desired, k));
        row.q.copy_from_slice(s.row(&s.q, k));
        row.tau_commanded.copy_from_slice(s.row(&s.tau_commanded, k));
        row.tau_ff.copy_from_slice(s.row(&s.tau_ff, k));
        row.tracking_error = s.tracking_error[k];
        let t = start_unix_ns + (s.time[k] * 1e9).round() as u64;
        w.write_cdr(channel, &row, t, t)?;
    }
    let outcome = match &result.outcome {
        RunOutcome::Completed => "completed".to_string(),
        RunOutcome::Aborted(r) => format!("aborted: {r}"),
    };
    let kappa = result.time_scale.to_string();
    let (sum_mean, sum_std) = (result.tracking.sum_mean.to_string(), result.tracking.sum_std.to_string());
    let job = job.to_string();
    w.write_metadata(
        "run",
        [
            ("job", job.as_str()),
            ("cmp", cmp),
            ("controller", result.controller.as_str()),
            ("kappa", kappa.as_str()),
            ("gains", gains_json),
            ("outcome", outcome.as_str()),
            ("sum_mean_1e-5_rad2", sum_mean.as_str()),
            ("sum_std_1e-5_rad2", sum_std.as_str()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect(),
    )?;
    w.finish()?;
    Ok(s.len())
}

/// Seconds of samples the control loop hands to the database writer at a time.
pub const STREAM_CHUNK_S: f64 = 0.1;
/// Buffers between the loop and the writer: the writer may fall this many chunks behind (0.4 s) before
/// the loop holds rows back (it never waits, allocates or drops a row for it: held rows go in a later
/// chunk).
pub const STREAM_BUFFERS: usize = 4;
/// Timeout of the writer's queries to the database: a stopped or gone database costs the writer this, never
/// the loop.
pub const STREAM_QUERY_TIMEOUT: Duration = Duration::from_secs(2);

/// The control loop's end of a run's stream to the database: [`StreamFeed::offer`] hands every full chunk
/// of rows not yet handed over to the writer thread, in preallocated buffers it gets back empty.
pub struct StreamFeed {
    full: SyncSender<RunSamples>,
    free: Receiver<RunSamples>,
    /// Rows of the run handed over so far.
    streamed: usize,
    chunk_rows: usize,
    closed: bool,
}

impl StreamFeed {
    /// From the loop, after each row: hand over rows `streamed..` a chunk at a time while a chunk's worth
    /// waits and an empty buffer is there. Allocation-free and never waits (`try_recv`, `try_send` on
    /// bounded channels holding preallocated buffers).
    pub fn offer(&mut self, samples: &RunSamples) {
        while !self.closed && samples.len() - self.streamed >= self.chunk_rows {
            let Ok(mut buf) = self.free.try_recv() else { return };
            let end = self.streamed + self.chunk_rows;
            buf.extend_from(samples, self.streamed..end);
            if self.full.try_send(buf).is_err() {
                self.closed = true; // the writer is gone: nothing more to hand over
                return;
            }
            self.streamed = end;
        }
    }

    /// Rows handed over so far.
    pub fn streamed(&self) -> usize {
        self.streamed
    }
}

/// The writer's end: full buffers in, empty ones back.
pub struct StreamBuffers {
    full: Receiver<RunSamples>,
    free: SyncSender<RunSamples>,
}

impl StreamBuffers {
    /// Move the rows of every full buffer waiting (the first waited for up to `wait`) onto `pending`, and
    /// give the buffers back; false once the loop's end is gone and nothing is left.
    pub fn drain_into(&self, pending: &mut RunSamples, wait: Duration) -> bool {
        let mut first = match self.full.recv_timeout(wait) {
            Ok(b) => Some(b),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => return false,
        };
        while let Some(mut buf) = first.take().or_else(|| self.full.try_recv().ok()) {
            pending.extend_from(&buf, 0..buf.len());
            buf.clear();
            let _ = self.free.try_send(buf);
        }
        true
    }
}

/// The two ends of a run's stream, with [`STREAM_BUFFERS`] buffers of `chunk_rows` rows of `dof` joints.
pub fn stream_channel(dof: usize, chunk_rows: usize) -> (StreamFeed, StreamBuffers) {
    let chunk_rows = chunk_rows.max(1);
    let (full_tx, full_rx) = sync_channel(STREAM_BUFFERS);
    let (free_tx, free_rx) = sync_channel(STREAM_BUFFERS);
    for _ in 0..STREAM_BUFFERS {
        free_tx.send(RunSamples::with_capacity(dof, chunk_rows)).expect("the receiver is here");
    }
    (
        StreamFeed { full: full_tx, free: free_rx, streamed: 0, chunk_rows, closed: false },
        StreamBuffers { full: full_rx, free: free_tx },
    )
}

/// A run's stream to the database, written by a thread of its own (outside the control loop): it opens the
/// stream with the movement's first rows (`run/begin`, retried until the database answers), sends the rows the loop hands over as they
/// come (`run/chunk`; rows not acknowledged are sent again with the next ones) and a heartbeat every
/// [`STREAM_HEARTBEAT`] when there are none. If the executor dies, the database stores the run as
/// aborted with every acknowledged row: what is lost is at most the rows the loop has not handed over yet
/// (< [`STREAM_CHUNK_S`]) plus those in flight — ≤ 0.5 s of samples while the database acknowledges a
/// chunk within 0.3 s.
pub struct RunStreamWriter {
    stop: Arc<AtomicBool>,
    thread: std::thread::JoinHandle<WriterEnd>,
}

/// What the writer thread ended with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriterEnd {
    /// The stream, if the database opened it.
    pub stream: Option<i64>,
    /// Rows the database acknowledged.
    pub acknowledged: u64,
}

impl RunStreamWriter {
    /// Start the writer of the run `begin` describes for a robot of control period `period` [s]; the feed
    /// goes to the control loop.
    pub fn start(db: &DbClient, begin: RunBegin, period: f64) -> std::io::Result<(Self, StreamFeed)> {
        let chunk_rows = (STREAM_CHUNK_S / period.max(1e-6)).ceil() as usize;
        let (feed, buffers) = stream_channel(begin.dof, chunk_rows);
        let mut db = db.clone();
        db.timeout = STREAM_QUERY_TIMEOUT;
        let stop = Arc::new(AtomicBool::new(false));
        let flag = stop.clone();
        let thread = std::thread::Builder::new()
            .name("executor-run-stream".into())
            .spawn(move || write_stream(&db, &begin, &buffers, &flag))?;
        Ok((Self { stop, thread }, feed))
    }

    /// Stop the writer (after at most one query's timeout) and say what it did. The rows it had not sent
    /// are not needed: the run is stored whole with the stream's id (`run/finish`).
    pub fn finish(self) -> WriterEnd {
        self.stop.store(true, Ordering::Release);
        self.thread.join().unwrap_or(WriterEnd { stream: None, acknowledged: 0 })
    }
}

fn write_stream(db: &DbClient, begin: &RunBegin, buffers: &StreamBuffers, stop: &AtomicBool) -> WriterEnd {
    let mut end = WriterEnd { stream: None, acknowledged: 0 };
    let mut pending = RunSamples::with_capacity(begin.dof, 0);
    let mut last_sent: Option<Instant> = None;
    let mut last_warning: Option<Instant> = None;
    let mut warn = |what: String| {
        if last_warning.is_none_or(|t| t.elapsed() >= Duration::from_secs(5)) {
            tracing::warn!("run stream to the database: {what}");
            last_warning = Some(Instant::now());
        }
    };
    let mut closed = false;
    loop {
        let more = buffers.drain_into(&mut pending, Duration::from_millis(20));
        if stop.load(Ordering::Acquire) {
            return end;
        }
        if closed {
            if !more {
                std::thread::sleep(Duration::from_millis(20));
            }
            continue;
        }
        let due = last_sent.is_none_or(|t| t.elapsed() >= STREAM_HEARTBEAT);
        // Opened with the first rows: a run that never reaches its movement (refused, cancelled on the way
        // to its start) is stored at its end as before, or not at all.
        let Some(stream) = end.stream else {
            if due && !pending.is_empty() {
                last_sent = Some(Instant::now());
                match db.begin_run_blocking(begin) {
                    Ok(s) => end.stream = Some(s.stream),
                    Err(e) => warn(format!("cannot open the run's stream yet ({e}); retrying")),
                }
            }
            continue;
        };
        if pending.is_empty() && !due {
            continue;
        }
        let chunk = RunChunk { stream, first_row: end.acknowledged, samples: std::mem::take(&mut pending) };
        last_sent = Some(Instant::now());
        match db.run_chunk_blocking(&chunk) {
            Ok(ack) => {
                let held = ack.rows.saturating_sub(end.acknowledged).min(chunk.samples.len() as u64) as usize;
                end.acknowledged += held as u64;
                pending = RunSamples::with_capacity(begin.dof, chunk.samples.len() - held);
                pending.extend_from(&chunk.samples, held..chunk.samples.len());
            }
            Err(e) if e.kind() == protocol::msg::kind::CONFLICT => {
                // The database took the executor for lost and stored the run; `run/finish` replaces it.
                warn(format!("the database closed the run's stream: {e}"));
                closed = true;
            }
            Err(e) => {
                warn(format!("a chunk was not acknowledged ({e}); sending it again with the next rows"));
                pending = chunk.samples;
            }
        }
    }
}
