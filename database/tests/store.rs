//! The SQLite store: CRUD per kind, unique names, filters, safe open (corrupt / newer / foreign files are
//! refused and left untouched), concurrent clients.

use std::sync::{Arc, Barrier};

use database::store::*;
use database::{Error, RecordKind};
use serde_json::json;

fn demonstration(name: &str) -> NewDemonstration {
    NewDemonstration {
        name: name.into(),
        metadata: json!({"duration_s": 2.5, "samples": 2500, "fit_error": 1e-4, "source": "sim"}),
        recording: Some(format!("recordings/{name}.mcap")),
        kinematic_dmp: json!({"weights": [0.1, -0.25, 3.5], "tau": 2.5}),
    }
}

fn demonstrated_cmp(name: &str, demo: &str) -> NewCmp {
    NewCmp {
        name: name.into(),
        provenance: Provenance::Demonstrated { demonstration: demo.into() },
        body: json!({"kinematic": {"w": [1, 2]}, "torque": {"1": [0.5], "2": [0.25]}}),
        time_scales: vec![1.0, 2.0, 3.0],
        fit_report: json!({"rmse": [0.01, 0.02, 0.03]}),
    }
}

fn synthesized_cmp(name: &str) -> NewCmp {
    NewCmp {
        name: name.into(),
        provenance: Provenance::Synthesized {
            path: vec![json!(3), json!(17), json!(42)],
            level: 9,
            from: json!("reach-a"),
            to: json!("reach-b"),
        },
        body: json!({}),
        time_scales: vec![1.0],
        fit_report: json!({}),
    }
}

fn run(cmp: &str, controller: Controller, outcome: RunOutcome) -> NewRun {
    NewRun {
        cmp: cmp.into(),
        controller,
        time_scale: 2.0,
        outcome,
        tracking: json!({"max_error": 0.01}),
        recording: Some("recordings/run.mcap".into()),
        started_unix_ms: 1_000,
        finished_unix_ms: 4_000,
    }
}

fn open(dir: &tempfile::TempDir) -> Store {
    Store::open(dir.path()).unwrap()
}

#[test]
fn demonstrations_put_get_list_delete() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = open(&dir);
    assert_eq!(store.schema_version().unwrap(), schema::SCHEMA_VERSION);
    assert_eq!(store.path(), dir.path().join(DATABASE_FILE_NAME));
    let stored = store.put_demonstration(&demonstration("reach-a"), WriteMode::Create).unwrap();
    assert_eq!(stored.metadata, demonstration("reach-a").metadata);
    assert_eq!(stored.kinematic_dmp, demonstration("reach-a").kinematic_dmp);
    assert_eq!(stored.recording.as_deref(), Some("recordings/reach-a.mcap"));
    assert_eq!(store.get_demonstration("reach-a").unwrap(), stored);
    store.put_demonstration(&demonstration("reach-b"), WriteMode::Create).unwrap();
    store.put_demonstration(&demonstration("other"), WriteMode::Create).unwrap();

    // A second put of the same name is refused, unless overwriting.
    let err = store.put_demonstration(&demonstration("reach-a"), WriteMode::Create).unwrap_err();
    assert!(
        matches!(&err, Error::AlreadyExists { kind: RecordKind::Demonstration, name } if name == "reach-a")
    );
    assert!(err.to_string().contains("WriteMode::Overwrite"), "{err}");
    let mut changed = demonstration("reach-a");
    changed.metadata = json!({"samples": 1});
    let overwritten = store.put_demonstration(&changed, WriteMode::Overwrite).unwrap();
    assert_eq!(overwritten.metadata, json!({"samples": 1}));
    assert_eq!(overwritten.created_unix_ms, stored.created_unix_ms);

    let all: Vec<_> =
        store.list_demonstrations(&Default::default()).unwrap().into_iter().map(|d| d.name).collect();
    assert_eq!(all, ["other", "reach-a", "reach-b"]);
    let filter = DemonstrationFilter { name_prefix: Some("reach-".into()) };
    assert_eq!(store.list_demonstrations(&filter).unwrap().len(), 2);

    store.delete_demonstration("other").unwrap();
    let err = store.get_demonstration("other").unwrap_err();
    assert!(matches!(&err, Error::NotFound { kind: RecordKind::Demonstration, name } if name == "other"));
    assert_eq!(err.to_string(), "demonstration \"other\" not found");
    assert!(matches!(store.delete_demonstration("other"), Err(Error::NotFound { .. })));
}

