//! The database process over zenoh: put / get / list / delete, build jobs, motion-database queries,
//! automatic rebuilds, concurrent clients and clear errors — against the real binary and a real SQLite file.

use std::time::Duration;

use primitives::{Cmp, Dmp, DmpConfig, Regression};
use protocol::client::DbClient;
use protocol::msg::db::{
    BuildParameters, BuildRequest, BuildStatus, NearestRequest, NewCmp, NewDemonstration, Provenance,
};
use protocol::Keys;
use test_support::fixtures::min_jerk;
use test_support::process::Process;

fn start(dir: &std::path::Path) -> Process {
    let dir = dir.to_str().expect("a UTF-8 temporary directory");
    Process::start_listening("database", &["run", "--rebuild-debounce-ms", "100", "--data-dir", dir], &[])
}

/// A 2-DoF reach from `a` to `b` over 1 s with torques learned at κ = 1, 2, 3 (synthetic torques:
/// what a controller would need, here simply proportional to the acceleration plus an offset).
fn reach_cmp(a: [f64; 2], b: [f64; 2], via: f64) -> Cmp {
    let n = 201;
    let times: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let q: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            let s = min_jerk(t);
            let bump = via * (std::f64::consts::PI * t).sin();
            vec![a[0] + (b[0] - a[0]) * s + bump, a[1] + (b[1] - a[1]) * s]
        })
        .collect();
    let config = DmpConfig::default();
    let (dmp, _) = Dmp::fit(&times, &q, &config, Regression::default()).unwrap();
    let mut cmp = Cmp::new(dmp);
    for kappa in [1.0, 2.0, 3.0] {
        let t: Vec<f64> = times.iter().map(|t| t * kappa).collect();
        let tau: Vec<Vec<f64>> = q.iter().map(|row| vec![5.0 + row[0] / kappa, -2.0 + row[1]]).collect();
        cmp.fit_torque(kappa, &t, &tau, &config, Regression::default()).unwrap();
    }
    cmp
}

fn new_cmp(name: &str, demo: &str, cmp: &Cmp) -> NewCmp {
    NewCmp {
        name: name.into(),
        provenance: Provenance::Demonstrated { demonstration: demo.into() },
        body: serde_json::to_value(cmp).unwrap(),
        time_scales: cmp.kappas(),
        fit_report: serde_json::json!({}),
    }
}

