//! The database process's zenoh wiring: one queryable on `reach/db/**` dispatching to the store and the
//! motion database, and build jobs that run in the background (start → job id, progress publications,
//! status by query), so no client depends on zenoh's query timeout for a long build.
//!
//! Every CMP write or delete schedules a rebuild of the motion database once a first build exists
//! (debounced; a full rebuild, not incremental: 10^6 states build in ~3 s, see `docs/BENCHMARKS.md`).

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

use primitives::Cmp;
use protocol::codec::{encode_json, json_encoding};
use protocol::msg::ErrorReply;
use protocol::query::{reply_error, reply_json};
use protocol::zenoh::bytes::Encoding;
use protocol::zenoh::query::Query;
use protocol::zenoh::{Session, Wait};
use protocol::Keys;
use serde::de::DeserializeOwned;

use motion_db::sampling::library_from_cmps;
use motion_db::MotionDatabase;
use protocol::msg::db::{self as api, leaf, schema};

use crate::contract;
use crate::error::Error;
use crate::store::{
    BuildStatus, CmpFilter, Controller, DemonstrationFilter, MotionDatabaseFilter, NewMotionDatabase, NewRun,
    ProvenanceKind, RunFilter, Store, StoreOptions, WriteMode,
};

/// The motion database queries answer from, with the id of its build.
struct Loaded {
    id: i64,
    db: MotionDatabase,
}

struct Shared {
    store: Mutex<Store>,
    store_path: PathBuf,
    session: Session,
    keys: Keys,
    loaded: RwLock<Option<Arc<Loaded>>>,
    /// Builds started by this process, as `build/status` reports them.
    jobs: Mutex<HashMap<i64, api::BuildJob>>,
    /// The request of the last build, reused by automatic rebuilds.
    last_request: Mutex<Option<api::BuildRequest>>,
    /// Serialises builds; a rebuild requested while one runs waits for it.
    build_lock: Mutex<()>,
    rebuild_pending: Mutex<Option<Instant>>,
    auto_rebuild: bool,
    /// When this process started serving [ms since the epoch].
    started_unix_ms: i64,
}

/// Map a crate error to the shared error reply.
pub fn error_reply(e: impl Into<Error>) -> ErrorReply {
    let e = e.into();
    let kind = match &e {
        Error::NotFound { .. }
        | Error::Motion(motion_db::Error::UnknownDemonstration { .. })
        | Error::Motion(motion_db::Error::UnknownTimeScale { .. }) => "unknown_id",
        Error::AlreadyExists { .. }
        | Error::InUse { .. }
        | Error::TaughtName { .. }
        | Error::StreamClosed { .. } => "conflict",
        Error::Busy { .. } => "busy",
        Error::Sqlite { .. } | Error::Io { .. } | Error::CorruptStore { .. } | Error::NewerSchema { .. } => {
            "internal"
        }
        _ => "bad_request",
    };
    ErrorReply::new(kind, e.to_string())
}

fn bad_request(msg: impl Into<String>) -> ErrorReply {
    ErrorReply::new("bad_request", msg)
}

/// The error of a build found `building` when the database starts.
pub const INTERRUPTED_BUILD: &str = "interrupted: the database process stopped (killed or crashed) during \
     this build; start it again with reach/db/build/start";

/// Options of the database process.
#[derive(Clone, Debug)]
pub struct NodeOptions {
    pub data_dir: PathBuf,
    /// Rebuild the motion database when CMPs change (after the first build).
    pub auto_rebuild: bool,
    /// Wait this long after the last CMP change before rebuilding (collects a burst of writes).
    pub rebuild_debounce: Duration,
    /// A run stream with no chunk for this long is stored as aborted even though its executor's
    /// liveliness token is still there (the executor heartbeats every [`api::STREAM_HEARTBEAT`]).
    pub stream_stall: Duration,
}

