//! `torque-learner run`: learning jobs on `reach/learner/{robot}/{learn,status,cancel}`, one at a time
//! (the learner drives the one robot through the executor), each on its own task: `learn` checks the
//! request and replies with the job at once, `status` reports how many κ are done, `cancel` stops the
//! C_high run under way at the executor. Finished jobs stay in memory for `status`.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use protocol::client::{DbClient, ExecutorClient};
use protocol::msg::learner::{leaf, schema, LearnJob, LearnRequest};
use protocol::msg::{kind, ErrorReply, JobStatus};
use protocol::query::{query_body, reply_result};
use protocol::session::declare_alive;
use protocol::zenoh::query::Query;
use protocol::zenoh::Session;
use protocol::Keys;

use crate::kept_runs::KeptRuns;
use crate::learn::{check_request, learn, LearnError};

/// Finished jobs kept for `status` (oldest dropped first).
const KEEP_JOBS: usize = 256;

struct Entry {
    job: LearnJob,
    cancelled: Arc<AtomicBool>,
}

struct Learner {
    executor: ExecutorClient,
    db: DbClient,
    /// C_high runs for `reuse_runs`.
    kept: KeptRuns,
    jobs: Mutex<BTreeMap<u64, Entry>>,
    /// The job learning now.
    current: Mutex<Option<u64>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|p| p.into_inner())
}

impl Learner {
    fn start(self: &Arc<Self>, req: LearnRequest) -> Result<LearnJob, ErrorReply> {
        check_request(&req).map_err(|e| ErrorReply::new(e.kind(), e.to_string()))?;
        let mut current = lock(&self.current);
        if let Some(j) = *current {
            return Err(ErrorReply::new(
                kind::BUSY,
                format!("learning job {j} is running; wait for it or cancel it (reach/learner/<robot>/cancel?job={j})"),
            ));
        }
        let mut jobs = lock(&self.jobs);
        let id = jobs.keys().next_back().map_or(1, |k| k + 1);
        let job = LearnJob {
            job: id,
            status: JobStatus::Running,
            cmp: req.cmp.clone(),
            kappas: req.kappas.clone(),
            progress: 0,
            current_kappa: None,
            learned: Vec::new(),
            report: None,
            error: None,
        };
        let cancelled = Arc::new(AtomicBool::new(false));
        jobs.insert(id, Entry { job: job.clone(), cancelled: cancelled.clone() });
        while jobs.len() > KEEP_JOBS {
            jobs.pop_first();
        }
        *current = Some(id);
        let this = self.clone();
        tokio::spawn(async move { this.run(id, req, cancelled).await });
        Ok(job)
    }

    fn update(&self, id: u64, f: impl FnOnce(&mut LearnJob)) {
        if let Some(e) = lock(&self.jobs).get_mut(&id) {
            f(&mut e.job);
        }
    }

    async fn run(self: Arc<Self>, id: u64, req: LearnRequest, cancelled: Arc<AtomicBool>) {
        let result = learn(&self.executor, &self.db, &self.kept, &req, &cancelled, |kappa, done| {
            self.update(id, |j| match done {
                None => j.current_kappa = Some(kappa),
                Some(report) => {
                    j.learned.push(report.clone());
                    j.progress = j.learned.len();
                    j.current_kappa = None;
                }
            })
        })
        .await;
        self.update(id, |j| {
            j.current_kappa = None;
            match result {
                Ok(report) => {
                    j.status = JobStatus::Completed;
                    j.report = Some(report);
                }
                Err(e @ LearnError::Cancelled { .. }) => {
                    j.status = JobStatus::Aborted;
                    j.error = Some(e.to_string());
                }
                Err(e) => {
                    tracing::warn!("learning job {id} ({}) failed: {e}", j.cmp);
                    j.status = JobStatus::Failed;
                    j.error = Some(e.to_string());
                }
            }
        });
        *lock(&self.current) = None;
    }

