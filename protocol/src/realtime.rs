//! Real-time scheduling for the processes on the control path (the robot and the executor): every thread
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
//! Measured (docs/BENCHMARKS.md, "Real-time priority"), 60 s at 1 kHz on the 2-core VM in quiet minutes:
//! a bare two-process echo (`plant-sim host-floor`) misses 0.075-0.115 % of its periods at normal priority
//! and 0.010-0.015 % under `SCHED_FIFO`; plant-sim with the executor 0.29-0.38 % and 0.17-0.27 %.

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
}