/// Open the store in `options.data_dir` and serve `reach/db/**` until `shutdown` resolves.
pub async fn serve(
    session: Session,
    keys: Keys,
    options: NodeOptions,
    shutdown: impl std::future::Future<Output = ()>,
) -> anyhow::Result<()> {
    let data_dir = options.data_dir.clone();
    let mut store = tokio::task::spawn_blocking(move || Store::open(&data_dir)).await??;
    // Builds run in the process that started them: one still `building` was cut short by the end of an
    // earlier database process. Failed with the reason, it can simply be started again.
    let interrupted = store.fail_interrupted_builds(INTERRUPTED_BUILD)?;
    if !interrupted.is_empty() {
        tracing::warn!(
            "builds {interrupted:?} were interrupted by the end of the last database process: marked failed"
        );
    }
    let store_path = store.path().to_path_buf();
    // Answer motion queries from the newest ready build at once.
    let loaded = match store.latest_ready_motion_database()? {
        Some(rec) => match rec.data.as_deref().map(MotionDatabase::from_bytes) {
            Some(Ok(db)) => Some(Arc::new(Loaded { id: rec.summary.id, db })),
            Some(Err(e)) => {
                tracing::warn!("stored motion database {} does not load ({e}); rebuild it", rec.summary.id);
                None
            }
            None => None,
        },
        None => None,
    };
    let last_request = store
        .list_motion_databases(&MotionDatabaseFilter { status: Some(BuildStatus::Ready) })?
        .last()
        .and_then(|s| serde_json::from_value::<api::BuildRequest>(s.parameters.clone()).ok());
    let shared = Arc::new(Shared {
        store: Mutex::new(store),
        store_path,
        session: session.clone(),
        keys: keys.clone(),
        loaded: RwLock::new(loaded),
        jobs: Mutex::new(HashMap::new()),
        last_request: Mutex::new(last_request),
        build_lock: Mutex::new(()),
        rebuild_pending: Mutex::new(None),
        auto_rebuild: options.auto_rebuild,
        started_unix_ms: crate::store::now_unix_ms(),
    });
    let queryable = session
        .declare_queryable(keys.db("**"))
        .await
        .map_err(|e| anyhow::anyhow!("declare {}: {e}", keys.db("**")))?;
    let _alive = protocol::session::declare_alive(&session, &keys, "database", "main").await?;
    tracing::info!("database serving {} from {}", keys.db("**"), shared.store_path.display());
    let rebuilder = tokio::spawn(rebuild_loop(shared.clone(), options.rebuild_debounce));
    let watcher = tokio::spawn(watch_streams(shared.clone(), options.stream_stall));
    let prefix = format!("{}/", keys.db("")).replace("//", "/");
    let serve = async {
        while let Ok(query) = queryable.recv_async().await {
            let shared = shared.clone();
            let prefix = prefix.clone();
            tokio::spawn(async move { handle(shared, &prefix, query).await });
        }
    };
    tokio::select! {
        _ = serve => {},
        _ = shutdown => {},
    }
    rebuilder.abort();
    watcher.abort();
    Ok(())
}

fn param<'a>(query: &'a Query, name: &str) -> Option<&'a str> {
    query.parameters().get(name)
}

fn required<'a>(query: &'a Query, name: &str) -> Result<&'a str, ErrorReply> {
    param(query, name)
        .ok_or_else(|| bad_request(format!("missing selector parameter `{name}`, e.g. ?{name}=...")))
}

fn body<T: DeserializeOwned>(query: &Query, type_name: &'static str) -> Result<T, ErrorReply> {
    required_body(query.payload().map(|p| p.to_bytes()).as_deref(), type_name)
}

/// A query's JSON body as `T`: absent or empty is a `bad_request`, as is a body that does not decode.
pub fn required_body<T: DeserializeOwned>(
    bytes: Option<&[u8]>,
    type_name: &'static str,
) -> Result<T, ErrorReply> {
    match bytes {
        Some(b) if !b.is_empty() => {
            protocol::codec::decode_json(b, type_name).map_err(|e| bad_request(e.to_string()))
        }
        _ => Err(bad_request(format!("this query needs a JSON body ({type_name})"))),
    }
}

/// The CMP a `cmp/put` body carries, refused now rather than at build time unless it is a CMP in the
/// primitives format whose learned κ are the record's `time_scales`.
pub fn put_cmp_body(req: &api::PutCmp) -> Result<Cmp, ErrorReply> {
    let cmp: Cmp = serde_json::from_value(req.record.body.clone())
        .map_err(|e| bad_request(format!("`body` is not a CMP in the primitives format: {e}")))?;
    let learned = cmp.kappas();
    if !same_kappas(&learned, &req.record.time_scales) {
        return Err(bad_request(format!(
            "`time_scales` {:?} differ from the κ the CMP body has learned {learned:?}",
            req.record.time_scales
        )));
    }
    Ok(cmp)
}

