//! `teach-recorder run`: the recorder as a zenoh node, serving
//! - `reach/teach/{robot}/start` — body `{"name": "...", "overwrite": false}`: teach mode on, record;
//! - `reach/teach/{robot}/stop` — back to hold; trim, check, MCAP, DMP fit, store; reply the statistics;
//! - `reach/teach/{robot}/status` — what is being recorded.
//!
//! The recording runs in its own thread with a [`RobotClient`]: it reads the state stream and never
//! commands the robot; the only writes are the two mode switches (teach at start, hold at stop).

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use protocol::client::DbClient;
use protocol::client::RobotClient;
use protocol::msg::robot::{RobotMode, RobotState};
use protocol::msg::teach::{leaf, schema, StartRequest, Started, TeachStatus};
use protocol::msg::ErrorReply;
use protocol::query::{ask_until_known, query_body, reply_json, reply_result, QueryError};
use protocol::session::declare_alive;
use protocol::zenoh::Session;
use protocol::Keys;

use crate::demonstration::{check_name, finalize, recording_path, RawRecording};
use crate::error::TeachError;
use protocol::msg::teach::{DemonstrationStats, Source};

/// How the recorder runs.
#[derive(Clone, Debug)]
pub struct RecorderOptions {
    pub data_dir: PathBuf,
    /// How long start waits for the robot's info query.
    pub connect_timeout: Duration,
    /// Silence on the state stream after which the robot is reported gone (a lockstep plant republishes
    /// its state every 50 ms while it waits, so silence means the robot stopped).
    pub robot_silence: Duration,
}

impl Default for RecorderOptions {
    fn default() -> Self {
        Self {
            data_dir: PathBuf::from("reach-data"),
            connect_timeout: Duration::from_secs(10),
            robot_silence: Duration::from_secs(1),
        }
    }
}

#[derive(Default)]
struct Progress {
    samples: usize,
    last_seq: Option<u64>,
    warnings: Vec<String>,
}

struct Active {
    name: String,
    overwrite: bool,
    stop: Arc<AtomicBool>,
    progress: Arc<Mutex<Progress>>,
    thread: std::thread::JoinHandle<(Vec<RobotState>, Vec<String>)>,
}

struct Recorder {
    session: Session,
    keys: Keys,
    options: RecorderOptions,
    db: DbClient,
    active: tokio::sync::Mutex<Option<Active>>,
    last: Mutex<Option<DemonstrationStats>>,
}

fn reply_of(e: &TeachError) -> ErrorReply {
    ErrorReply::new(e.kind(), e.to_string())
}

/// The recording thread: every new state (each seq once: a lockstep plant republishes while it waits).
fn record(
    mut client: RobotClient,
    stop: Arc<AtomicBool>,
    progress: Arc<Mutex<Progress>>,
    silence: Duration,
) -> (Vec<RobotState>, Vec<String>) {
    let mut states: Vec<RobotState> = Vec::with_capacity(16_384);
    let mut warnings = Vec::new();
    let mut last_heard = Instant::now();
    let mut lost_reported = false;
    let mut decode_errors = 0u64;
    while !stop.load(Ordering::Acquire) {
        match client.next_state(Duration::from_millis(50)) {
            Ok(Some(s)) => {
                last_heard = Instant::now();
                if lost_reported {
                    warnings.push(format!("the robot's state stream resumed at seq {}", s.seq));
                    lost_reported = false;
                }
                if states.last().is_none_or(|l| s.seq > l.seq) {
                    states.push(s.clone());
                    let mut p = progress.lock().expect("progress lock");
                    p.samples = states.len();
                    p.last_seq = Some(s.seq);
                }
            }
            Ok(None) => {
                if !lost_reported && last_heard.elapsed() >= silence {
                    let w = match states.last() {
                        Some(l) => format!(
                            "the robot stopped publishing its state after seq {} (t = {:.3} s) for more than {:?}: it stopped or went away; the recording ends there",
                            l.seq, l.time, silence
                        ),
                        None => format!("no state from the robot for more than {silence:?} since the recording began"),
                    };
                    tracing::warn!("{w}");
                    progress.lock().expect("progress lock").warnings.push(w.clone());
                    warnings.push(w);
                    lost_reported = true;
                }
            }
            Err(e) => {
                decode_errors += 1;
                if decode_errors == 1 {
                    tracing::warn!("a state did not decode: {e}");
                }
            }
        }
    }
    if decode_errors > 0 {
        warnings.push(format!("{decode_errors} state sample(s) did not decode and were skipped"));
    }
    // Back to a damped hold where the arm is (the one write besides entering teach mode).
    if let Err(e) = client.set_mode(RobotMode::Hold) {
        warnings.push(format!("could not switch the robot back to hold: {e}"));
    }
    (states, warnings)
}