    fn job_param(&self, query: &Query) -> Result<u64, ErrorReply> {
        match query.parameters().get("job") {
            Some(v) => v.parse().map_err(|_| {
                ErrorReply::new(kind::BAD_REQUEST, format!("job = {v:?}: expected a job number"))
            }),
            None => lock(&self.jobs)
                .keys()
                .next_back()
                .copied()
                .ok_or_else(|| ErrorReply::new(kind::UNKNOWN_ID, "no learning job has been started yet")),
        }
    }

    fn status(&self, query: &Query) -> Result<LearnJob, ErrorReply> {
        let id = self.job_param(query)?;
        lock(&self.jobs).get(&id).map(|e| e.job.clone()).ok_or_else(|| unknown_job(id))
    }

    fn cancel(&self, query: &Query) -> Result<LearnJob, ErrorReply> {
        let id = self.job_param(query)?;
        let jobs = lock(&self.jobs);
        let e = jobs.get(&id).ok_or_else(|| unknown_job(id))?;
        e.cancelled.store(true, Ordering::Relaxed);
        Ok(e.job.clone())
    }
}

fn unknown_job(id: u64) -> ErrorReply {
    ErrorReply::new(
        kind::UNKNOWN_ID,
        format!("no learning job {id} (jobs are kept in memory while the learner runs)"),
    )
}

/// Serve `reach/learner/{robot}/**` until `shutdown` resolves; a job in progress is cancelled.
pub async fn serve(
    session: Session,
    keys: Keys,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let learner = Arc::new(Learner {
        executor: ExecutorClient::new(&session, &keys),
        db: DbClient::new(&session, &keys),
        kept: KeptRuns::default(),
        jobs: Mutex::new(BTreeMap::new()),
        current: Mutex::new(None),
    });
    let declare = |l: &str| {
        let key = keys.learner(l);
        let session = session.clone();
        async move { session.declare_queryable(&key).await.map_err(|e| anyhow::anyhow!("declare {key}: {e}")) }
    };
    let (learn_q, status_q, cancel_q) =
        (declare(leaf::LEARN).await?, declare(leaf::STATUS).await?, declare(leaf::CANCEL).await?);
    let _alive = declare_alive(&session, &keys, "torque-learner", keys.robot()).await?;
    tracing::info!("torque learner serving {}", keys.learner("**"));
    let l = learner.clone();
    let learn_task = tokio::spawn(async move {
        while let Ok(query) = learn_q.recv_async().await {
            let r = match query_body::<LearnRequest>(&query, "LearnRequest") {
                Ok(req) if req.cmp.is_empty() => Err(ErrorReply::new(
                    kind::BAD_REQUEST,
                    "learn needs a body {\"cmp\": \"<name>\", \"kappas\": [1, 2, 3]}",
                )),
                Ok(req) => l.start(req),
                Err(e) => Err(e),
            };
            reply_result(&query, schema::LEARN_JOB, r).await;
        }
    });
    let l = learner.clone();
    let status_task = tokio::spawn(async move {
        while let Ok(query) = status_q.recv_async().await {
            reply_result(&query, schema::LEARN_JOB, l.status(&query)).await;
        }
    });
    let l = learner.clone();
    let cancel_task = tokio::spawn(async move {
        while let Ok(query) = cancel_q.recv_async().await {
            reply_result(&query, schema::LEARN_JOB, l.cancel(&query)).await;
        }
    });
    shutdown.await;
    for t in [learn_task, status_task, cancel_task] {
        t.abort();
    }
    let running = *lock(&learner.current);
    if let Some(id) = running {
        tracing::warn!("shutting down during learning job {id}: cancelling its C_high run");
        if let Some(e) = lock(&learner.jobs).get(&id) {
            e.cancelled.store(true, Ordering::Relaxed);
        }
        let deadline = tokio::time::Instant::now() + std::time::Duration::from_secs(10);
        while lock(&learner.current).is_some() && tokio::time::Instant::now() < deadline {
            tokio::time::sleep(std::time::Duration::from_millis(20)).await;
        }
    }
    Ok(())
}
