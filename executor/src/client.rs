//! The executor's client: what the torque learner, the planner's tests and `reach` use to run movements.

use std::time::Duration;

use protocol::query::{get_json, QueryError};
use protocol::zenoh::Session;
use protocol::Keys;

use crate::api::{leaf, schema, RunJob, RunRequest};

/// A handle on the executor process of one robot.
#[derive(Clone)]
pub struct ExecutorClient {
    session: Session,
    keys: Keys,
    /// Timeout of each query (a run itself is a job and never waits on one query).
    pub timeout: Duration,
}

impl ExecutorClient {
    pub fn new(session: &Session, keys: &Keys) -> Self {
        Self { session: session.clone(), keys: keys.clone(), timeout: Duration::from_secs(10) }
    }

    /// Start a run; the reply is the job (status `running`) or why it cannot start.
    pub async fn start(&self, req: &RunRequest) -> Result<RunJob, QueryError> {
        get_json(
            &self.session,
            &self.keys.executor(leaf::RUN),
            Some((schema::RUN_REQUEST, req)),
            self.timeout,
        )
        .await
    }

    /// A job's state; `samples` adds every period once it is done.
    pub async fn status(&self, job: u64, samples: bool) -> Result<RunJob, QueryError> {
        let mut sel = format!("{}?job={job}", self.keys.executor(leaf::STATUS));
        if samples {
            sel.push_str(";samples=true");
        }
        get_json::<(), _>(&self.session, &sel, None, self.timeout).await
    }

    pub async fn cancel(&self, job: u64) -> Result<RunJob, QueryError> {
        let sel = format!("{}?job={job}", self.keys.executor(leaf::CANCEL));
        get_json::<(), _>(&self.session, &sel, None, self.timeout).await
    }

    /// Start a run and wait until it is done (polling every 50 ms, at most `limit`); with `samples`, the
    /// final reply carries every period.
    pub async fn run(&self, req: &RunRequest, samples: bool, limit: Duration) -> Result<RunJob, QueryError> {
        let job = self.start(req).await?;
        let deadline = tokio::time::Instant::now() + limit;
        loop {
            let s = self.status(job.job, false).await?;
            if s.status.is_done() {
                return if samples { self.status(job.job, true).await } else { Ok(s) };
            }
            if tokio::time::Instant::now() >= deadline {
                let _ = self.cancel(job.job).await;
                return Err(QueryError::NoReply {
                    key: format!("executor job {} (still running)", job.job),
                    timeout: limit,
                });
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    }
}