#[test]
fn cmps_runs_and_references() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = open(&dir);
    // A demonstrated CMP needs its demonstration.
    let err = store.put_cmp(&demonstrated_cmp("cmp-a", "reach-a"), WriteMode::Create).unwrap_err();
    assert!(matches!(err, Error::NotFound { kind: RecordKind::Demonstration, .. }), "{err}");
    store.put_demonstration(&demonstration("reach-a"), WriteMode::Create).unwrap();
    let a = store.put_cmp(&demonstrated_cmp("cmp-a", "reach-a"), WriteMode::Create).unwrap();
    let s = store.put_cmp(&synthesized_cmp("new-1"), WriteMode::Create).unwrap();
    assert!(s.revision > a.revision);
    assert_eq!(store.get_cmp("new-1").unwrap().provenance, synthesized_cmp("new-1").provenance);
    assert_eq!(store.get_cmp("cmp-a").unwrap().time_scales, vec![1.0, 2.0, 3.0]);
    assert!(matches!(
        store.put_cmp(&synthesized_cmp("new-1"), WriteMode::Create),
        Err(Error::AlreadyExists { kind: RecordKind::Cmp, .. })
    ));
    // A plan named like a taught movement cannot replace its CMP (and learned torques), even asked to;
    // a synthesized CMP can be replaced by a newer plan, and the taught one by a relearned one.
    let before = store.get_cmp("cmp-a").unwrap();
    let err = store.put_cmp(&synthesized_cmp("cmp-a"), WriteMode::Overwrite).unwrap_err();
    assert!(matches!(err, Error::TaughtName { .. }) && err.to_string().contains("cmp-a"), "{err}");
    assert_eq!(store.get_cmp("cmp-a").unwrap(), before);
    store.put_cmp(&synthesized_cmp("new-1"), WriteMode::Overwrite).unwrap();
    store.put_cmp(&demonstrated_cmp("cmp-a", "reach-a"), WriteMode::Overwrite).unwrap();

    let by_kind = |kind| {
        let filter = CmpFilter { kind: Some(kind), ..Default::default() };
        store.list_cmps(&filter).unwrap().into_iter().map(|c| c.name).collect::<Vec<_>>()
    };
    assert_eq!(by_kind(ProvenanceKind::Demonstrated), ["cmp-a"]);
    assert_eq!(by_kind(ProvenanceKind::Synthesized), ["new-1"]);
    let from_demo = CmpFilter { demonstration: Some("reach-a".into()), ..Default::default() };
    assert_eq!(store.list_cmps(&from_demo).unwrap().len(), 1);

    // The demonstration cannot go while its CMP exists.
    let err = store.delete_demonstration("reach-a").unwrap_err();
    assert!(matches!(err, Error::InUse { .. }), "{err}");
    assert!(err.to_string().contains("CMP cmp-a"), "{err}");

    // Runs.
    let err = store.add_run(&run("missing", Controller::High, RunOutcome::Completed)).unwrap_err();
    assert!(matches!(err, Error::NotFound { kind: RecordKind::Cmp, .. }), "{err}");
    let r1 = store.add_run(&run("cmp-a", Controller::High, RunOutcome::Completed)).unwrap();
    let r2 = store
        .add_run(&run("cmp-a", Controller::LowWithFeedForward, RunOutcome::Aborted("watchdog".into())))
        .unwrap();
    assert!(r2.id > r1.id);
    assert_eq!(store.get_run(r2.id).unwrap().outcome, RunOutcome::Aborted("watchdog".into()));
    assert_eq!(store.get_run(r2.id).unwrap().controller, Controller::LowWithFeedForward);
    let aborted = RunFilter { completed: Some(false), ..Default::default() };
    assert_eq!(store.list_runs(&aborted).unwrap(), vec![r2.clone()]);
    let high =
        RunFilter { controller: Some(Controller::High), cmp: Some("cmp-a".into()), ..Default::default() };
    assert_eq!(store.list_runs(&high).unwrap(), vec![r1.clone()]);
    let kappa = RunFilter { time_scale: Some(2.0), ..Default::default() };
    assert_eq!(store.list_runs(&kappa).unwrap().len(), 2);
    assert!(matches!(
        store.add_run(&run("cmp-a", Controller::Low, RunOutcome::Aborted(" ".into()))),
        Err(Error::InvalidValue { field: "outcome", .. })
    ));
    let err = store.delete_cmp("cmp-a").unwrap_err();
    assert!(err.to_string().contains("2 runs"), "{err}");
    store.delete_run(r1.id).unwrap();
    store.delete_run(r2.id).unwrap();
    assert!(matches!(store.get_run(r1.id), Err(Error::NotFound { kind: RecordKind::Run, .. })));
    store.delete_cmp("cmp-a").unwrap();
    store.delete_demonstration("reach-a").unwrap();
    assert_eq!(serde_json::to_value(Controller::LowWithFeedForward).unwrap(), json!("C_low+tau_ff"));
}

