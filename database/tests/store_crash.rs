//! A writer killed with SIGKILL in the middle of large transactions leaves the store consistent: it opens
//! (quick_check passes), and every committed batch is complete and readable, with no partial batch.
//!
//! The test re-executes its own binary (`current_exe()`) running only `crash_writer_child`, which does
//! nothing unless `REACH_STORE_CRASH_WRITER_DIR` is set; then it writes batches forever until killed.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use database::store::*;
use serde_json::json;

const WRITER_ENV: &str = "REACH_STORE_CRASH_WRITER_DIR";
const RECORDS_PER_BATCH: usize = 20;
const PAYLOAD_BYTES: usize = 40_000;

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x100_0000_01b3))
}

fn payload(batch: usize, record: usize) -> String {
    let mut state = (batch * 1_000 + record) as u64 | 1;
    (0..PAYLOAD_BYTES)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            char::from(b'a' + (state % 26) as u8)
        })
        .collect()
}

fn record(batch: usize, record: usize) -> NewCmp {
    let data = payload(batch, record);
    NewCmp {
        name: format!("b{batch:06}-r{record:02}"),
        provenance: Provenance::Synthesized {
            path: vec![json!(batch), json!(record)],
            level: 1,
            from: json!(batch),
            to: json!(record),
        },
        fit_report: json!({"checksum": fnv1a(data.as_bytes()).to_string(), "bytes": data.len()}),
        body: json!({"batch": batch, "record": record, "data": data}),
        time_scales: vec![1.0, 2.0, 3.0],
    }
}

fn marker(batch: usize) -> NewDemonstration {
    NewDemonstration {
        name: format!("batch-{batch:06}"),
        metadata: json!({"records": RECORDS_PER_BATCH}),
        recording: None,
        kinematic_dmp: json!(null),
    }
}

/// The child: only active when spawned by `sigkill_during_writes_leaves_store_consistent`.
#[test]
fn crash_writer_child() {
    let Ok(dir) = std::env::var(WRITER_ENV) else { return };
    let dir = std::path::PathBuf::from(dir);
    let mut store = Store::open(&dir).unwrap();
    let first = store.list_demonstrations(&Default::default()).unwrap().len();
    for batch in first.. {
        store
            .write(|w| {
                for r in 0..RECORDS_PER_BATCH {
                    w.put_cmp(&record(batch, r), WriteMode::Create)?;
                }
                w.put_demonstration(&marker(batch), WriteMode::Create)?;
                Ok(())
            })
            .unwrap();
        if batch == first {
            std::fs::write(dir.join("writer-started"), b"1").unwrap();
        }
    }
}

fn verify(dir: &std::path::Path) -> usize {
    let store = Store::open(dir).expect("the store opens after a crash");
    store.quick_check().unwrap();
    let markers = store.list_demonstrations(&Default::default()).unwrap();
    let cmps = store.list_cmps(&Default::default()).unwrap();
    assert_eq!(cmps.len(), markers.len() * RECORDS_PER_BATCH, "a partial batch is visible");
    for (batch, m) in markers.iter().enumerate() {
        assert_eq!(m.name, format!("batch-{batch:06}"), "batches are contiguous");
    }
    for c in &cmps {
        let batch = c.body["batch"].as_u64().unwrap() as usize;
        let r = c.body["record"].as_u64().unwrap() as usize;
        assert!(batch < markers.len());
        assert_eq!(c.name, format!("b{batch:06}-r{r:02}"));
        let data = c.body["data"].as_str().unwrap();
        assert_eq!(data.len(), PAYLOAD_BYTES, "{}: truncated body", c.name);
        assert_eq!(
            c.fit_report["checksum"],
            json!(fnv1a(data.as_bytes()).to_string()),
            "{}: damaged",
            c.name
        );
        assert_eq!(data, payload(batch, r));
    }
    markers.len()
}

#[test]
fn sigkill_during_writes_leaves_store_consistent() {
    let dir = tempfile::tempdir().unwrap();
    let exe = std::env::current_exe().unwrap();
    let mut committed = 0;
    let seed = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).unwrap().subsec_nanos();
    for round in 0..3u32 {
        let started = dir.path().join("writer-started");
        let _ = std::fs::remove_file(&started);
        let mut child = Command::new(&exe)
            .args(["crash_writer_child", "--exact", "--nocapture", "--test-threads=1"])
            .env(WRITER_ENV, dir.path())
            .stdout(Stdio::null())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap();
        let deadline = Instant::now() + Duration::from_secs(120);
        while !started.exists() {
            assert!(child.try_wait().unwrap().is_none(), "the writer exited before writing");
            assert!(Instant::now() < deadline, "the writer did not commit within 120 s");
            std::thread::sleep(Duration::from_millis(5));
        }
        // Kill somewhere inside the following transactions (30-330 ms, varying per run and round).
        let delay = 30 + (seed.wrapping_mul(2_654_435_761).wrapping_add(round * 7_919) % 300) as u64;
        std::thread::sleep(Duration::from_millis(delay));
        child.kill().unwrap(); // SIGKILL on Unix
        let status = child.wait().unwrap();
        assert!(!status.success(), "the writer must have been killed, not finished");
        let wal = dir.path().join(format!("{DATABASE_FILE_NAME}-wal"));
        let wal_bytes = std::fs::metadata(&wal).map_or(0, |m| m.len());
        let now = verify(dir.path());
        eprintln!(
            "round {round}: killed after {delay} ms; WAL left {wal_bytes} bytes; {now} batches committed"
        );
        assert!(now > committed, "round {round}: no batch committed ({now})");
        committed = now;
    }
}