fn new_demo(name: &str, cmp: &Cmp) -> NewDemonstration {
    NewDemonstration {
        name: name.into(),
        metadata: serde_json::json!({"samples": 201}),
        recording: None,
        kinematic_dmp: serde_json::to_value(cmp.kinematic()).unwrap(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn database_process_serves_records_builds_and_queries() {
    let dir = tempfile::tempdir().unwrap();
    let db = start(dir.path());
    let session = test_support::session::connected_to(&[db.endpoint()]).await;
    let client = DbClient::new(&session, &Keys::default());
    protocol::session::wait_alive(&session, "reach/alive/database/**", Duration::from_secs(20))
        .await
        .unwrap();

    // Two reaches that share their middle (both pass near (0.5, 0.5)), like the paper's Fig. 4.
    let c1 = reach_cmp([0.0, 0.0], [1.0, 1.0], 0.0);
    let c2 = reach_cmp([0.0, 1.0], [1.0, 0.0], 0.0);
    for (name, c) in [("demo1", &c1), ("demo2", &c2)] {
        client.put_demonstration(new_demo(name, c), false).await.unwrap();
        client.put_cmp(new_cmp(&format!("{name}-cmp"), name, c), false).await.unwrap();
    }
    // Reading back gives the CMP exactly.
    let back: Cmp = serde_json::from_value(client.cmp("demo1-cmp").await.unwrap().body).unwrap();
    assert_eq!(back, c1);
    assert_eq!(client.demonstrations().await.unwrap().len(), 2);

    // Errors are clear: unknown names, duplicates, bodies that are not CMPs, wrong κ lists.
    let e = client.cmp("nope").await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unknown_id", "{e}");
    assert!(e.to_string().contains("nope"), "{e}");
    let e = client.put_cmp(new_cmp("demo1-cmp", "demo1", &c1), false).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "conflict", "{e}");
    let mut bad = new_cmp("bad", "demo1", &c1);
    bad.body = serde_json::json!({"weights": "no"});
    let e = client.put_cmp(bad, false).await.unwrap_err();
    assert!(e.to_string().contains("not a CMP"), "{e}");
    let mut bad = new_cmp("bad2", "demo1", &c1);
    bad.time_scales = vec![1.0];
    let e = client.put_cmp(bad, false).await.unwrap_err();
    assert!(e.to_string().contains("time_scales"), "{e}");
    let e = client.motion_info().await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unavailable", "{e}");

    // A build job: start returns at once, status reports it done.
    let req = BuildRequest::default();
    let job = client.build_and_wait(&req, Duration::from_secs(60)).await.unwrap();
    assert_eq!(job.status, BuildStatus::Ready, "{:?}", job.error);
    assert_eq!(job.time_scales, vec![1.0, 2.0, 3.0]);
    let info = client.motion_info().await.unwrap();
    assert_eq!(info.id, job.job);
    assert_eq!(info.dof, 2);
    assert_eq!(info.demonstrations, vec!["demo1-cmp", "demo2-cmp"]);
    assert!(info.staleness.added.is_empty());

    // Queries the planner needs.
    let deepest = info.levels;
    let level = client.level(None).await.unwrap();
    assert_eq!(level.level, deepest);
    for node in 0..level.nodes.len() {
        let out: f64 = level.edges.iter().filter(|e| e.from == node).map(|e| e.probability).sum();
        assert!(out == 0.0 || (out - 1.0).abs() < 1e-12, "node {node}: probabilities sum to {out}");
    }
    let start = client.endpoint("demo1-cmp", "start", deepest).await.unwrap();
    assert_eq!(start.node.representative, "start");
    // The node stores the exact start configuration (eq. 16 layout: q1, qd1, q2, qd2).
    assert!(start.node.state[0].abs() < 1e-3 && start.node.state[2].abs() < 1e-3, "{:?}", start.node.state);
    let near =
        client.nearest(deepest, &NearestRequest { state: None, q: Some(vec![1.0, 0.0]) }).await.unwrap();
    assert!(near.node.demonstrations.contains(&"demo2-cmp".to_string()), "{:?}", near.node);
    let e = client.endpoint("ghost", "start", deepest).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "unknown_id");
    let e =
        client.nearest(deepest, &NearestRequest { state: Some(vec![0.0; 3]), q: None }).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "bad_request", "{e}");
    // Finite but absurd: refused, where the search once panicked and left the client an empty reply.
    let e =
        client.nearest(deepest, &NearestRequest { state: None, q: Some(vec![1e308; 2]) }).await.unwrap_err();
    assert_eq!(e.remote().unwrap().kind, "bad_request", "{e}");
    for bad in [
        BuildRequest {
            parameters: BuildParameters { sampling_interval_s: 1e-300, ..Default::default() },
            ..req.clone()
        },
        BuildRequest {
            parameters: BuildParameters { sampling_interval_s: 1e308, ..Default::default() },
            ..req.clone()
        },
    ] {
        let e = client.start_build(&bad).await.unwrap_err();
        let r = e.remote().unwrap();
        assert!(r.kind == "bad_request" && r.error.contains("sampling_interval_s"), "{e}");
    }
    let whole =
        motion_db::MotionDatabase::from_bytes(&client.motion_database_bytes().await.unwrap()).unwrap();
    assert_eq!(whole.level_count(), deepest);

    // Adding a CMP makes the database stale and triggers a rebuild.
    let c3 = reach_cmp([1.0, 1.0], [0.0, 0.5], 0.2);
    client.put_demonstration(new_demo("demo3", &c3), false).await.unwrap();
    client.put_cmp(new_cmp("demo3-cmp", "demo3", &c3), false).await.unwrap();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    loop {
        let i = client.motion_info().await.unwrap();
        if i.id != info.id {
            assert_eq!(i.demonstrations.len(), 3);
            break;
        }
        assert!(tokio::time::Instant::now() < deadline, "no rebuild after adding a CMP");
        tokio::time::sleep(Duration::from_millis(100)).await;
    }

    // A movement taught but not learned yet does not poison the library: the rebuild leaves it out, says
    // so, and keeps every κ of the learned ones.
    let before = client.motion_info().await.unwrap().id;
    let c4 = Cmp::new(reach_cmp([0.5, 0.0], [0.5, 1.0], 0.0).kinematic().clone());
    client.put_demonstration(new_demo("demo4", &c4), false).await.unwrap();
    client.put_cmp(new_cmp("demo4-cmp", "demo4", &c4), false).await.unwrap();
    let deadline = tokio::time::Instant::now() + Duration::from_secs(30);
    let rebuilt = loop {
        let i = client.motion_info().await.unwrap();
        if i.id != before {
            break i;
        }
        assert!(tokio::time::Instant::now() < deadline, "no rebuild after adding an unlearned CMP");
        tokio::time::sleep(Duration::from_millis(100)).await;
    };
    assert_eq!(rebuilt.time_scales, vec![1.0, 2.0, 3.0]);
    assert_eq!(rebuilt.demonstrations.len(), 3, "{:?}", rebuilt.demonstrations);
    let job = client.build_status(rebuilt.id).await.unwrap();
    assert_eq!(job.left_out.len(), 1, "{job:?}");
    assert_eq!(job.left_out[0].name, "demo4-cmp");
    assert!(job.left_out[0].reason.contains("no torques"), "{job:?}");
    assert!(!job.cmps.contains(&"demo4-cmp".to_string()), "{job:?}");

    // Several concurrent clients: distinct names all land; the same name lands exactly once.
    let mut tasks = Vec::new();
    for i in 0..8 {
        let client = client.clone();
        let c = c1.clone();
        tasks.push(tokio::spawn(async move {
            let a = client.put_cmp(new_cmp(&format!("copy-{i}"), "demo1", &c), false).await.is_ok();
            let b = client.put_cmp(new_cmp("contested", "demo1", &c), false).await.is_ok();
            (a, b)
        }));
    }
    let mut distinct = 0;
    let mut contested = 0;
    for t in tasks {
        let (a, b) = t.await.unwrap();
        distinct += a as u32;
        contested += b as u32;
    }
    assert_eq!((distinct, contested), (8, 1));

    // Delete.
    client.delete_cmp("contested").await.unwrap();
    assert_eq!(client.cmp("contested").await.unwrap_err().remote().unwrap().kind, "unknown_id");
}

