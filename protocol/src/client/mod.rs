//! The client of every stage: what another process (a stage, `reach`, a test) uses to talk to it over
//! zenoh. Each wraps the stage's keys and message types of [`crate::msg`]; the asynchronous ones share
//! [`crate::query`]'s request/reply and its error convention, and jobs (runs, learning, builds) are started,
//! polled and cancelled, never awaited on one long query.

pub mod db;
pub mod executor;
pub mod human;
pub mod learner;
pub mod planner;
pub mod robot;
pub mod teach;

pub use db::DbClient;
pub use executor::ExecutorClient;
pub use human::HumanClient;
pub use learner::LearnerClient;
pub use planner::PlannerClient;
pub use robot::RobotClient;
pub use teach::TeachClient;

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use crate::query::QueryError;

/// A flag that is never set, for waits nobody cancels.
pub(crate) static NEVER: AtomicBool = AtomicBool::new(false);

/// Poll `status` every 50 ms until `done` says the job ended (`done` sees every status, so it may also
/// report progress). When `cancelled` is set, `cancel` runs once and the wait goes on until the job
/// reports that it stopped; when `limit` passes, `cancel` runs (if it has not) and the error names `what`.
pub(crate) async fn wait_for_job<J, S, SF, C, CF>(
    what: String,
    limit: Duration,
    cancelled: &AtomicBool,
    mut status: S,
    mut done: impl FnMut(&J) -> bool,
    mut cancel: C,
) -> Result<J, QueryError>
where
    S: FnMut() -> SF,
    SF: std::future::Future<Output = Result<J, QueryError>>,
    C: FnMut() -> CF,
    CF: std::future::Future<Output = ()>,
{
    let deadline = tokio::time::Instant::now() + limit;
    let mut cancel_sent = false;
    loop {
        let s = status().await?;
        if done(&s) {
            return Ok(s);
        }
        if cancelled.load(Ordering::Relaxed) && !cancel_sent {
            cancel().await;
            cancel_sent = true;
        }
        if tokio::time::Instant::now() >= deadline {
            if !cancel_sent {
                cancel().await;
            }
            return Err(QueryError::Timeout { key: format!("{what} (still running)"), timeout: limit });
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}
