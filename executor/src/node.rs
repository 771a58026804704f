//! `executor run`: the executor as a zenoh node serving `reach/executor/{robot}/**` (the contract is `protocol::msg::executor`).
//!
//! One run at a time (the executor is the only process that commands the robot). A run is a job: `run`
//! checks everything that can be checked at once (the CMP exists, κ is learned for C_low + τ_ff, the robot
//! answers) and replies with the job id; the movement runs on its own thread (the control loop of
//! [`crate::run`]); `status` reports progress and, once done, Table I's statistics, the database run id
//! and the recording. A live publisher task shows the newest period at ≤ 100 Hz without ever making the
//! loop wait (see [`crate::live`]).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use primitives::Cmp;
use protocol::client::{DbClient, RobotClient};
use protocol::codec::{cdr_encoding, encode_cdr, CdrWriter};
use protocol::msg::db::{NewRun, RunBegin};
use protocol::msg::executor::{
    leaf, schema, Controller, Gains, RunJob, RunOutcome, RunRequest, RunSamples, TrackingSample,
};
use protocol::msg::ErrorReply;
use protocol::msg::JobStatus;
use protocol::query::{ask_until_known, query_body, reply_result, QueryError};
use protocol::session::{declare_alive, ControlLinkArgs};
use protocol::zenoh::query::Query;
use protocol::zenoh::Session;
use protocol::Keys;

use crate::live::Live;
use crate::recording::{write_run, RunStreamWriter};
use crate::reference::Reference;
use crate::run::{execute_live, RunResult};

/// How the executor process runs.
#[derive(Clone, Debug)]
pub struct NodeOptions {
    /// Recordings go to `<data_dir>/runs/`.
    pub data_dir: PathBuf,
    /// How long a run request waits for the robot to answer.
    pub connect_timeout: Duration,
    /// Rate of the live tracking stream [Hz] (0: off).
    pub live_rate_hz: f64,
    /// Finished jobs kept for `status` (oldest dropped first).
    pub keep_jobs: usize,
    /// The flag the session was opened with (the robot client's publishers follow it).
    pub link: ControlLinkArgs,
}

impl Default for NodeOptions {
    fn default() -> Self {
        Self {
            data_dir: PathBuf::from("reach-data"),
            connect_timeout: Duration::from_secs(5),
            live_rate_hz: 100.0,
            keep_jobs: 256,
            link: ControlLinkArgs::default(),
        }
    }
}

struct Entry {
    job: RunJob,
    samples: Option<RunSamples>,
    live: Arc<Live>,
}

struct Executor {
    session: Session,
    keys: Keys,
    options: NodeOptions,
    db: DbClient,
    jobs: Mutex<BTreeMap<u64, Entry>>,
    /// The job commanding the robot now.
    current: Mutex<Option<u64>>,
    runtime: tokio::runtime::Handle,
}

fn unavailable(what: &str, e: impl std::fmt::Display) -> ErrorReply {
    ErrorReply::new("unavailable", format!("{what}: {e}"))
}

fn unix_ms() -> i64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map(|d| d.as_millis() as i64).unwrap_or(0)
}

impl Executor {
    fn lock_jobs(&self) -> std::sync::MutexGuard<'_, BTreeMap<u64, Entry>> {
        self.jobs.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The CMP named `name` from the database, with a helpful error when it is not there.
    /// The CMP and the gains its torques were learned for (`None` when its fit report names none: a
    /// synthesized or imported CMP).
    async fn cmp(&self, name: &str) -> Result<(Cmp, Option<Gains>), ErrorReply> {
        // Right after the stages start, the database's queryable may not be known here yet (2 of 15
        // secure real-time runs started at once after the stages failed so, within the 10 s of the query).
        let rec = match ask_until_known(self.options.connect_timeout, || self.db.cmp(name)).await {
            Ok(r) => r,
            Err(QueryError::Remote { reply, .. }) if reply.kind == "unknown_id" => {
                let known = match self.db.cmps(None).await {
                    Ok(list) => list.into_iter().map(|c| c.name).collect::<Vec<_>>().join(", "),
                    Err(_) => "?".into(),
                };
                return Err(ErrorReply::new(
                    "unknown_id",
                    format!("no CMP named {name:?} in the database (known: [{known}])"),
                ));
            }
            Err(e) => return Err(unavailable("the database does not answer", e)),
        };
        let cmp = Cmp::from_json(&rec.body.to_string()).map_err(|e| {
            ErrorReply::new("internal", format!("the stored CMP {name:?} does not load: {e}"))
        })?;
        let learned_for = rec.fit_report.get("gains").and_then(|g| serde_json::from_value(g.clone()).ok());
        Ok((cmp, learned_for))
    }