/// The state a `motion/nearest` body asks about, in the eq. 16 layout (velocities 0 for `q`).
pub fn nearest_state(req: api::NearestRequest) -> Result<Vec<f64>, ErrorReply> {
    match (req.state, req.q) {
        (Some(s), None) => Ok(s),
        (None, Some(q)) => Ok(q.iter().flat_map(|&x| [x, 0.0]).collect()),
        _ => Err(bad_request("give exactly one of `state` ([q1, qd1, ...]) or `q`")),
    }
}

fn optional_body<T: DeserializeOwned + Default>(
    query: &Query,
    type_name: &'static str,
) -> Result<T, ErrorReply> {
    protocol::query::query_body(query, type_name)
}

/// Run `f` on the store in a blocking thread.
async fn with_store<T: Send + 'static>(
    shared: &Arc<Shared>,
    f: impl FnOnce(&mut Store) -> Result<T, Error> + Send + 'static,
) -> Result<T, ErrorReply> {
    let shared = shared.clone();
    tokio::task::spawn_blocking(move || {
        let mut store = shared.store.lock().unwrap_or_else(|p| p.into_inner());
        f(&mut store).map_err(error_reply)
    })
    .await
    .unwrap_or_else(|e| Err(ErrorReply::new("internal", format!("store task failed: {e}"))))
}

