//! Real-time loops for the processes on the control path (the robot, its bridge, the executor): their
//! scheduling, timers, the resynchronisation rule and the latency histogram they report with.
//!
//! Scheduling: every thread
//! of the process under `SCHED_FIFO`, as the control processes of a real robot run (a KUKA FRI client, a
//! ros2_control node).
//!
//! Why the whole process and not only its control thread: half of each period's path runs on zenoh's
//! own threads (the state leaves through the robot's transmit thread and reaches the executor's run
//! thread through its receive thread, and the command back the same way). A normal-priority thread woken
//! on a busy core waits for the running thread's time slice; a `SCHED_FIFO` thread preempts it. The
//! policy is set on the main thread before any other exists, so every thread the process creates later
//! (tokio's workers, zenoh's runtimes, the control threads) inherits it.
//!
//! On a loaded 2-core machine this roughly halves the periods a two-process loop misses (a bare echo and
//! reach alike: docs/BENCHMARKS.md, "The control loop in real time").

use std::time::Duration;

/// The flag of the processes that can run under real-time scheduling.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct RealtimeArgs {
    /// Run every thread of this process under SCHED_FIFO at this priority (1-99), as a real robot's
    /// control processes run. Needs root, CAP_SYS_NICE or `ulimit -r` ≥ N; without them the process
    /// warns and runs at normal priority. Only for the wall clock: lockstep needs no deadline.
    #[arg(long, value_name = "1-99", value_parser = clap::value_parser!(u8).range(1..=99))]
    pub rt_priority: Option<u8>,
}

/// How the calling thread is scheduled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "policy", content = "priority", rename_all = "snake_case")]
pub enum Scheduling {
    /// The kernel's default time sharing (`SCHED_OTHER`, or anything else that is not `SCHED_FIFO`).
    Normal,
    /// `SCHED_FIFO` at this priority.
    Fifo(u8),
}

impl std::fmt::Display for Scheduling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Normal => f.write_str("normal priority"),
            Self::Fifo(p) => write!(f, "SCHED_FIFO priority {p}"),
        }
    }
}

/// Put the calling thread (and every thread or process it creates afterwards) under `SCHED_FIFO` at
/// `priority` (1-99).
#[cfg(target_os = "linux")]
pub fn set_fifo_priority(priority: u8) -> std::io::Result<()> {
    if !(1..=99).contains(&priority) {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidInput,
            format!("SCHED_FIFO priorities are 1-99, not {priority}"),
        ));
    }
    let param = libc::sched_param { sched_priority: i32::from(priority) };
    // SAFETY: pid 0 is the calling thread; `param` is a valid sched_param for the duration of the call.
    if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
        Ok(())
    } else {
        Err(std::io::Error::last_os_error())
    }
}

#[cfg(not(target_os = "linux"))]
pub fn set_fifo_priority(_priority: u8) -> std::io::Result<()> {
    Err(std::io::Error::new(std::io::ErrorKind::Unsupported, "SCHED_FIFO is set only on Linux"))
}

/// How the calling thread is scheduled now.
#[cfg(target_os = "linux")]
pub fn current() -> Scheduling {
    // SAFETY: both calls only read the calling thread's (pid 0) scheduling into `param`.
    unsafe {
        if libc::sched_getscheduler(0) != libc::SCHED_FIFO {
            return Scheduling::Normal;
        }
        let mut param = libc::sched_param { sched_priority: 0 };
        if libc::sched_getparam(0, &mut param) != 0 {
            return Scheduling::Normal;
        }
        Scheduling::Fifo(param.sched_priority.clamp(1, 99) as u8)
    }
}

#[cfg(not(target_os = "linux"))]
pub fn current() -> Scheduling {
    Scheduling::Normal
}

impl RealtimeArgs {
    /// Apply `--rt-priority` to the calling thread; call it first in `main`, before the tokio runtime or
    /// any other thread exists, so that they all inherit it. A refusal (no permission) is a warning, not
    /// an error: the process runs, at normal priority. Returns the scheduling in effect.
    pub fn apply(&self) -> Scheduling {
        if let Some(p) = self.rt_priority {
            if let Err(e) = set_fifo_priority(p) {
                tracing::warn!(
                    "could not run under SCHED_FIFO priority {p}: {e} (needs root, CAP_SYS_NICE or `ulimit -r {p}`); running at normal priority"
                );
            }
        }
        let now = current();
        if self.rt_priority.is_some() {
            tracing::info!("scheduling: {now}");
        }
        now
    }
}

/// Command latencies in 10 µs buckets up to 10 ms (and an exact maximum): recording is allocation-free,
/// so it can run inside the control loop.
#[derive(Clone, Debug)]
pub struct LatencyHistogram {
    buckets: Box<[u64; LATENCY_BUCKETS]>,
    count: u64,
    max: Duration,
}

const LATENCY_BUCKETS: usize = 1000;
const LATENCY_BUCKET_US: f64 = 10.0;

impl Default for LatencyHistogram {
    fn default() -> Self {
        Self { buckets: Box::new([0; LATENCY_BUCKETS]), count: 0, max: Duration::ZERO }
    }
}