#[test]
fn corrupt_or_newer_store_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("reach.sqlite3");
    std::fs::write(&file, b"this is not a database, and it must survive").unwrap();
    let before = std::fs::read(&file).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_database"))
        .args(["run", "--listen", "tcp/127.0.0.1:0", "--no-multicast-scouting", "--data-dir"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("reach.sqlite3") && stderr.contains("untouched"), "{stderr}");
    assert_eq!(std::fs::read(&file).unwrap(), before);
}

/// Kills of the database process in `database_killed_at_random_instants_loses_no_acknowledged_write`:
/// this many in the suite, `REACH_DATABASE_KILLS` (e.g. 100) when set.
const SUITE_KILLS: usize = 4;
/// Joints of the rows the test streams.
const STREAM_DOF: usize = 2;
/// The liveliness token the test's streams name: no process declares it, so a restarted database stores
/// them as lost runs.
const STREAM_EXECUTOR: &str = "reach/alive/executor/crash-test";

/// Every write the database acknowledged (its reply arrived), by kind.
#[derive(Default)]
struct Acked {
    demonstrations: Vec<(String, serde_json::Value)>,
    deleted: Vec<String>,
    /// CMP name → the newest revision acknowledged for it (revisions increase store-wide).
    cmps: std::collections::HashMap<String, i64>,
    runs: Vec<protocol::msg::db::RunRecord>,
    /// Stream id → (its tag, rows acknowledged).
    streams: std::collections::BTreeMap<i64, (String, u64)>,
    builds: Vec<i64>,
    /// Acknowledged writes of every kind (each chunk, each CMP overwrite, each deletion counted).
    writes: usize,
    cmp_writes: usize,
    chunks: usize,
}