    async fn start(self: &Arc<Self>, req: RunRequest) -> Result<RunJob, ErrorReply> {
        check_request(&req)?;
        if let Some(j) = *self.current.lock().unwrap_or_else(|p| p.into_inner()) {
            return Err(ErrorReply::new(
                "busy",
                format!(
                    "job {j} is commanding the robot; wait for it ({}) or cancel it",
                    self.keys.executor(leaf::STATUS)
                ),
            ));
        }
        let (cmp, learned_for) = self.cmp(&req.cmp).await?;
        if req.controller.uses_feedforward() {
            if let Some(learned) = &learned_for {
                gains_match(learned, &req.options.gains, cmp.dof()).map_err(|why| {
                    ErrorReply::new(
                        "bad_request",
                        format!(
                            "the torques of CMP {:?} were learned for other gains: {why}; a feed-forward torque \
                             matches the C_low it was learned for (learn it again for these gains, or run with \
                             those: {})",
                            req.cmp,
                            serde_json::to_string(learned).unwrap_or_default()
                        ),
                    )
                })?;
            }
        }
        if req.controller.uses_feedforward() && cmp.torque(req.kappa).is_err() {
            return Err(ErrorReply::new(
                "not_learned",
                format!(
                    "CMP {:?} has no feed-forward torque learned for kappa = {}; learned: {:?} (run the torque learner for it)",
                    req.cmp,
                    req.kappa,
                    cmp.kappas()
                ),
            ));
        }
        let reference = Reference::for_controller(&cmp, req.kappa, req.controller)
            .map_err(|e| ErrorReply::new("bad_request", e.to_string()))?;
        let (session, keys, timeout, link) =
            (self.session.clone(), self.keys.clone(), self.options.connect_timeout, self.options.link);
        let client =
            tokio::task::spawn_blocking(move || RobotClient::connect_on(&session, &keys, timeout, link))
                .await
                .map_err(|e| ErrorReply::new("internal", e.to_string()))?
                .map_err(|e| unavailable("the robot does not answer", e))?;
        if client.dof() != cmp.dof() {
            return Err(ErrorReply::new(
                "bad_request",
                format!("CMP {:?} has {} joints, the robot {}", req.cmp, cmp.dof(), client.dof()),
            ));
        }
        let info = client.info();
        crate::movement_limits::check(&cmp, req.kappa, req.controller, &info.limits, info.period).map_err(
            |why| {
                ErrorReply::new(
                    "bad_request",
                    format!("CMP {:?} at kappa = {} cannot be run on this robot: {why}", req.cmp, req.kappa),
                )
            },
        )?;

        // Claim the robot (re-checked under the lock: two requests may have passed the check above).
        let id = {
            let mut current = self.current.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(j) = *current {
                return Err(ErrorReply::new("busy", format!("job {j} is commanding the robot")));
            }
            let mut jobs = self.lock_jobs();
            let id = jobs.keys().next_back().map_or(1, |k| k + 1);
            let job = RunJob {
                job: id,
                status: JobStatus::Running,
                cmp: req.cmp.clone(),
                controller: req.controller,
                kappa: req.kappa,
                duration: reference.duration(),
                progress: 0.0,
                outcome: None,
                tracking: None,
                run_id: None,
                recording: None,
                error: None,
                samples: None,
            };
            jobs.insert(id, Entry { job, samples: None, live: Arc::new(Live::new(id, cmp.dof())) });
            while jobs.len() > self.options.keep_jobs.max(1) {
                jobs.pop_first();
            }
            *current = Some(id);
            id
        };
        let this = self.clone();
        let spawned = std::thread::Builder::new()
            .name(format!("executor-run-{id}"))
            .spawn(move || this.run_thread(id, req, reference, client));
        if let Err(e) = spawned {
            *self.current.lock().unwrap_or_else(|p| p.into_inner()) = None;
            return Err(ErrorReply::new("internal", format!("cannot start the run thread: {e}")));
        }
        Ok(self.snapshot(id, false).expect("the job was just inserted"))
    }