enum Reply {
    Json(&'static str, serde_json::Value),
    Bytes(Encoding, Vec<u8>),
}

fn json<T: serde::Serialize>(schema: &'static str, v: &T) -> Result<Reply, ErrorReply> {
    Ok(Reply::Json(schema, serde_json::to_value(v).map_err(|e| ErrorReply::new("internal", e.to_string()))?))
}

async fn handle(shared: Arc<Shared>, prefix: &str, query: Query) {
    let key = query.key_expr().as_str().to_string();
    let leaf = key.strip_prefix(prefix).unwrap_or(&key).to_string();
    let result = dispatch(&shared, &leaf, &query).await;
    match result {
        Ok(Reply::Json(schema, v)) => reply_json(&query, schema, &v).await,
        Ok(Reply::Bytes(enc, bytes)) => {
            if let Err(e) = query.reply(query.key_expr().clone(), bytes).encoding(enc).await {
                tracing::warn!("reply on {key}: {e}");
            }
        }
        Err(e) => reply_error(&query, &e).await,
    }
}

async fn dispatch(shared: &Arc<Shared>, leaf: &str, query: &Query) -> Result<Reply, ErrorReply> {
    match leaf {
        leaf::DEMONSTRATION_PUT => {
            let req: api::PutDemonstration = body(query, "PutDemonstration")?;
            let mode = if req.overwrite { WriteMode::Overwrite } else { WriteMode::Create };
            let rec = with_store(shared, move |s| s.put_demonstration(&req.record, mode)).await?;
            json(schema::DEMONSTRATION, &rec)
        }
        leaf::DEMONSTRATION_GET => {
            let name = required(query, "name")?.to_string();
            json(schema::DEMONSTRATION, &with_store(shared, move |s| s.get_demonstration(&name)).await?)
        }
        leaf::DEMONSTRATION_LIST => {
            let filter = DemonstrationFilter { name_prefix: param(query, "prefix").map(str::to_string) };
            let list = with_store(shared, move |s| s.list_demonstrations(&filter)).await?;
            json(schema::DEMONSTRATIONS, &api::Demonstrations { demonstrations: list })
        }
        leaf::DEMONSTRATION_DELETE => {
            let name = required(query, "name")?.to_string();
            let n = name.clone();
            with_store(shared, move |s| s.delete_demonstration(&n)).await?;
            json(schema::DELETED, &api::Deleted { kind: "demonstration".into(), name })
        }
        leaf::CMP_PUT => {
            let req: api::PutCmp = body(query, "PutCmp")?;
            put_cmp_body(&req)?;
            let mode = if req.overwrite { WriteMode::Overwrite } else { WriteMode::Create };
            let rec = with_store(shared, move |s| s.put_cmp(&req.record, mode)).await?;
            cmps_changed(shared);
            json(schema::CMP, &rec)
        }
        leaf::CMP_GET => {
            let name = required(query, "name")?.to_string();
            json(schema::CMP, &with_store(shared, move |s| s.get_cmp(&name)).await?)
        }
        leaf::CMP_LIST => {
            let kind = match param(query, "kind") {
                None => None,
                Some("demonstrated") => Some(ProvenanceKind::Demonstrated),
                Some("synthesized") => Some(ProvenanceKind::Synthesized),
                Some(k) => {
                    return Err(bad_request(format!("kind={k}: expected demonstrated or synthesized")))
                }
            };
            let filter = CmpFilter {
                kind,
                demonstration: param(query, "demonstration").map(str::to_string),
                name_prefix: param(query, "prefix").map(str::to_string),
            };
            let list = with_store(shared, move |s| s.list_cmps(&filter)).await?;
            json(schema::CMPS, &serde_json::json!({ "cmps": list }))
        }
        leaf::CMP_DELETE => {
            let name = required(query, "name")?.to_string();
            let n = name.clone();
            with_store(shared, move |s| s.delete_cmp(&n)).await?;
            cmps_changed(shared);
            json(schema::DELETED, &api::Deleted { kind: "cmp".into(), name })
        }
        leaf::RUN_ADD => {
            let run: NewRun = body(query, "NewRun")?;
            json(schema::RUN, &with_store(shared, move |s| s.add_run(&run)).await?)
        }
        leaf::RUN_BEGIN => {
            let begin: api::RunBegin = body(query, "RunBegin")?;
            let stream = with_store(shared, move |s| s.begin_run_stream(&begin)).await?;
            json(schema::RUN_STREAM, &api::RunStream { stream })
        }
        leaf::RUN_CHUNK => {
            let chunk: api::RunChunk = body(query, "RunChunk")?;
            let stream = chunk.stream;
            let rows = with_store(shared, move |s| s.append_run_chunk(&chunk)).await?;
            json(schema::RUN_CHUNK_ACK, &api::RunChunkAck { stream, rows })
        }
        leaf::RUN_FINISH => {
            let req: api::FinishRun = body(query, "FinishRun")?;
            json(schema::RUN, &with_store(shared, move |s| s.finish_run_stream(req.stream, &req.run)).await?)
        }
        leaf::RUN_SAMPLES => {
            let id = parse_id(required(query, "id")?)?;
            json(schema::RUN_SAMPLES, &with_store(shared, move |s| s.stream_run_samples(id)).await?)
        }
        leaf::RUN_GET => {
            let id = parse_id(required(query, "id")?)?;
            json(schema::RUN, &with_store(shared, move |s| s.get_run(id)).await?)
        }
        leaf::RUN_LIST => {
            let controller = match param(query, "controller") {
                None => None,
                Some(c) => {
                    Some(serde_json::from_value::<Controller>(serde_json::Value::String(c.into())).map_err(
                        |_| bad_request(format!("controller={c}: expected C_high, C_low or C_low+tau_ff")),
                    )?)
                }
            };
            let time_scale = match param(query, "kappa") {
                None => None,
                Some(k) => {
                    Some(k.parse::<f64>().map_err(|_| bad_request(format!("kappa={k}: expected a number")))?)
                }
            };
            let completed = match param(query, "status") {
                None => None,
                Some("completed") => Some(true),
                Some("aborted") => Some(false),
                Some(s) => return Err(bad_request(format!("status={s}: expected completed or aborted"))),
            };
            let filter =
                RunFilter { cmp: param(query, "cmp").map(str::to_string), controller, completed, time_scale };
            let list = with_store(shared, move |s| s.list_runs(&filter)).await?;
            json(schema::RUNS, &serde_json::json!({ "runs": list }))
        }
        leaf::RUN_DELETE => {
            let id = parse_id(required(query, "id")?)?;
            with_store(shared, move |s| s.delete_run(id)).await?;
            json(schema::DELETED, &api::Deleted { kind: "run".into(), name: id.to_string() })
        }
        leaf::BUILD_START => {
            let req: api::BuildRequest = optional_body(query, "BuildRequest")?;
            req.parameters.validate().map_err(ErrorReply::from)?;
            let job = start_build(shared, req).await?;
            json(schema::BUILD_JOB, &job)
        }
        leaf::BUILD_STATUS => {
            let id = parse_id(required(query, "job")?)?;
            if let Some(j) = shared.jobs.lock().unwrap_or_else(|p| p.into_inner()).get(&id) {
                return json(schema::BUILD_JOB, j);
            }
            // A build from an earlier run of this process: report it from the store.
            let rec = with_store(shared, move |s| s.get_motion_database(id)).await?;
            let s = rec.summary;
            json(
                schema::BUILD_JOB,
                &api::BuildJob {
                    job: s.id,
                    status: s.status,
                    levels_done: 0,
                    error: s.error,
                    cmps: s.cmp_set.iter().map(|c| c.name.clone()).collect(),
                    time_scales: Vec::new(),
                    left_out: Vec::new(),
                    statistics: None,
                    build_seconds: None,
                },
            )
        }
        leaf::BUILD_LIST => {
            let list = with_store(shared, move |s| s.list_motion_databases(&MotionDatabaseFilter::default()))
                .await?;
            json(schema::BUILD_JOBS, &api::BuildJobs { builds: list })
        }
        leaf::MOTION_INFO => {
            let loaded = current(shared)?;
            let id = loaded.id;
            let staleness = with_store(shared, move |s| s.motion_database_staleness(id)).await?;
            let db = &loaded.db;
            json(
                schema::MOTION_INFO,
                &api::MotionInfo {
                    id: loaded.id,
                    dof: db.dof(),
                    levels: db.level_count(),
                    samples: db.sample_count(),
                    time_scales: db.time_scales().to_vec(),
                    demonstrations: db.demonstrations().iter().map(|d| d.name.clone()).collect(),
                    parameters: contract::wire_parameters(db.parameters()),
                    statistics: contract::wire_statistics(db.statistics()),
                    staleness,
                },
            )
        }
        leaf::MOTION_DATA => {
            let loaded = current(shared)?;
            Ok(Reply::Bytes(
                Encoding::APPLICATION_OCTET_STREAM.with_schema(schema::MOTION_DATA),
                loaded.db.to_bytes(),
            ))
        }
        leaf::MOTION_LEVEL => {
            let loaded = current(shared)?;
            let level = level_param(query, &loaded.db)?;
            json(schema::LEVEL, &level_reply(&loaded.db, level).map_err(error_reply)?)
        }
        leaf::MOTION_ENDPOINT => {
            let loaded = current(shared)?;
            let db = &loaded.db;
            let level = level_param(query, db)?;
            let demo = db.demonstration_index(required(query, "demonstration")?).map_err(error_reply)?;
            let l = db.level(level).map_err(error_reply)?;
            let index = match required(query, "end")? {
                "start" => l.start_node(demo),
                "final" => l.final_node(demo),
                other => return Err(bad_request(format!("end={other}: expected start or final"))),
            }
            .map_err(error_reply)?;
            json(schema::NODE, &api::NodeAt { level, node: node_reply(db, level, index)?, distance: 0.0 })
        }
        leaf::MOTION_NEAREST => {
            let loaded = current(shared)?;
            let db = &loaded.db;
            let level = level_param(query, db)?;
            let state = nearest_state(body(query, "NearestRequest")?)?;
            let nearest = db.nearest_node(level, &state).map_err(error_reply)?;
            json(
                schema::NODE,
                &api::NodeAt {
                    level,
                    node: node_reply(db, level, nearest.index)?,
                    distance: nearest.distance,
                },
            )
        }
        other => Err(ErrorReply::new(
            "unknown_id",
            format!("no database query `{other}`; see docs/protocol.md for the reach/db/** queryables"),
        )),
    }
}

fn same_kappas(a: &[f64], b: &[f64]) -> bool {
    let mut b = b.to_vec();
    b.sort_by(f64::total_cmp);
    a.len() == b.len() && a.iter().zip(&b).all(|(x, y)| (x - y).abs() <= primitives::KAPPA_TOLERANCE)
}

fn parse_id(s: &str) -> Result<i64, ErrorReply> {
    s.parse().map_err(|_| bad_request(format!("`{s}` is not an id (an integer)")))
}

fn current(shared: &Shared) -> Result<Arc<Loaded>, ErrorReply> {
    shared.loaded.read().unwrap_or_else(|p| p.into_inner()).clone().ok_or_else(|| {
        ErrorReply::new(
            "unavailable",
            "no motion database has been built yet: start one with reach/db/build/start",
        )
    })
}

fn level_param(query: &Query, db: &MotionDatabase) -> Result<usize, ErrorReply> {
    match param(query, "level") {
        None | Some("deepest") => Ok(db.level_count()),
        Some(s) => {
            let l: usize = s.parse().map_err(|_| {
                bad_request(format!("level={s}: expected 1..={} or `deepest`", db.level_count()))
            })?;
            db.level(l).map_err(error_reply)?;
            Ok(l)
        }
    }
}

fn node_reply(db: &MotionDatabase, level: usize, index: usize) -> Result<api::NodeReply, ErrorReply> {
    let l = db.level(level).map_err(error_reply)?;
    let n = l.node(index);
    let names = db.demonstrations();
    Ok(api::NodeReply {
        index,
        id: n.id().0,
        samples: n.sample_count(),
        mean_distance: n.mean_distance(),
        state: n.representative(),
        representative: contract::representative_name(n.representative_kind()).into(),
        demonstrations: n.demonstrations().iter().map(|&d| names[d as usize].name.clone()).collect(),
        mean_torque: (0..db.time_scales().len()).map(|k| n.mean_torque_at(k).to_vec()).collect(),
        mean_duration_s: (0..db.time_scales().len()).map(|k| n.mean_duration_s_at(k)).collect(),
    })
}

fn level_reply(db: &MotionDatabase, level: usize) -> Result<api::LevelReply, Error> {
    let l = db.level(level)?;
    let mut nodes = Vec::with_capacity(l.node_count());
    let mut edges = Vec::new();
    for i in 0..l.node_count() {
        nodes.push(node_reply(db, level, i).map_err(|e| Error::InvalidValue {
            field: "node",
            value: i.to_string(),
            expected: e.error,
        })?);
        for t in l.transitions(i) {
            edges.push(api::EdgeReply { from: i, to: t.to, count: t.count, probability: t.probability });
        }
    }
    Ok(api::LevelReply { level, time_scales: db.time_scales().to_vec(), nodes, edges })
}

/// Register a build job in the store and run it in the background.
async fn start_build(shared: &Arc<Shared>, req: api::BuildRequest) -> Result<api::BuildJob, ErrorReply> {
    let params = serde_json::to_value(&req).map_err(|e| ErrorReply::new("internal", e.to_string()))?;
    let summary = with_store(shared, move |s| {
        let cmp_set = s.cmp_set()?;
        s.add_motion_database(&NewMotionDatabase {
            parameters: params,
            status: BuildStatus::Building,
            cmp_set,
            data: None,
            error: None,
        })
    })
    .await?;
    let job = api::BuildJob {
        job: summary.id,
        status: BuildStatus::Building,
        levels_done: 0,
        error: None,
        cmps: Vec::new(),
        time_scales: Vec::new(),
        left_out: Vec::new(),
        statistics: None,
        build_seconds: None,
    };
    shared.jobs.lock().unwrap_or_else(|p| p.into_inner()).insert(job.job, job.clone());
    *shared.last_request.lock().unwrap_or_else(|p| p.into_inner()) = Some(req.clone());
    let shared2 = shared.clone();
    tokio::task::spawn_blocking(move || run_build(&shared2, summary.id, &req));
    Ok(job)
}

fn update_job(shared: &Shared, id: i64, f: impl FnOnce(&mut api::BuildJob)) {
    if let Some(j) = shared.jobs.lock().unwrap_or_else(|p| p.into_inner()).get_mut(&id) {
        f(j);
    }
}

/// The build itself, on a blocking thread with its own store connection (WAL lets queries go on).
fn run_build(shared: &Arc<Shared>, id: i64, req: &api::BuildRequest) {
    let _one_at_a_time = shared.build_lock.lock().unwrap_or_else(|p| p.into_inner());
    let started = Instant::now();
    // A panic in the build (a bug, not bad input: that is refused above) fails the job instead of leaving
    // it "building" and the thread dead.
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| build_from_store(shared, id, req)))
        .unwrap_or_else(|panic| {
            let what = panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            Err(Error::InvalidValue {
                field: "build",
                value: format!("job {id}"),
                expected: format!("a build that completes (it panicked: {what}; please report it)"),
            })
        });
    let mut store =
        match Store::open_file(&shared.store_path, StoreOptions { quick_check: false, ..Default::default() })
        {
            Ok(s) => s,
            Err(e) => {
                tracing::error!("build {id}: cannot reopen the store: {e}");
                return;
            }
        };
    match result {
        Ok((db, cmps, time_scales, left_out)) => {
            let bytes = db.to_bytes();
            if let Err(e) = store.update_motion_database(id, BuildStatus::Ready, Some(&bytes), None) {
                tracing::error!("build {id}: cannot store the result: {e}");
                update_job(shared, id, |j| {
                    j.status = BuildStatus::Failed;
                    j.error = Some(e.to_string());
                });
                return;
            }
            let stats = contract::wire_statistics(db.statistics());
            let secs = started.elapsed().as_secs_f64();
            tracing::info!(
                "build {id}: {} samples, {} levels in {secs:.2} s",
                db.sample_count(),
                db.level_count()
            );
            update_job(shared, id, |j| {
                j.status = BuildStatus::Ready;
                j.levels_done = stats.levels;
                j.cmps = cmps;
                j.time_scales = time_scales;
                j.left_out = left_out;
                j.statistics = Some(stats);
                j.build_seconds = Some(secs);
            });
            *shared.loaded.write().unwrap_or_else(|p| p.into_inner()) = Some(Arc::new(Loaded { id, db }));
        }
        Err(e) => {
            tracing::warn!("build {id} failed: {e}");
            let _ = store.update_motion_database(id, BuildStatus::Failed, None, Some(&e.to_string()));
            update_job(shared, id, |j| {
                j.status = BuildStatus::Failed;
                j.error = Some(e.to_string());
            });
        }
    }
}

