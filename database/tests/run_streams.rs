//! Runs streamed while they execute (real SQLite file): chunks append exactly once whatever is resent, a
//! gap or a bad shape is refused, a lost executor's stream becomes an aborted run holding every row that
//! arrived, a finished stream is stored exactly as `add_run` stores it (and replaces a run stored as lost),
//! and a build cut short by the end of a process is failed on the next open, ready to start again.

use database::store::*;
use database::{Error, RecordKind};
use protocol::msg::db::{RunBegin, RunChunk};
use protocol::msg::executor::RunSamples;
use serde_json::json;

const DOF: usize = 2;

fn store_with_cmp(dir: &tempfile::TempDir) -> Store {
    let mut store = Store::open(dir.path()).unwrap();
    store
        .put_demonstration(
            &NewDemonstration {
                name: "reach".into(),
                metadata: json!({}),
                recording: None,
                kinematic_dmp: json!({}),
            },
            WriteMode::Create,
        )
        .unwrap();
    store
        .put_cmp(
            &NewCmp {
                name: "reach".into(),
                provenance: Provenance::Demonstrated { demonstration: "reach".into() },
                body: json!({}),
                time_scales: vec![],
                fit_report: json!({}),
            },
            WriteMode::Create,
        )
        .unwrap();
    store
}

fn begin() -> RunBegin {
    RunBegin {
        executor: "reach/alive/executor/lwr".into(),
        cmp: "reach".into(),
        controller: Controller::High,
        time_scale: 1.0,
        dof: DOF,
        tracking: json!({"job": 7, "gains": {"damping": 0.7}}),
        started_unix_ms: 1_000,
    }
}

/// Rows `from..to` of a run: every value a function of the row, so any row can be checked.
fn rows(from: usize, to: usize) -> RunSamples {
    let mut s = RunSamples::with_capacity(DOF, to - from);
    for k in from..to {
        let x = k as f64;
        s.seq.push(k as u64 + 100);
        s.time.push(x * 1e-3);
        for j in 0..DOF {
            s.q_desired.push(x + j as f64);
            s.q.push(x - j as f64);
            s.tau_commanded.push(2.0 * x);
            s.tau_ff.push(-x);
        }
        s.tracking_error.push(x * 1e-6);
    }
    s
}

fn chunk(stream: i64, from: usize, to: usize) -> RunChunk {
    RunChunk { stream, first_row: from as u64, samples: rows(from, to) }
}

#[test]
fn a_lost_executors_stream_is_an_aborted_run_with_every_row_that_arrived() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = store_with_cmp(&dir);
    let s = store.begin_run_stream(&begin()).unwrap();
    assert_eq!(store.append_run_chunk(&chunk(s, 0, 100)).unwrap(), 100);
    // Sent again after a lost reply, and overlapping: nothing twice.
    assert_eq!(store.append_run_chunk(&chunk(s, 0, 100)).unwrap(), 100);
    assert_eq!(store.append_run_chunk(&chunk(s, 50, 250)).unwrap(), 250);
    // A heartbeat.
    assert_eq!(
        store.append_run_chunk(&RunChunk { stream: s, first_row: 250, samples: rows(0, 0) }).unwrap(),
        250
    );
    // A gap, a wrong dof, a non-finite value: refused, nothing stored.
    let e = store.append_run_chunk(&chunk(s, 300, 310)).unwrap_err();
    assert!(matches!(e, Error::InvalidValue { field: "first_row", .. }), "{e}");
    let mut bad = chunk(s, 250, 260);
    bad.samples.q.pop();
    let e = store.append_run_chunk(&bad).unwrap_err();
    assert!(e.to_string().contains("q ="), "{e}");
    let mut bad = chunk(s, 250, 260);
    bad.samples.time[3] = f64::NAN;
    assert!(store.append_run_chunk(&bad).is_err());
    let e = store.append_run_chunk(&chunk(999, 0, 1)).unwrap_err();
    assert!(matches!(e, Error::NotFound { kind: RecordKind::RunStream, .. }), "{e}");

    assert_eq!(store.open_streams().unwrap().len(), 1);
    let lost =
        store.close_lost_streams(&[s], "its liveliness token reach/alive/executor/lwr disappeared").unwrap();
    assert_eq!(lost.len(), 1);
    assert_eq!(lost[0].rows, 250);
    assert!(store.open_streams().unwrap().is_empty());
    // Closing again does nothing.
    assert!(store.close_lost_streams(&[s], "again").unwrap().is_empty());

    let run = store.get_run(lost[0].run).unwrap();
    let RunOutcome::Aborted(reason) = &run.outcome else { panic!("{run:?}") };
    assert!(reason.starts_with("executor lost: its liveliness token"), "{reason}");
    assert!(reason.contains("250 samples, up to t = 0.249 s"), "{reason}");
    assert_eq!(run.tracking["job"], json!(7));
    assert_eq!(run.tracking["samples"], json!(250));
    assert_eq!(run.recording, None);
    assert_eq!(run.started_unix_ms, 1_000);
    assert_eq!(store.stream_run_samples(run.id).unwrap(), rows(0, 250));
    assert_eq!(
        store.list_runs(&RunFilter { completed: Some(false), ..Default::default() }).unwrap().len(),
        1
    );

    // The executor was not lost after all: its chunks are refused as closed, its finish replaces the run.
    let e = store.append_run_chunk(&chunk(s, 250, 260)).unwrap_err();
    assert!(matches!(e, Error::StreamClosed { .. }), "{e}");
    let finished = NewRun {
        cmp: "reach".into(),
        controller: Controller::High,
        time_scale: 1.0,
        outcome: RunOutcome::Completed,
        tracking: json!({"job": 7, "summary": {"sum_mean": 1.5}}),
        recording: Some("runs/job-7.mcap".into()),
        started_unix_ms: 1_000,
        finished_unix_ms: 5_000,
    };
    let rec = store.finish_run_stream(s, &finished).unwrap();
    assert_eq!(rec.id, run.id, "the executor's account keeps the id");
    assert_eq!(rec.outcome, RunOutcome::Completed);
    assert_eq!(store.list_runs(&RunFilter::default()).unwrap().len(), 1);
    let e = store.stream_run_samples(rec.id).unwrap_err();
    assert!(e.to_string().contains("runs/job-7.mcap"), "{e}");
}