impl Acked {
    /// Record one more acknowledged write.
    fn ack(&mut self) -> &mut Self {
        self.writes += 1;
        self
    }
}

/// Rows per chunk of the test's streams.
const STREAM_CHUNK: u64 = 50;

/// Rows `from..to` of the stream tagged `tag`: each value a function of the tag and the row.
fn stream_rows(tag: &str, from: u64, to: u64) -> protocol::msg::executor::RunSamples {
    let salt = tag.bytes().fold(0u64, |h, b| h.wrapping_mul(31).wrapping_add(u64::from(b))) % 1000;
    let mut s = protocol::msg::executor::RunSamples::with_capacity(STREAM_DOF, (to - from) as usize);
    for k in from..to {
        let x = k as f64 + salt as f64 * 1e-3;
        s.seq.push(k);
        s.time.push(k as f64 * 1e-3);
        for j in 0..STREAM_DOF {
            s.q_desired.push(x + j as f64);
            s.q.push(x - j as f64);
            s.tau_commanded.push(0.5 * x);
            s.tau_ff.push(-x);
        }
        s.tracking_error.push(x * 1e-6);
    }
    s
}

/// A tiny xorshift: the kill instants, reproducible from the printed seed.
struct Rng(u64);
impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0 % n
    }
}

/// Open the store the killed process left (as the next process would) and check it: `PRAGMA
/// integrity_check`, and every acknowledged write there. Returns the builds it finds `building`.
fn verify_after_kill(dir: &std::path::Path, acked: &Acked) -> Vec<i64> {
    use database::store::{MotionDatabaseFilter, RunFilter};
    let store = database::Store::open(dir).expect("the store opens after the kill");
    store.integrity_check().expect("PRAGMA integrity_check");
    for (name, metadata) in &acked.demonstrations {
        let d = store.get_demonstration(name).unwrap_or_else(|e| panic!("acknowledged {name} lost: {e}"));
        assert_eq!(&d.metadata, metadata, "{name}");
    }
    for name in &acked.deleted {
        assert!(store.get_demonstration(name).is_err(), "{name}: its deletion was acknowledged");
    }
    for (name, revision) in &acked.cmps {
        let c = store.get_cmp(name).unwrap_or_else(|e| panic!("acknowledged CMP {name} lost: {e}"));
        assert!(
            c.revision >= *revision,
            "{name}: revision {} older than the acknowledged {revision}",
            c.revision
        );
    }
    for run in &acked.runs {
        assert_eq!(&store.get_run(run.id).unwrap_or_else(|e| panic!("run {} lost: {e}", run.id)), run);
    }
    for (&stream, (tag, rows)) in &acked.streams {
        let held = store.run_stream_samples(stream).unwrap_or_else(|e| panic!("stream {stream} lost: {e}"));
        assert!(held.len() as u64 >= *rows, "stream {stream}: {} rows held, {rows} acknowledged", held.len());
        assert_eq!(held, stream_rows(tag, 0, held.len() as u64), "stream {stream}: rows damaged");
    }
    for &id in &acked.builds {
        store.get_motion_database(id).unwrap_or_else(|e| panic!("build {id} lost: {e}"));
    }
    let runs = store.list_runs(&RunFilter::default()).unwrap();
    assert!(runs.len() >= acked.runs.len());
    store
        .list_motion_databases(&MotionDatabaseFilter { status: Some(BuildStatus::Building) })
        .unwrap()
        .into_iter()
        .map(|b| b.id)
        .collect()
}