type Built = (MotionDatabase, Vec<String>, Vec<f64>, Vec<api::LeftOutCmp>);

fn build_from_store(shared: &Shared, id: i64, req: &api::BuildRequest) -> Result<Built, Error> {
    let store =
        Store::open_file(&shared.store_path, StoreOptions { quick_check: false, ..Default::default() })?;
    let filter = CmpFilter {
        kind: if req.include_synthesized { None } else { Some(ProvenanceKind::Demonstrated) },
        ..Default::default()
    };
    let records = store.list_cmps(&filter)?;
    drop(store);
    let mut cmps = Vec::with_capacity(records.len());
    for r in records {
        let cmp: Cmp = serde_json::from_value(r.body).map_err(|e| Error::InvalidValue {
            field: "cmp body",
            value: r.name.clone(),
            expected: format!("a CMP in the primitives format ({e})"),
        })?;
        cmps.push((r.name, cmp));
    }
    let (library, time_scales, left_out) = library_from_cmps(&cmps, req.parameters.sampling_interval_s)?;
    for l in &left_out {
        tracing::info!("build {id}: CMP {} left out: {}", l.name, l.reason);
    }
    let left_out: Vec<api::LeftOutCmp> =
        left_out.into_iter().map(|l| api::LeftOutCmp { name: l.name, reason: l.reason }).collect();
    let progress_key = shared.keys.db(leaf::BUILD_PROGRESS);
    let db = MotionDatabase::build_with_progress(
        &library,
        &contract::build_parameters(&req.parameters),
        &mut |p| {
            update_job(shared, id, |j| j.levels_done = p.level);
            let msg = api::BuildProgressMessage {
                job: id,
                level: p.level,
                nodes: p.nodes,
                tree_nodes: p.tree_nodes,
            };
            let _ = shared
                .session
                .put(&progress_key, encode_json(&msg))
                .encoding(json_encoding(schema::BUILD_PROGRESS))
                .wait();
        },
    )?;
    let used = library.names().to_vec();
    Ok((db, used, time_scales, left_out))
}