#[test]
fn invalid_values_are_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = open(&dir);
    for bad in ["", "a/b", "has space", ".hidden", "*", &"x".repeat(129)] {
        let err = store.put_demonstration(&demonstration(bad), WriteMode::Create).unwrap_err();
        assert!(matches!(err, Error::InvalidName { .. }), "{bad:?}: {err}");
    }
    let mut absolute = demonstration("ok");
    absolute.recording = Some("/etc/passwd".into());
    assert!(matches!(store.put_demonstration(&absolute, WriteMode::Create), Err(Error::InvalidValue { .. })));
    absolute.recording = Some("../outside.mcap".into());
    assert!(matches!(store.put_demonstration(&absolute, WriteMode::Create), Err(Error::InvalidValue { .. })));
    let mut kappas = synthesized_cmp("s");
    kappas.time_scales = vec![1.0, 1.0];
    assert!(matches!(store.put_cmp(&kappas, WriteMode::Create), Err(Error::InvalidValue { .. })));
    kappas.time_scales = vec![f64::NAN];
    assert!(matches!(store.put_cmp(&kappas, WriteMode::Create), Err(Error::InvalidValue { .. })));
    // Nothing was written by the failed puts.
    assert!(store.list_demonstrations(&Default::default()).unwrap().is_empty());
    assert!(store.cmp_set().unwrap().is_empty());
}

#[test]
fn motion_databases_and_staleness() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = open(&dir);
    store.put_cmp(&synthesized_cmp("one"), WriteMode::Create).unwrap();
    store.put_cmp(&synthesized_cmp("two"), WriteMode::Create).unwrap();
    let set = store.cmp_set().unwrap();
    let job = store
        .add_motion_database(&NewMotionDatabase {
            parameters: json!({"split_threshold": 0.05}),
            status: BuildStatus::Building,
            cmp_set: set.clone(),
            data: None,
            error: None,
        })
        .unwrap();
    assert_eq!(job.status, BuildStatus::Building);
    assert!(store.latest_ready_motion_database().unwrap().is_none());
    // Ready needs data; data must be a serialized motion database.
    assert!(matches!(
        store.update_motion_database(job.id, BuildStatus::Ready, None, None),
        Err(Error::InvalidValue { .. })
    ));
    assert!(matches!(
        store.update_motion_database(job.id, BuildStatus::Ready, Some(b"junk"), None),
        Err(Error::InvalidValue { field: "data", .. })
    ));
    let library = motion_db::synthetic::SyntheticLibrary::reaching(2_000).library();
    let db = motion_db::MotionDatabase::build(&library, &Default::default()).unwrap();
    let bytes = db.to_bytes();
    let ready = store.update_motion_database(job.id, BuildStatus::Ready, Some(&bytes), None).unwrap();
    assert_eq!(ready.data_bytes, Some(bytes.len() as u64));
    assert_eq!(ready.format_version, Some(motion_db::codec::FORMAT_VERSION));
    let latest = store.latest_ready_motion_database().unwrap().unwrap();
    assert_eq!(motion_db::MotionDatabase::from_bytes(latest.data.as_ref().unwrap()).unwrap(), db);
    assert!(!store.motion_database_staleness(job.id).unwrap().is_stale());

    // Adding, overwriting and removing CMPs makes it stale, and says how.
    store.put_cmp(&synthesized_cmp("three"), WriteMode::Create).unwrap();
    store.put_cmp(&synthesized_cmp("one"), WriteMode::Overwrite).unwrap();
    store.delete_cmp("two").unwrap();
    let staleness = store.motion_database_staleness(job.id).unwrap();
    assert_eq!(
        staleness,
        Staleness { added: vec!["three".into()], removed: vec!["two".into()], changed: vec!["one".into()] }
    );

    let failed = store
        .add_motion_database(&NewMotionDatabase {
            parameters: json!({}),
            status: BuildStatus::Failed,
            cmp_set: vec![],
            data: None,
            error: Some("empty library".into()),
        })
        .unwrap();
    let ready_only = MotionDatabaseFilter { status: Some(BuildStatus::Ready) };
    assert_eq!(store.list_motion_databases(&ready_only).unwrap().len(), 1);
    assert_eq!(store.list_motion_databases(&Default::default()).unwrap().len(), 2);
    store.delete_motion_database(failed.id).unwrap();
    assert!(matches!(
        store.get_motion_database(failed.id),
        Err(Error::NotFound { kind: RecordKind::MotionDatabase, .. })
    ));
}