impl LatencyHistogram {
    pub fn record(&mut self, d: Duration) {
        let b = ((d.as_secs_f64() * 1e6 / LATENCY_BUCKET_US) as usize).min(LATENCY_BUCKETS - 1);
        self.buckets[b] += 1;
        self.count += 1;
        self.max = self.max.max(d);
    }

    /// p50, p99 (upper edge of their bucket, capped at the maximum) and the maximum; `None` when empty.
    pub fn summary(&self) -> Option<crate::msg::robot::LatencySummary> {
        if self.count == 0 {
            return None;
        }
        let max_us = self.max.as_secs_f64() * 1e6;
        let quantile = |q: f64| {
            let rank = (q * self.count as f64).ceil().max(1.0) as u64;
            let mut seen = 0;
            for (i, &n) in self.buckets.iter().enumerate() {
                seen += n;
                if seen >= rank {
                    return ((i + 1) as f64 * LATENCY_BUCKET_US).min(max_us);
                }
            }
            max_us
        };
        Some(crate::msg::robot::LatencySummary {
            count: self.count,
            p50_us: quantile(0.5),
            p99_us: quantile(0.99),
            max_us,
        })
    }
}

/// How many periods a real-time loop may fall behind before it restarts its schedule from now instead of
/// bursting through the missed periods (after a stall: the machine suspended, a stolen vCPU).
pub const RESYNC_AFTER_PERIODS: u32 = 10;

/// Let this thread's timed waits end when asked, not up to 50 µs later (Linux's default timer slack for a
/// normal thread, which lets the kernel batch wake-ups). The real-time loop sleeps until each period ends;
/// the client's window for a command runs from the loop's wake-up that published the state to its next
/// wake-up, so the variation of its lateness from one period to the next (up to the slack) is taken
/// from, or added to, that window at random. With a slack of 1 ns the loop's median wake-up lateness is a
/// fraction of the default's 50 µs (the robot reports it: `wake_lateness` of its mode status).
#[cfg(target_os = "linux")]
pub fn precise_timers() {
    // SAFETY: PR_SET_TIMERSLACK takes a plain integer and affects only the calling thread.
    let r = unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong, 0, 0, 0) };
    if r != 0 {
        tracing::warn!("could not set this thread's timer slack: {}", std::io::Error::last_os_error());
    }
}

#[cfg(not(target_os = "linux"))]
pub fn precise_timers() {}

#[cfg(test)]
mod tests {
    use super::*;

    /// In a thread of its own (the test harness's threads keep their scheduling): asking for FIFO either
    /// takes effect, at the priority asked and inherited by a thread spawned afterwards, or is refused
    /// with the OS's error and leaves normal scheduling.
    #[cfg(target_os = "linux")]
    #[test]
    fn fifo_is_taken_and_inherited_or_refused_cleanly() {
        std::thread::spawn(|| {
            let before = current();
            match set_fifo_priority(3) {
                Ok(()) => {
                    assert_eq!(current(), Scheduling::Fifo(3));
                    let child = std::thread::spawn(current).join().unwrap();
                    assert_eq!(child, Scheduling::Fifo(3), "threads created later inherit the policy");
                }
                Err(e) => {
                    assert_eq!(e.kind(), std::io::ErrorKind::PermissionDenied, "{e}");
                    assert_eq!(current(), before);
                }
            }
        })
        .join()
        .unwrap();
    }

    #[test]
    fn priorities_outside_1_to_99_are_refused() {
        for p in [0, 100, 255] {
            let e = set_fifo_priority(p).unwrap_err();
            assert!(e.kind() != std::io::ErrorKind::PermissionDenied, "{p}: {e}");
        }
    }

    #[test]
    fn the_flag_accepts_1_to_99_only() {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            rt: RealtimeArgs,
        }
        assert_eq!(Cli::try_parse_from(["x"]).unwrap().rt.rt_priority, None);
        assert_eq!(Cli::try_parse_from(["x", "--rt-priority", "50"]).unwrap().rt.rt_priority, Some(50));
        for bad in ["0", "100", "-1", "high"] {
            assert!(Cli::try_parse_from(["x", "--rt-priority", bad]).is_err(), "{bad} accepted");
        }
    }

    #[test]
    fn latency_percentiles_come_from_the_buckets_and_the_maximum_is_exact() {
        let mut h = LatencyHistogram::default();
        assert!(h.summary().is_none());
        for us in 1..=100u64 {
            h.record(Duration::from_micros(us * 3)); // 3 µs … 300 µs, uniform
        }
        h.record(Duration::from_millis(25)); // beyond the last bucket
        let s = h.summary().unwrap();
        assert_eq!(s.count, 101);
        assert_eq!(s.p50_us, 160.0); // the 51st value, 153 µs, lies in the 150-160 µs bucket
        assert_eq!(s.p99_us, 310.0); // the 100th value, 300 µs, opens the 300-310 µs bucket
        assert_eq!(s.max_us, 25_000.0);
    }
}