/// A CMP was written or deleted: rebuild after the debounce, if a build exists to refresh.
fn cmps_changed(shared: &Shared) {
    if shared.auto_rebuild && shared.last_request.lock().unwrap_or_else(|p| p.into_inner()).is_some() {
        *shared.rebuild_pending.lock().unwrap_or_else(|p| p.into_inner()) = Some(Instant::now());
    }
}

async fn rebuild_loop(shared: Arc<Shared>, debounce: Duration) {
    loop {
        tokio::time::sleep(debounce.min(Duration::from_millis(200))).await;
        let due = {
            let mut p = shared.rebuild_pending.lock().unwrap_or_else(|p| p.into_inner());
            match *p {
                Some(t) if t.elapsed() >= debounce => {
                    *p = None;
                    true
                }
                _ => false,
            }
        };
        if due {
            let req = shared.last_request.lock().unwrap_or_else(|p| p.into_inner()).clone();
            if let Some(req) = req {
                match start_build(&shared, req).await {
                    Ok(job) => {
                        tracing::info!("CMPs changed: rebuilding the motion database (job {})", job.job)
                    }
                    Err(e) => tracing::warn!("automatic rebuild not started: {e}"),
                }
            }
        }
    }
}

/// Store run streams whose executor is lost as aborted runs with the samples they hold: at once when the
/// executor's liveliness token disappears (a killed process's within milliseconds, a stopped one's when
/// zenoh's lease ends), and when no chunk arrived for `stall` (an executor whose token went while this
/// process was down, or whose writer is stuck). Streams left open by an earlier database process are
/// checked against the live tokens when this one starts.
async fn watch_streams(shared: Arc<Shared>, stall: Duration) {
    let tokens = shared.keys.alive("executor", "*");
    let subscriber = match shared.session.liveliness().declare_subscriber(&tokens).history(true).await {
        Ok(s) => s,
        Err(e) => {
            tracing::error!(
                "cannot watch {tokens}: executors lost mid-run are only noticed by their stall ({e})"
            );
            return run_stall_checks(shared, stall).await;
        }
    };
    let started = Instant::now();
    let mut live: std::collections::HashSet<String> = std::collections::HashSet::new();
    let mut startup_checked = false;
    let mut tick = tokio::time::interval(Duration::from_millis(250));
    loop {
        tokio::select! {
            sample = subscriber.recv_async() => {
                let Ok(sample) = sample else { return };
                let key = sample.key_expr().as_str().to_string();
                if sample.kind() == protocol::zenoh::sample::SampleKind::Delete {
                    live.remove(&key);
                    let why = format!("its liveliness token {key} disappeared");
                    close_streams(&shared, move |s| s.executor == key, &why).await;
                } else {
                    live.insert(key);
                }
            }
            _ = tick.tick() => {
                // Tokens of live executors arrive as history within moments of the subscription.
                if !startup_checked && started.elapsed() >= Duration::from_secs(2) {
                    startup_checked = true;
                    let live = live.clone();
                    close_streams(&shared, move |s| !live.contains(&s.executor), "its liveliness token was gone when the database started").await;
                }
                stall_check(&shared, stall).await;
            }
        }
    }
}