#[test]
fn write_groups_records_into_one_transaction() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = open(&dir);
    let result: Result<(), Error> = store.write(|w| {
        w.put_demonstration(&demonstration("d1"), WriteMode::Create)?;
        w.put_demonstration(&demonstration("d1"), WriteMode::Create)?; // fails: rolls back d1 too
        Ok(())
    });
    assert!(matches!(result, Err(Error::AlreadyExists { .. })));
    assert!(matches!(store.get_demonstration("d1"), Err(Error::NotFound { .. })));
    store
        .write(|w| {
            w.put_demonstration(&demonstration("d1"), WriteMode::Create)?;
            w.put_cmp(&demonstrated_cmp("c1", "d1"), WriteMode::Create)?;
            assert_eq!(w.get_cmp("c1")?.name, "c1");
            Ok(())
        })
        .unwrap();
    assert_eq!(store.cmp_set().unwrap().len(), 1);
}

fn snapshot(path: &std::path::Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

#[test]
fn corrupt_files_are_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    // Not an SQLite database at all.
    let path = dir.path().join("garbage.sqlite3");
    std::fs::write(&path, b"this is not a database, just some text that is long enough ......").unwrap();
    let before = snapshot(&path);
    let err = Store::open_file(&path, StoreOptions::default()).unwrap_err();
    assert!(matches!(err, Error::CorruptStore { .. }), "{err}");
    assert!(err.to_string().contains("garbage.sqlite3"), "{err}");
    assert_eq!(snapshot(&path), before);

    // A real store whose pages were damaged.
    let path = dir.path().join("damaged").join(DATABASE_FILE_NAME);
    {
        let mut store = Store::open(path.parent().unwrap()).unwrap();
        for i in 0..200 {
            store.put_demonstration(&demonstration(&format!("d{i}")), WriteMode::Create).unwrap();
        }
    }
    // Closing the last connection checkpointed the WAL into the main file, so damaging it damages data.
    let mut bytes = snapshot(&path);
    assert!(bytes.len() > 8 * 4096, "store too small to damage: {}", bytes.len());
    for b in &mut bytes[2 * 4096..6 * 4096] {
        *b = 0xA5;
    }
    std::fs::write(&path, &bytes).unwrap();
    let err = Store::open_file(&path, StoreOptions::default()).unwrap_err();
    assert!(matches!(err, Error::CorruptStore { .. }), "{err}");
    assert!(err.to_string().contains(DATABASE_FILE_NAME), "{err}");
    assert_eq!(snapshot(&path), bytes, "a corrupt store must not be modified");
}