impl Recorder {
    async fn start(&self, req: StartRequest) -> Result<Started, ErrorReply> {
        check_name(&req.name).map_err(|e| reply_of(&e))?;
        let mut active = self.active.lock().await;
        if let Some(a) = active.as_ref() {
            return Err(ErrorReply::new(
                "busy",
                format!("already recording {:?}; stop it first ({})", a.name, self.keys.teach(leaf::STOP)),
            ));
        }
        // Right after the stages start, the database's queryable may not be known here yet (the first
        // teach of 2 of 3 secure `reach paper` runs on an idle machine failed so).
        let found = ask_until_known(self.options.connect_timeout, || self.db.demonstration(&req.name)).await;
        match found {
            Ok(_) if !req.overwrite => {
                return Err(ErrorReply::new(
                    "conflict",
                    format!("a demonstration {:?} exists; choose another name or pass \"overwrite\": true", req.name),
                ))
            }
            Ok(_) => {}
            Err(QueryError::Remote { reply, .. }) if reply.kind == "unknown_id" => {}
            Err(e) => {
                return Err(ErrorReply::new(
                    "unavailable",
                    format!("the database does not answer ({e}); start it before teaching: the demonstration would have nowhere to go"),
                ))
            }
        }
        let (session, keys, timeout) =
            (self.session.clone(), self.keys.clone(), self.options.connect_timeout);
        let (client, state) = tokio::task::spawn_blocking(move || {
            let mut client = RobotClient::connect(&session, &keys, timeout)
                .map_err(|e| ErrorReply::new("unavailable", format!("cannot reach the robot: {e}")))?;
            client
                .set_mode(RobotMode::Teach)
                .map_err(|e| ErrorReply::new("unavailable", format!("the robot refused teach mode: {e}")))?;
            let state = client
                .fresh_state(Duration::from_secs(2))
                .map_err(|e| ErrorReply::new("unavailable", e.to_string()))?
                .cloned()
                .ok_or_else(|| ErrorReply::new("unavailable", "the robot publishes no state"))?;
            Ok::<_, ErrorReply>((client, state))
        })
        .await
        .map_err(|e| ErrorReply::new("internal", format!("start thread: {e}")))??;
        let stop = Arc::new(AtomicBool::new(false));
        let progress = Arc::new(Mutex::new(Progress::default()));
        let (s, p, silence) = (stop.clone(), progress.clone(), self.options.robot_silence);
        let thread = std::thread::Builder::new()
            .name("teach-record".into())
            .spawn(move || record(client, s, p, silence))
            .map_err(|e| ErrorReply::new("internal", format!("cannot start the recording thread: {e}")))?;
        tracing::info!("recording {:?} from seq {}", req.name, state.seq);
        *active = Some(Active { name: req.name.clone(), overwrite: req.overwrite, stop, progress, thread });
        Ok(Started {
            name: req.name.clone(),
            robot: self.keys.robot().into(),
            start_seq: state.seq,
            start_time: state.time,
            recording: recording_path(&self.options.data_dir, &req.name, req.overwrite).1,
        })
    }

    async fn stop(&self) -> Result<DemonstrationStats, ErrorReply> {
        let Some(a) = self.active.lock().await.take() else {
            return Err(ErrorReply::new(
                "bad_request",
                format!(
                    "not recording; start a recording first: {} with {{\"name\": \"...\"}}",
                    self.keys.teach(leaf::START)
                ),
            ));
        };
        a.stop.store(true, Ordering::Release);
        let (states, warnings) = tokio::task::spawn_blocking(move || a.thread.join())
            .await
            .map_err(|e| ErrorReply::new("internal", format!("stop: {e}")))?
            .map_err(|_| ErrorReply::new("internal", "the recording thread panicked"))?;
        let raw = RawRecording {
            source: Source::Live { robot: self.keys.robot().into(), topic: self.keys.state() },
            topic: self.keys.state(),
            states,
            warnings,
        };
        let (name, dir, overwrite) = (a.name.clone(), self.options.data_dir.clone(), a.overwrite);
        let fin = tokio::task::spawn_blocking(move || finalize(&name, &raw, &dir, overwrite))
            .await
            .map_err(|e| ErrorReply::new("internal", format!("finalize: {e}")))?
            .map_err(|e| reply_of(&e))?;
        let mut stats = store(&self.db, &fin, overwrite).await?;
        stats.stored = true;
        tracing::info!(
            "stored {:?}: {:.3} s, {} samples, fit RMSE {:.2e} rad",
            stats.name,
            stats.duration,
            stats.samples,
            stats.fit.worst_rmse
        );
        *self.last.lock().expect("last lock") = Some(stats.clone());
        Ok(stats)
    }