/// Write through `db` on four writers at once — demonstrations (some deleted), CMPs overwritten, runs, a
/// run stream, builds (and the automatic rebuilds the CMP writes trigger) — recording every
/// acknowledgement in `acked`, until `stop`.
fn spawn_writers(
    db: &DbClient,
    round: usize,
    cmps: &[Cmp],
    acked: &std::sync::Arc<std::sync::Mutex<Acked>>,
    stop: &std::sync::Arc<std::sync::atomic::AtomicBool>,
) -> Vec<tokio::task::JoinHandle<()>> {
    use protocol::msg::db::{NewRun, RunBegin, RunChunk};
    use protocol::msg::executor::{Controller, RunOutcome};
    use std::sync::atomic::Ordering;
    let mut tasks = Vec::new();
    {
        let (db, acked, stop, cmps) = (db.clone(), acked.clone(), stop.clone(), cmps.to_vec());
        tasks.push(tokio::spawn(async move {
            for i in 0.. {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let name = format!("k{round:03}-d{i:04}");
                let c = &cmps[i % cmps.len()];
                let mut demo = new_demo(&name, c);
                demo.metadata = serde_json::json!({"round": round, "i": i});
                if db.put_demonstration(demo.clone(), false).await.is_err() {
                    continue;
                }
                acked.lock().unwrap().ack().demonstrations.push((name.clone(), demo.metadata));
                if i % 4 == 0 {
                    let pool = format!("pool-{}", i % 3);
                    if let Ok(rec) = db.put_cmp(new_cmp(&pool, &name, c), true).await {
                        let mut a = acked.lock().unwrap();
                        a.ack().cmp_writes += 1;
                        let r = a.cmps.entry(pool).or_default();
                        *r = (*r).max(rec.revision);
                    }
                } else if i % 4 == 1 {
                    // Sent, its deletion may take effect unacknowledged: no longer a write to find.
                    acked.lock().unwrap().demonstrations.retain(|(n, _)| n != &name);
                    if db.delete_demonstration(&name).await.is_ok() {
                        acked.lock().unwrap().ack().deleted.push(name);
                    }
                }
            }
        }));
    }
    {
        let (db, acked, stop) = (db.clone(), acked.clone(), stop.clone());
        tasks.push(tokio::spawn(async move {
            for i in 0.. {
                if stop.load(Ordering::Relaxed) {
                    return;
                }
                let run = NewRun {
                    cmp: "base".into(),
                    controller: Controller::High,
                    time_scale: 1.0,
                    outcome: RunOutcome::Completed,
                    tracking: serde_json::json!({"round": round, "i": i}),
                    recording: Some(format!("runs/k{round}-{i}.mcap")),
                    started_unix_ms: i,
                    finished_unix_ms: i + 1,
                };
                if let Ok(rec) = db.add_run(&run).await {
                    acked.lock().unwrap().ack().runs.push(rec);
                }
            }
        }));
    }
    {
        let (db, acked, stop) = (db.clone(), acked.clone(), stop.clone());
        tasks.push(tokio::task::spawn_blocking(move || {
            for s in 0.. {
                let tag = format!("k{round:03}-s{s}");
                let begin = RunBegin {
                    executor: STREAM_EXECUTOR.into(),
                    cmp: "base".into(),
                    controller: Controller::High,
                    time_scale: 1.0,
                    dof: STREAM_DOF,
                    tracking: serde_json::json!({"tag": tag}),
                    started_unix_ms: 0,
                };
                let stream = loop {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    if let Ok(s) = db.begin_run_blocking(&begin) {
                        break s.stream;
                    }
                };
                acked.lock().unwrap().ack().streams.insert(stream, (tag.clone(), 0));
                let mut rows = 0;
                while rows < 20 * STREAM_CHUNK {
                    if stop.load(Ordering::Relaxed) {
                        return;
                    }
                    let chunk = RunChunk {
                        stream,
                        first_row: rows,
                        samples: stream_rows(&tag, rows, rows + STREAM_CHUNK),
                    };
                    match db.run_chunk_blocking(&chunk) {
                        Ok(ack) => {
                            rows = ack.rows;
                            let mut a = acked.lock().unwrap();
                            a.ack().chunks += 1;
                            a.streams.insert(stream, (tag.clone(), rows));
                        }
                        // Stored as a lost run by a restarted database (no process declares the
                        // stream's executor): the next stream.
                        Err(e) if e.kind() == protocol::msg::kind::CONFLICT => break,
                        Err(_) => {}
                    }
                }
            }
        }));
    }
    {
        let (db, acked, stop) = (db.clone(), acked.clone(), stop.clone());
        tasks.push(tokio::spawn(async move {
            while !stop.load(Ordering::Relaxed) {
                if let Ok(job) = db.start_build(&BuildRequest::default()).await {
                    acked.lock().unwrap().ack().builds.push(job.job);
                }
                tokio::time::sleep(Duration::from_millis(150)).await;
            }
        }));
    }
    tasks
}