async fn run_stall_checks(shared: Arc<Shared>, stall: Duration) {
    loop {
        tokio::time::sleep(Duration::from_millis(250)).await;
        stall_check(&shared, stall).await;
    }
}

/// Streams whose last chunk is older than `stall`, counted from this process's start at the earliest (a
/// stream left by an earlier process gets its executor the whole `stall` to resume).
async fn stall_check(shared: &Arc<Shared>, stall: Duration) {
    let now = crate::store::now_unix_ms();
    let cutoff = now - stall.as_millis() as i64;
    let since = shared.started_unix_ms;
    close_streams(
        shared,
        move |s| s.last_unix_ms.max(since) < cutoff,
        &format!("no chunk of its run arrived for {stall:?}"),
    )
    .await;
}

/// Store the open streams `which` selects as aborted runs, saying `why` the executor is taken for lost.
async fn close_streams(
    shared: &Arc<Shared>,
    which: impl Fn(&crate::store::OpenStream) -> bool + Send + 'static,
    why: &str,
) {
    let why = why.to_string();
    let result = with_store(shared, move |s| {
        let ids: Vec<i64> = s.open_streams()?.iter().filter(|o| which(o)).map(|o| o.id).collect();
        if ids.is_empty() {
            return Ok(Vec::new());
        }
        s.close_lost_streams(&ids, &why)
    })
    .await;
    match result {
        Ok(lost) => {
            for l in lost {
                tracing::warn!(
                    "run stream {}: executor lost; stored as aborted run {} with {} samples",
                    l.stream,
                    l.run,
                    l.rows
                );
            }
        }
        Err(e) => tracing::error!("storing the runs of lost executors: {e}"),
    }
}