    async fn status(&self) -> TeachStatus {
        let active = self.active.lock().await;
        let last = self.last.lock().expect("last lock").clone();
        match active.as_ref() {
            Some(a) => {
                let p = a.progress.lock().expect("progress lock");
                TeachStatus {
                    recording: true,
                    name: Some(a.name.clone()),
                    samples: p.samples,
                    last_seq: p.last_seq,
                    warnings: p.warnings.clone(),
                    last,
                }
            }
            None => TeachStatus { last, ..TeachStatus::default() },
        }
    }
}

/// Store a finalized demonstration and its demonstrated CMP; on failure the error names the MCAP file,
/// which holds everything needed to import it later.
pub async fn store(
    db: &DbClient,
    fin: &crate::demonstration::Finalized,
    overwrite: bool,
) -> Result<DemonstrationStats, ErrorReply> {
    let later = |e: QueryError| {
        ErrorReply::new(
            "unavailable",
            format!(
                "recorded and written to {}, but the database did not store it: {e}; import it later with \
                 `teach-recorder import --mcap {} --name {}`",
                fin.mcap_path.display(),
                fin.mcap_path.display(),
                fin.stats.name
            ),
        )
    };
    db.put_demonstration(fin.new_demonstration(), overwrite).await.map_err(later)?;
    db.put_cmp(fin.new_cmp(), overwrite).await.map_err(later)?;
    Ok(fin.stats.clone())
}

/// Serve the recorder's keys until `shutdown` resolves. A recording in progress at shutdown is stopped
/// and finalized (written to MCAP, stored if possible), so Ctrl-C loses nothing.
pub async fn serve(
    session: Session,
    keys: Keys,
    options: RecorderOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    std::fs::create_dir_all(options.data_dir.join("recordings")).map_err(|e| {
        anyhow::anyhow!("cannot create {}: {e}", options.data_dir.join("recordings").display())
    })?;
    let recorder = Arc::new(Recorder {
        db: DbClient::new(&session, &keys),
        session: session.clone(),
        keys: keys.clone(),
        options,
        active: tokio::sync::Mutex::new(None),
        last: Mutex::new(None),
    });
    let declare = |leaf: &str| {
        let key = keys.teach(leaf);
        let session = session.clone();
        async move { session.declare_queryable(&key).await.map_err(|e| anyhow::anyhow!("declare {key}: {e}")) }
    };
    let (start_q, stop_q, status_q) =
        (declare(leaf::START).await?, declare(leaf::STOP).await?, declare(leaf::STATUS).await?);
    let _alive = declare_alive(&session, &keys, "teach-recorder", keys.robot()).await?;
    tracing::info!("teach recorder serving {}", keys.teach("**"));

    let r = recorder.clone();
    let start_task = tokio::spawn(async move {
        while let Ok(query) = start_q.recv_async().await {
            let r = r.clone();
            tokio::spawn(async move {
                let req: Result<StartRequest, _> = query_body(&query, "TeachStart");
                let result = match req {
                    Ok(req) if req.name.is_empty() => {
                        Err(ErrorReply::new("bad_request", "start needs a body {\"name\": \"...\"}"))
                    }
                    Ok(req) => r.start(req).await,
                    Err(e) => Err(e),
                };
                reply_result(&query, schema::STARTED, result).await;
            });
        }
    });
    let r = recorder.clone();
    let stop_task = tokio::spawn(async move {
        while let Ok(query) = stop_q.recv_async().await {
            let r = r.clone();
            tokio::spawn(async move { reply_result(&query, schema::STATS, r.stop().await).await });
        }
    });
    let r = recorder.clone();
    let status_task = tokio::spawn(async move {
        while let Ok(query) = status_q.recv_async().await {
            reply_json(&query, schema::STATUS, &r.status().await).await;
        }
    });
    shutdown.await;
    start_task.abort();
    stop_task.abort();
    status_task.abort();
    if recorder.active.lock().await.is_some() {
        tracing::warn!("shutting down while recording: finalizing what was recorded");
        if let Err(e) = recorder.stop().await {
            tracing::warn!("{e}");
        }
    }
    Ok(())
}
