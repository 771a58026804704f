//! The run's live view: the control loop copies its newest [`TrackingSample`] here every period without
//! allocating or waiting (`try_lock`: if a reader holds the lock, that period is simply not shown), and a
//! publisher task outside the loop reads it at its own rate. So the loop never blocks on zenoh. The run's
//! stream to the database is fed from here too ([`Live::stream`]): whole chunks of rows handed to its
//! writer thread in preallocated buffers.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

use protocol::msg::executor::{RunSamples, TrackingSample};

use crate::recording::StreamFeed;

/// Shared between the control loop (writer) and the live publisher (reader).
pub struct Live {
    sample: Mutex<TrackingSample>,
    /// Incremented on every update, so a reader can tell new from already seen.
    updates: AtomicU64,
    /// Set by anyone to stop the run at the next period (recorded as aborted with the reason "cancelled").
    cancel: AtomicBool,
    /// The run's stream to the database, when it is recorded (only the control loop locks it).
    feed: Mutex<Option<StreamFeed>>,
}

impl Live {
    pub fn new(job: u64, dof: usize) -> Self {
        let mut sample = TrackingSample::zeroed(dof);
        sample.job = job;
        Self {
            sample: Mutex::new(sample),
            updates: AtomicU64::new(0),
            cancel: AtomicBool::new(false),
            feed: Mutex::new(None),
        }
    }

    /// Stream the run's rows to the database through `feed` (before the run starts).
    pub fn attach_stream(&self, feed: StreamFeed) {
        *self.feed.lock().unwrap_or_else(|p| p.into_inner()) = Some(feed);
    }

    /// The feed, taken back once the run has ended.
    pub fn detach_stream(&self) -> Option<StreamFeed> {
        self.feed.lock().unwrap_or_else(|p| p.into_inner()).take()
    }

    /// From the control loop after each row: hand whole chunks of `samples` not streamed yet to the
    /// writer (allocation-free, never waits: see [`StreamFeed::offer`]).
    pub fn stream(&self, samples: &RunSamples) {
        if let Ok(mut feed) = self.feed.try_lock() {
            if let Some(f) = feed.as_mut() {
                f.offer(samples);
            }
        }
    }

    /// Copy the newest period in (allocation-free: the vectors have the robot's dof already).
    #[allow(clippy::too_many_arguments)]
    pub fn update(
        &self,
        seq: u64,
        time: f64,
        duration: f64,
        q_desired: &[f64],
        q: &[f64],
        tau_commanded: &[f64],
        tau_ff: &[f64],
        e: f64,
    ) {
        if let Ok(mut s) = self.sample.try_lock() {
            if s.q.len() != q.len() {
                return; // never resize inside the loop
            }
            s.seq = seq;
            s.time = time;
            s.duration = duration;
            s.q_desired.copy_from_slice(q_desired);
            s.q.copy_from_slice(q);
            s.tau_commanded.copy_from_slice(tau_commanded);
            s.tau_ff.copy_from_slice(tau_ff);
            s.tracking_error = e;
            self.updates.fetch_add(1, Ordering::Release);
        }
    }

    /// The newest sample if it changed since `seen` updates; returns it with the new update count.
    pub fn newer_than(&self, seen: u64) -> Option<(TrackingSample, u64)> {
        let n = self.updates.load(Ordering::Acquire);
        if n == seen {
            return None;
        }
        self.sample.lock().ok().map(|s| (s.clone(), n))
    }

    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Release);
    }

    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Acquire)
    }
}