#[test]
fn newer_or_foreign_databases_are_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(DATABASE_FILE_NAME);
    drop(Store::open(dir.path()).unwrap());
    // Pretend a newer reach wrote it.
    set_user_version(&path, schema::SCHEMA_VERSION + 1);
    let before = snapshot(&path);
    let err = Store::open(dir.path()).unwrap_err();
    assert!(
        matches!(err, Error::NewerSchema { found, supported, .. } if found == schema::SCHEMA_VERSION + 1 && supported == schema::SCHEMA_VERSION),
        "{err}"
    );
    assert!(err.to_string().contains(DATABASE_FILE_NAME));
    assert_eq!(snapshot(&path), before);

    // Another program's SQLite database.
    let foreign = dir.path().join("foreign.db");
    create_foreign(&foreign);
    let before = snapshot(&foreign);
    let err = Store::open_file(&foreign, StoreOptions::default()).unwrap_err();
    assert!(matches!(err, Error::CorruptStore { .. }), "{err}");
    assert_eq!(snapshot(&foreign), before);
}

// The store deliberately offers no way to set the schema version, so the test edits the header bytes: the
// user_version is the big-endian u32 at offset 60 of an SQLite file (https://sqlite.org/fileformat.html).
fn set_user_version(path: &std::path::Path, version: i64) {
    let mut bytes = snapshot(path);
    bytes[60..64].copy_from_slice(&(version as u32).to_be_bytes());
    std::fs::write(path, bytes).unwrap();
}

// A one-table SQLite database made by another program: a store with its application_id cleared (offset 68).
fn create_foreign(path: &std::path::Path) {
    let dir = path.parent().unwrap().join("foreign-src");
    drop(Store::open(&dir).unwrap());
    let mut bytes = snapshot(&dir.join(DATABASE_FILE_NAME));
    bytes[68..72].copy_from_slice(&0u32.to_be_bytes());
    std::fs::write(path, bytes).unwrap();
}

#[test]
fn concurrent_writers_one_wins_the_others_get_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    drop(open(&dir));
    let threads = 4;
    for round in 0..10 {
        let barrier = Arc::new(Barrier::new(threads));
        let results: Vec<Result<CmpRecord, Error>> = (0..threads)
            .map(|_| {
                let barrier = barrier.clone();
                let path = dir.path().to_owned();
                std::thread::spawn(move || {
                    let mut store = Store::open(&path).unwrap();
                    barrier.wait();
                    store.put_cmp(&synthesized_cmp(&format!("same-{round}")), WriteMode::Create)
                })
            })
            .collect::<Vec<_>>()
            .into_iter()
            .map(|h| h.join().unwrap())
            .collect();
        let wins = results.iter().filter(|r| r.is_ok()).count();
        assert_eq!(wins, 1, "round {round}: {results:?}");
        for r in results.iter().filter_map(|r| r.as_ref().err()) {
            assert!(matches!(r, Error::AlreadyExists { kind: RecordKind::Cmp, .. }), "{r}");
        }
    }
    // Many distinct writes from several connections all land.
    let handles: Vec<_> = (0..threads)
        .map(|t| {
            let path = dir.path().to_owned();
            std::thread::spawn(move || {
                let mut store = Store::open(&path).unwrap();
                for i in 0..25 {
                    store.put_cmp(&synthesized_cmp(&format!("t{t}-{i}")), WriteMode::Create).unwrap();
                    store.list_cmps(&Default::default()).unwrap();
                }
            })
        })
        .collect();
    handles.into_iter().for_each(|h| h.join().unwrap());
    let store = open(&dir);
    assert_eq!(store.cmp_set().unwrap().len(), 10 + threads * 25);
    let revisions: std::collections::HashSet<_> =
        store.cmp_set().unwrap().into_iter().map(|c| c.revision).collect();
    assert_eq!(revisions.len(), 10 + threads * 25, "revisions are unique");
}

#[test]
fn concurrent_first_open_migrates_once() {
    for _ in 0..30 {
        let dir = tempfile::tempdir().unwrap();
        let barrier = Arc::new(Barrier::new(3));
        let handles: Vec<_> = (0..3)
            .map(|t| {
                let barrier = barrier.clone();
                let path = dir.path().to_owned();
                std::thread::spawn(move || {
                    barrier.wait();
                    let mut store = Store::open(&path).unwrap();
                    store.put_cmp(&synthesized_cmp(&format!("first-{t}")), WriteMode::Create).unwrap();
                    store.schema_version().unwrap()
                })
            })
            .collect();
        for h in handles {
            assert_eq!(h.join().unwrap(), schema::SCHEMA_VERSION);
        }
        assert_eq!(open(&dir).cmp_set().unwrap().len(), 3);
    }
}