    /// The control thread of job `id`, then recording and storage.
    fn run_thread(
        self: Arc<Self>,
        id: u64,
        req: RunRequest,
        mut reference: Reference,
        mut client: RobotClient,
    ) {
        let live = self.lock_jobs().get(&id).map(|e| e.live.clone()).expect("job exists");
        let started = unix_ms();
        let writer = if req.record { self.stream_writer(id, &req, &client, &live, started) } else { None };
        let result = execute_live(&mut client, &mut reference, req.controller, &req.options, Some(&live));
        let finished = unix_ms();
        drop(live.detach_stream());
        let mut writer = writer;
        let (status, outcome, tracking, samples, mut error, mut recording, mut run_id) = match result {
            Ok(r) => {
                let status = match r.outcome {
                    RunOutcome::Completed => JobStatus::Completed,
                    RunOutcome::Aborted(_) => JobStatus::Aborted,
                };
                let mut error = None;
                let (mut recording, mut run_id) = (None, None);
                if req.record {
                    match self.store(id, &req, &r, started, finished, writer.take()) {
                        Ok((rec, rid)) => {
                            recording = Some(rec);
                            run_id = Some(rid);
                        }
                        Err(e) => {
                            tracing::warn!("job {id}: {e}");
                            error = Some(e);
                        }
                    }
                }
                let status = if error.is_some() { JobStatus::Failed } else { status };
                (status, Some(r.outcome), Some(r.tracking), Some(r.samples), error, recording, run_id)
            }
            Err(e) => (JobStatus::Failed, None, None, None, Some(e.to_string()), None, None),
        };
        // A run that could not start has no rows, so its writer never opened a stream.
        if let Some(w) = writer.take() {
            w.finish();
        }
        match &outcome {
            Some(RunOutcome::Aborted(reason)) => tracing::warn!("job {id} aborted: {reason}"),
            _ if status == JobStatus::Failed => tracing::warn!("job {id} failed: {error:?}"),
            _ => tracing::info!(
                "job {id}: {} {} at kappa {} done, sum of means {:.3} (1e-5 rad²)",
                req.cmp,
                req.controller.as_str(),
                req.kappa,
                tracking.as_ref().map_or(f64::NAN, |t| t.sum_mean)
            ),
        }
        {
            let mut jobs = self.lock_jobs();
            if let Some(e) = jobs.get_mut(&id) {
                e.job.status = status;
                e.job.progress = samples.as_ref().and_then(|s| s.time.last().copied()).unwrap_or(0.0);
                e.job.outcome = outcome;
                e.job.tracking = tracking;
                e.job.error = error.take();
                e.job.recording = recording.take();
                e.job.run_id = run_id.take();
                e.samples = samples;
            }
        }
        *self.current.lock().unwrap_or_else(|p| p.into_inner()) = None;
    }

    /// The writer streaming job `id`'s rows to the database while it runs (see
    /// [`crate::recording::RunStreamWriter`]), attached to the loop through `live`; `None` (the run is
    /// stored at its end only) if its thread cannot start.
    fn stream_writer(
        &self,
        id: u64,
        req: &RunRequest,
        client: &RobotClient,
        live: &Live,
        started: i64,
    ) -> Option<RunStreamWriter> {
        let begin = RunBegin {
            executor: self.keys.alive("executor", self.keys.robot()),
            cmp: req.cmp.clone(),
            controller: req.controller,
            time_scale: req.kappa,
            dof: client.dof(),
            tracking: serde_json::json!({ "job": id, "gains": req.options.gains, "push": req.options.push }),
            started_unix_ms: started,
        };
        match RunStreamWriter::start(&self.db, begin, client.info().period) {
            Ok((writer, feed)) => {
                live.attach_stream(feed);
                Some(writer)
            }
            Err(e) => {
                tracing::warn!(
                    "job {id}: no stream to the database ({e}); the run is stored at its end only"
                );
                None
            }
        }
    }

    /// Write the MCAP recording and store the run in the database — through its stream when it had one
    /// (`run/finish`, the same record as `run/add`): (recording path, run id).
    fn store(
        &self,
        id: u64,
        req: &RunRequest,
        r: &RunResult,
        started: i64,
        finished: i64,
        writer: Option<RunStreamWriter>,
    ) -> Result<(String, i64), String> {
        // Stopped whatever happens next; a stream it leaves open (the recording failed) is stored by the
        // database as aborted, with its rows, once it stalls.
        let stream = writer.map(RunStreamWriter::finish).and_then(|end| end.stream);
        let rel = format!("runs/job-{id}-{started}-{}-k{}.mcap", req.cmp, req.kappa)
            .replace("C_low+tau_ff", "C_low_tau_ff");
        let path = self.options.data_dir.join(&rel);
        let gains = serde_json::to_string(&req.options.gains).unwrap_or_default();
        write_run(
            &path,
            &self.keys.executor(leaf::TRACKING),
            id,
            &req.cmp,
            r,
            &gains,
            started.max(0) as u64 * 1_000_000,
        )
        .map_err(|e| format!("the run finished but its recording failed: {e}"))?;
        let run = NewRun {
            cmp: req.cmp.clone(),
            controller: req.controller,
            time_scale: req.kappa,
            outcome: r.outcome.clone(),
            tracking: serde_json::json!({
                "job": id,
                "summary": r.tracking,
                "gains": req.options.gains,
                "push": req.options.push,
                "samples": r.samples.len(),
            }),
            recording: Some(rel.clone()),
            started_unix_ms: started,
            finished_unix_ms: finished,
        };
        let stored = match stream {
            Some(stream) => self.runtime.block_on(self.db.finish_run(stream, run)),
            None => self.runtime.block_on(self.db.add_run(&run)),
        };
        let rec = stored.map_err(|e| {
            format!("the run finished and is recorded in {rel}, but the database did not store it: {e}")
        })?;
        Ok((rel, rec.id))
    }