/// The database process SIGKILLed at random instants while four clients write to it: after each kill the
/// file passes `PRAGMA integrity_check` and holds every write that was acknowledged; the restarted process
/// marks the builds the kill interrupted failed, saying so, and builds again on request.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn database_killed_at_random_instants_loses_no_acknowledged_write() {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Arc, Mutex};
    let kills: usize = std::env::var("REACH_DATABASE_KILLS").map_or(SUITE_KILLS, |v| v.parse().unwrap());
    let seed: u64 = std::env::var("REACH_DATABASE_KILLS_SEED").map_or_else(
        |_| std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().as_nanos() as u64 | 1,
        |v| v.parse().unwrap(),
    );
    let mut rng = Rng(seed);
    let dir = tempfile::tempdir().unwrap();
    let cmps: Vec<Cmp> =
        (0..3).map(|k| reach_cmp([0.0, k as f64 * 0.2], [1.0, 1.0], 0.1 * k as f64)).collect();
    let acked = Arc::new(Mutex::new(Acked::default()));
    let mut interrupted: Vec<i64> = Vec::new();
    let (mut interrupted_total, mut ready_seen) = (0, 0);
    let mut restarts = Vec::new();
    let mut delays = Vec::new();
    for round in 0..=kills {
        let started = std::time::Instant::now();
        let mut db_process = start(dir.path());
        let session = test_support::session::connected_to(&[db_process.endpoint()]).await;
        let mut db = DbClient::new(&session, &Keys::default());
        db.timeout = Duration::from_secs(3);
        let deadline = std::time::Instant::now() + Duration::from_secs(60);
        while db.demonstrations().await.is_err() {
            assert!(
                std::time::Instant::now() < deadline,
                "round {round}: the database did not answer in 60 s"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        restarts.push(started.elapsed());
        // The builds the last kill cut short: failed, with the reason.
        for &id in &interrupted {
            let job = db.build_status(id).await.unwrap();
            assert_eq!(job.status, BuildStatus::Failed, "round {round}: build {id} after the kill: {job:?}");
            assert_eq!(job.error.as_deref(), Some(database::node::INTERRUPTED_BUILD), "{job:?}");
        }
        interrupted_total += interrupted.len();
        if round == 0 {
            let base = reach_cmp([0.0, 0.0], [1.0, 1.0], 0.0);
            db.put_demonstration(new_demo("base", &base), false).await.unwrap();
            db.put_cmp(new_cmp("base", "base", &base), false).await.unwrap();
        }
        if round == kills {
            // Restartable: a build on request completes.
            let job = db.build_and_wait(&BuildRequest::default(), Duration::from_secs(120)).await.unwrap();
            assert_eq!(job.status, BuildStatus::Ready, "{job:?}");
            break;
        }
        let stop = Arc::new(AtomicBool::new(false));
        let writers = spawn_writers(&db, round, &cmps, &acked, &stop);
        let before = acked.lock().unwrap().writes;
        while acked.lock().unwrap().writes == before {
            tokio::time::sleep(Duration::from_millis(1)).await;
        }
        let delay = Duration::from_millis(rng.below(500));
        delays.push(delay);
        tokio::time::sleep(delay).await;
        db_process.signal("KILL");
        assert!(db_process.wait_exit(Duration::from_secs(10)).is_some(), "the database survived SIGKILL");
        stop.store(true, Ordering::Relaxed);
        for w in writers {
            w.await.unwrap();
        }
        drop(session);
        let a = acked.lock().unwrap();
        interrupted = verify_after_kill(dir.path(), &a);
        let ready = database::Store::open(dir.path())
            .unwrap()
            .list_motion_databases(&database::store::MotionDatabaseFilter {
                status: Some(BuildStatus::Ready),
            })
            .unwrap()
            .len();
        ready_seen = ready;
        eprintln!(
            "kill {}/{kills} after {delay:?} of writing: {} acknowledged writes so far, all there; {} builds \
             interrupted",
            round + 1,
            a.writes,
            interrupted.len()
        );
    }
    let a = acked.lock().unwrap();
    let worst_restart = restarts.iter().max().unwrap();
    eprintln!(
        "{kills} kills (seed {seed}): {} acknowledged writes ({} demonstrations kept, {} deleted, {} CMP \
         writes, {} runs, {} streams begun, {} chunks with {} rows, {} builds started), 0 lost, integrity_check ok after every kill; {} \
         builds interrupted and failed on restart, {ready_seen} ready; restart to first answer ≤ {worst_restart:?}",
        a.writes,
        a.demonstrations.len(),
        a.deleted.len(),
        a.cmp_writes,
        a.runs.len(),
        a.streams.len(),
        a.chunks,
        a.streams.values().map(|(_, r)| r).sum::<u64>(),
        a.builds.len(),
        interrupted_total,
    );
}

/// Ask the stopped or resumed database for its demonstrations with `timeout`: the error's kind and how
/// long the answer took.
async fn ask(db: &DbClient) -> (Result<usize, protocol::query::QueryError>, Duration) {
    let t = std::time::Instant::now();
    let r = db.demonstrations().await.map(|d| d.len());
    (r, t.elapsed())
}

/// A database process stopped with SIGSTOP: a client gets reach's JSON error — `timeout` — within the
/// timeout it asked for (never zenoh's bare "Timeout"), and once the process continues (SIGCONT) it
/// answers again. `REACH_STOP_BEYOND_LEASE=1` also stops it for 12 s, beyond zenoh's 10 s lease, after
/// which the link is closed and must come back.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_stopped_database_answers_timeout_in_time_and_answers_again_when_continued() {
    let dir = tempfile::tempdir().unwrap();
    let db_process = start(dir.path());
    let session = test_support::session::connected_to(&[db_process.endpoint()]).await;
    let mut db = DbClient::new(&session, &Keys::default());
    protocol::session::wait_alive(&session, "reach/alive/database/**", Duration::from_secs(20))
        .await
        .unwrap();
    db.put_demonstration(new_demo("one", &reach_cmp([0.0, 0.0], [1.0, 1.0], 0.0)), false).await.unwrap();
    let mut stops = vec![Duration::from_secs(2)];
    if std::env::var_os("REACH_STOP_BEYOND_LEASE").is_some() {
        stops.push(Duration::from_secs(12));
    }
    for stop in stops {
        db.timeout = Duration::from_secs(1);
        test_support::process::ask_while_stopped(&db_process, stop, db.timeout, || async {
            db.demonstrations().await.map(|d| d.len())
        })
        .await;
        let resumed = std::time::Instant::now();
        db.timeout = Duration::from_secs(2);
        let back = loop {
            match ask(&db).await {
                (Ok(n), _) => break n,
                (Err(e), _) => {
                    assert!(resumed.elapsed() < Duration::from_secs(30), "no answer 30 s after SIGCONT: {e}")
                }
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        assert_eq!(back, 1);
        eprintln!(
            "stopped {stop:?}: errors within the timeout; answering again {:?} after SIGCONT",
            resumed.elapsed()
        );
    }
}