#[test]
fn a_finished_stream_is_stored_as_add_run_stores_it_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = store_with_cmp(&dir);
    let run = NewRun {
        cmp: "reach".into(),
        controller: Controller::LowWithFeedForward,
        time_scale: 2.0,
        outcome: RunOutcome::Completed,
        tracking: json!({"job": 3, "summary": {"sum_mean": 0.25}, "samples": 400}),
        recording: Some("runs/job-3.mcap".into()),
        started_unix_ms: 10,
        finished_unix_ms: 20,
    };
    let plain = store.add_run(&run).unwrap();
    let s = store.begin_run_stream(&begin()).unwrap();
    store.append_run_chunk(&chunk(s, 0, 400)).unwrap();
    let streamed = store.finish_run_stream(s, &run).unwrap();
    assert_eq!(RunRecord { id: plain.id, ..streamed.clone() }, plain, "the same record as run/add");
    assert!(store.open_streams().unwrap().is_empty());
    let e = store.finish_run_stream(s, &run).unwrap_err();
    assert!(matches!(e, Error::NotFound { kind: RecordKind::RunStream, .. }), "{e}");
    // A lost run deleted takes its samples with it.
    let s = store.begin_run_stream(&begin()).unwrap();
    store.append_run_chunk(&chunk(s, 0, 10)).unwrap();
    let lost = store.close_lost_streams(&[s], "gone").unwrap();
    store.delete_run(lost[0].run).unwrap();
    assert!(store.stream_run_samples(lost[0].run).is_err());
    // A stream of an unknown CMP is refused at once.
    let e = store.begin_run_stream(&RunBegin { cmp: "ghost".into(), ..begin() }).unwrap_err();
    assert!(matches!(e, Error::NotFound { kind: RecordKind::Cmp, .. }), "{e}");
}

#[test]
fn builds_cut_short_are_failed_with_a_reason_when_the_store_is_next_opened() {
    let dir = tempfile::tempdir().unwrap();
    let mut store = store_with_cmp(&dir);
    let building = store
        .add_motion_database(&NewMotionDatabase {
            parameters: json!({}),
            status: BuildStatus::Building,
            cmp_set: vec![],
            data: None,
            error: None,
        })
        .unwrap();
    let failed = store
        .add_motion_database(&NewMotionDatabase {
            parameters: json!({}),
            status: BuildStatus::Failed,
            cmp_set: vec![],
            data: None,
            error: Some("no CMPs".into()),
        })
        .unwrap();
    drop(store);
    let mut store = Store::open(dir.path()).unwrap();
    assert_eq!(store.fail_interrupted_builds("interrupted").unwrap(), vec![building.id]);
    let b = store.get_motion_database(building.id).unwrap().summary;
    assert_eq!((b.status, b.error.as_deref()), (BuildStatus::Failed, Some("interrupted")));
    assert_eq!(store.get_motion_database(failed.id).unwrap().summary.error.as_deref(), Some("no CMPs"));
    assert!(store.fail_interrupted_builds("again").unwrap().is_empty());
}