    fn snapshot(&self, id: u64, with_samples: bool) -> Option<RunJob> {
        let jobs = self.lock_jobs();
        let e = jobs.get(&id)?;
        let mut job = e.job.clone();
        if job.status == JobStatus::Running {
            if let Some((s, _)) = e.live.newer_than(0) {
                job.progress = s.time;
            }
        }
        if with_samples {
            job.samples = e.samples.clone();
        }
        Some(job)
    }

    fn job_param(&self, query: &Query) -> Result<u64, ErrorReply> {
        match query.parameters().get("job") {
            Some(v) => v
                .parse()
                .map_err(|_| ErrorReply::new("bad_request", format!("job = {v:?} is not a job number"))),
            None => self
                .lock_jobs()
                .keys()
                .next_back()
                .copied()
                .ok_or_else(|| ErrorReply::new("unknown_id", "no run has been started yet")),
        }
    }

    fn status(&self, query: &Query) -> Result<RunJob, ErrorReply> {
        let id = self.job_param(query)?;
        let samples = matches!(query.parameters().get("samples"), Some("true" | "1" | ""));
        self.snapshot(id, samples).ok_or_else(|| unknown_job(id))
    }

    fn cancel(&self, query: &Query) -> Result<RunJob, ErrorReply> {
        let id = self.job_param(query)?;
        if let Some(e) = self.lock_jobs().get(&id) {
            e.live.cancel();
        }
        self.snapshot(id, false).ok_or_else(|| unknown_job(id))
    }
}

fn unknown_job(id: u64) -> ErrorReply {
    ErrorReply::new("unknown_id", format!("no job {id} (jobs are kept in memory while the executor runs)"))
}

/// Checks a run request as far as it can be checked without the CMP or the robot: a CMP named, κ and every
/// option within its range. The run checks the rest against the robot ([`crate::run`]).
pub fn check_request(req: &RunRequest) -> Result<(), ErrorReply> {
    if req.cmp.is_empty() {
        return Err(ErrorReply::new(
            "bad_request",
            "run needs a body {\"cmp\": \"<name>\", \"controller\": \"C_high\" | \"C_low\" | \"C_low+tau_ff\", \"kappa\": 1}",
        ));
    }
    protocol::msg::bounds::check_kappa(req.kappa)?;
    // Options are checked here, at the edge, before the CMP is loaded or the robot claimed.
    req.options.check(None)?;
    Ok(())
}

/// Serve the executor's keys until `shutdown` resolves; a run in progress is cancelled (the arm is left in
/// hold) and recorded before returning.
pub async fn serve(
    session: Session,
    keys: Keys,
    options: NodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let runs_dir = options.data_dir.join("runs");
    std::fs::create_dir_all(&runs_dir)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", runs_dir.display()))?;
    anyhow::ensure!(
        options.live_rate_hz.is_finite() && options.live_rate_hz >= 0.0,
        "the live rate must be ≥ 0 Hz, got {}",
        options.live_rate_hz
    );
    let ex = Arc::new(Executor {
        db: DbClient::new(&session, &keys),
        session: session.clone(),
        keys: keys.clone(),
        options,
        jobs: Mutex::new(BTreeMap::new()),
        current: Mutex::new(None),
        runtime: tokio::runtime::Handle::current(),
    });
    let declare = |l: &str| {
        let key = keys.executor(l);
        let session = session.clone();
        async move { session.declare_queryable(&key).await.map_err(|e| anyhow::anyhow!("declare {key}: {e}")) }
    };
    let (run_q, status_q, cancel_q) =
        (declare(leaf::RUN).await?, declare(leaf::STATUS).await?, declare(leaf::CANCEL).await?);
    let publisher = session
        .declare_publisher(keys.executor(leaf::TRACKING))
        .encoding(cdr_encoding::<TrackingSample>())
        .await
        .map_err(|e| anyhow::anyhow!("declare {}: {e}", keys.executor(leaf::TRACKING)))?;
    let _alive = declare_alive(&session, &keys, "executor", keys.robot()).await?;
    tracing::info!("executor serving {}", keys.executor("**"));

    let e = ex.clone();
    let run_task = tokio::spawn(async move {
        while let Ok(query) = run_q.recv_async().await {
            let e = e.clone();
            tokio::spawn(async move {
                let r = match query_body::<RunRequest>(&query, "RunRequest") {
                    Ok(req) => e.start(req).await,
                    Err(err) => Err(err),
                };
                reply_result(&query, schema::RUN_JOB, r).await;
            });
        }
    });
    let e = ex.clone();
    let status_task = tokio::spawn(async move {
        while let Ok(query) = status_q.recv_async().await {
            let r = e.status(&query);
            reply_result(&query, schema::RUN_JOB, r).await;
        }
    });
    let e = ex.clone();
    let cancel_task = tokio::spawn(async move {
        while let Ok(query) = cancel_q.recv_async().await {
            let r = e.cancel(&query);
            reply_result(&query, schema::RUN_JOB, r).await;
        }
    });
    let e = ex.clone();
    let rate = e.options.live_rate_hz;
    let live_task = tokio::spawn(async move {
        if rate == 0.0 {
            return;
        }
        let mut tick = tokio::time::interval(Duration::from_secs_f64(1.0 / rate));
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        let mut writer = CdrWriter::new();
        let mut seen = (0u64, 0u64);
        loop {
            tick.tick().await;
            let Some(id) = *e.current.lock().unwrap_or_else(|p| p.into_inner()) else { continue };
            let Some(live) = e.lock_jobs().get(&id).map(|x| x.live.clone()) else { continue };
            let since = if seen.0 == id { seen.1 } else { 0 };
            if let Some((sample, n)) = live.newer_than(since) {
                seen = (id, n);
                let bytes = encode_cdr(&sample, &mut writer).to_vec();
                if let Err(err) = publisher.put(bytes).await {
                    tracing::debug!("live tracking: {err}");
                }
            }
        }
    });
    shutdown.await;
    for t in [run_task, status_task, cancel_task, live_task] {
        t.abort();
    }
    let running = *ex.current.lock().unwrap_or_else(|p| p.into_inner());
    if let Some(id) = running {
        tracing::warn!("shutting down during job {id}: cancelling it (the arm stays in hold)");
        if let Some(e) = ex.lock_jobs().get(&id) {
            e.live.cancel();
        }
        let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
        while ex.current.lock().unwrap_or_else(|p| p.into_inner()).is_some()
            && tokio::time::Instant::now() < deadline
        {
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
    Ok(())
}

/// Whether a run with `asked` gains executes the C_low a torque `learned` for: the same C_low stiffness on
/// every joint and the same normalised damping (within 1e-9 relative), else the difference.
fn gains_match(learned: &Gains, asked: &Gains, dof: usize) -> Result<(), String> {
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * a.abs().max(b.abs());
    for j in 0..dof {
        let (l, a) = (learned.stiffness(Controller::Low, j), asked.stiffness(Controller::Low, j));
        if !close(l, a) {
            return Err(format!("C_low stiffness on joint {j} is {a} N·m/rad, learned for {l}"));
        }
    }
    if !close(learned.damping, asked.damping) {
        return Err(format!("damping ζ is {}, learned for {}", asked.damping, learned.damping));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_torque_matches_only_the_c_low_it_was_learned_for() {
        let learned = Gains::default();
        assert_eq!(gains_match(&learned, &Gains::default(), 7), Ok(()));
        // The same C_low from another C_high and ratio is the same controller.
        let same = Gains { high_stiffness: vec![2000.0], low_ratio: 40.0, ..Gains::default() };
        assert_eq!(gains_match(&learned, &same, 7), Ok(()));
        let softer = Gains { low_ratio: 40.0, ..Gains::default() };
        assert!(gains_match(&learned, &softer, 7).unwrap_err().contains("joint 0 is 25"));
        let mut per_joint = vec![1000.0; 7];
        per_joint[5] = 800.0;
        let one_joint = Gains { high_stiffness: per_joint, ..Gains::default() };
        assert!(gains_match(&learned, &one_joint, 7).unwrap_err().contains("joint 5"));
        let damped = Gains { damping: 1.0, ..Gains::default() };
        assert!(gains_match(&learned, &damped, 7).unwrap_err().contains("damping"));
    }
}
