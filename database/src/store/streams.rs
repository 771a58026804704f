//! Runs streamed while they execute: the executor opens a stream when a run starts (`run/begin`), sends
//! its samples in chunks as it goes (`run/chunk`, each one committed before it is acknowledged) and, at the
//! end, stores the run exactly as `run/add` does (`run/finish`), which drops the stream. A stream whose
//! executor is lost before its end is stored as an aborted run with every row that arrived
//! ([`Store::close_lost_streams`]); its samples stay readable ([`Store::stream_run_samples`]).

use rusqlite::{params, OptionalExtension};
use serde_json::Value;

use protocol::msg::db::{RunBegin, RunChunk};
use protocol::msg::executor::RunSamples;

use super::records::*;
use super::{now_unix_ms, sql_error, Store, Writer};
use crate::error::{Error, RecordKind, Result};

/// A stream the database holds, as [`Store::open_streams`] lists it.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenStream {
    pub id: i64,
    /// The executor's liveliness token.
    pub executor: String,
    pub rows: u64,
    /// When its last chunk (or its begin) arrived.
    pub last_unix_ms: i64,
}

/// A stream stored as an aborted run.
#[derive(Debug, Clone, PartialEq)]
pub struct LostRun {
    pub stream: i64,
    pub run: i64,
    pub rows: u64,
}

struct StreamRow {
    header: RunBegin,
    rows: u64,
    last_time: Option<f64>,
    last_unix_ms: i64,
    run_id: Option<i64>,
}

fn stream_row(w: &Writer<'_>, id: i64) -> Result<StreamRow> {
    let row =
        w.tx.query_row(
            "SELECT header, rows, last_time, last_unix_ms, run_id FROM run_streams WHERE id = ?1",
            [id],
            |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, i64>(1)?,
                    r.get::<_, Option<f64>>(2)?,
                    r.get::<_, i64>(3)?,
                    r.get::<_, Option<i64>>(4)?,
                ))
            },
        )
        .optional()
        .map_err(|e| sql_error(w.path, w.options, e))?
        .ok_or_else(|| Error::NotFound { kind: RecordKind::RunStream, name: id.to_string() })?;
    let header: RunBegin = serde_json::from_str(&row.0).map_err(|e| Error::CorruptStore {
        path: w.path.to_owned(),
        detail: format!("run stream {id} header: {e}"),
    })?;
    Ok(StreamRow { header, rows: row.1 as u64, last_time: row.2, last_unix_ms: row.3, run_id: row.4 })
}

impl Store {
    /// Opens a stream for a run of a stored CMP that is starting; returns its id.
    pub fn begin_run_stream(&mut self, begin: &RunBegin) -> Result<i64> {
        if !(begin.time_scale.is_finite() && begin.time_scale > 0.0) {
            return Err(Error::InvalidValue {
                field: "time_scale",
                value: begin.time_scale.to_string(),
                expected: "a finite κ > 0".into(),
            });
        }
        if !(1..=64).contains(&begin.dof) {
            return Err(Error::InvalidValue {
                field: "dof",
                value: begin.dof.to_string(),
                expected: "1..=64 joints".into(),
            });
        }
        if begin.executor.trim().is_empty() {
            return Err(Error::InvalidValue {
                field: "executor",
                value: format!("{:?}", begin.executor),
                expected: "the executor's liveliness token, e.g. reach/alive/executor/lwr".into(),
            });
        }
        let header = serde_json::to_string(begin).expect("a RunBegin serializes");
        self.write(|w| {
            w.ctx().get_cmp(&begin.cmp)?;
            w.tx.execute(
                "INSERT INTO run_streams (executor, header, rows, last_unix_ms) VALUES (?1, ?2, 0, ?3)",
                params![begin.executor, header, now_unix_ms()],
            )
            .map_err(|e| sql_error(w.path, w.options, e))?;
            Ok(w.tx.last_insert_rowid())
        })
    }

    /// Appends a chunk's new rows (rows the stream already holds are skipped) and returns the rows held.
    /// An empty chunk only says the executor is alive.
    pub fn append_run_chunk(&mut self, chunk: &RunChunk) -> Result<u64> {
        self.write(|w| {
            let err = |e| sql_error(w.path, w.options, e);
            let s = stream_row(w, chunk.stream)?;
            if let Some(run) = s.run_id {
                return Err(Error::StreamClosed { stream: chunk.stream, run });
            }
            chunk.samples.check_shape(s.header.dof).map_err(|e| Error::InvalidValue {
                field: "samples",
                value: e.value.clone(),
                expected: e.to_string(),
            })?;
            let n = chunk.samples.len() as u64;
            if chunk.first_row > s.rows {
                return Err(Error::InvalidValue {
                    field: "first_row",
                    value: chunk.first_row.to_string(),
                    expected: format!("≤ {}, the rows stream {} holds (no gap)", s.rows, chunk.stream),
                });
            }
            let skip = (s.rows - chunk.first_row).min(n) as usize;
            let now = now_unix_ms();
            if skip < n as usize {
                let mut fresh = RunSamples::with_capacity(chunk.samples.dof, n as usize - skip);
                fresh.extend_from(&chunk.samples, skip..n as usize);
                let last_time = fresh.time.last().copied();
                w.tx.execute(
                    "INSERT INTO run_stream_chunks (stream_id, first_row, samples) VALUES (?1, ?2, ?3)",
                    params![chunk.stream, s.rows as i64, serde_json::to_string(&fresh).expect("serializes")],
                )
                .map_err(&err)?;
                w.tx.execute(
                    "UPDATE run_streams SET rows = ?2, last_time = ?3, last_unix_ms = ?4 WHERE id = ?1",
                    params![chunk.stream, (s.rows + fresh.len() as u64) as i64, last_time, now],
                )
                .map_err(&err)?;
                Ok(s.rows + fresh.len() as u64)
            } else {
                w.tx.execute(
                    "UPDATE run_streams SET last_unix_ms = ?2 WHERE id = ?1",
                    params![chunk.stream, now],
                )
                .map_err(&err)?;
                Ok(s.rows)
            }
        })
    }

    /// Stores the run a stream ended with (as [`Store::add_run`]) and drops the stream; a stream already
    /// stored as an aborted run has that run replaced by `run`, keeping its id.
    pub fn finish_run_stream(&mut self, stream: i64, run: &NewRun) -> Result<RunRecord> {
        self.write(|w| {
            let err = |e| sql_error(w.path, w.options, e);
            let s = stream_row(w, stream)?;
            // Deleting the lost run drops the stream too (ON DELETE CASCADE).
            if let Some(old) = s.run_id {
                w.ctx().delete_run(old)?;
            }
            w.tx.execute("DELETE FROM run_streams WHERE id = ?1", [stream]).map_err(&err)?;
            let rec = w.ctx().add_run(run)?;
            match s.run_id {
                Some(old) => {
                    w.tx.execute("UPDATE runs SET id = ?2 WHERE id = ?1", params![rec.id, old])
                        .map_err(&err)?;
                    w.ctx().get_run(old)
                }
                None => Ok(rec),
            }
        })
    }

    /// Open streams (not yet finished nor stored as lost), oldest first.
    pub fn open_streams(&self) -> Result<Vec<OpenStream>> {
        let mut stmt = self
            .conn
            .prepare(
                "SELECT id, executor, rows, last_unix_ms FROM run_streams WHERE run_id IS NULL ORDER BY id",
            )
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([], |r| {
                Ok(OpenStream {
                    id: r.get(0)?,
                    executor: r.get(1)?,
                    rows: r.get::<_, i64>(2)? as u64,
                    last_unix_ms: r.get(3)?,
                })
            })
            .map_err(|e| self.err(e))?;
        rows.map(|r| r.map_err(|e| self.err(e))).collect()
    }

    /// Stores each open stream in `streams` as an aborted run, `reason` saying why the executor is taken
    /// for lost (the rows it holds are added to it), in one transaction.
    pub fn close_lost_streams(&mut self, streams: &[i64], reason: &str) -> Result<Vec<LostRun>> {
        self.write(|w| {
            let err = |e| sql_error(w.path, w.options, e);
            let mut found = Vec::with_capacity(streams.len());
            for &id in streams {
                let s = stream_row(w, id)?;
                if s.run_id.is_none() {
                    found.push((id, s));
                }
            }
            let mut lost = Vec::with_capacity(found.len());
            for (id, s) in &found {
                let h = &s.header;
                let at = match s.last_time {
                    Some(t) => format!("{} samples, up to t = {t:.3} s of the movement", s.rows),
                    None => "no sample of the movement".into(),
                };
                let mut tracking = match &h.tracking {
                    Value::Object(m) => m.clone(),
                    other => [("executor".to_string(), other.clone())].into_iter().collect(),
                };
                tracking.insert("samples".into(), Value::from(s.rows));
                tracking.insert("stored_by".into(), Value::from("database: the executor was lost"));
                let run = NewRun {
                    cmp: h.cmp.clone(),
                    controller: h.controller,
                    time_scale: h.time_scale,
                    outcome: RunOutcome::Aborted(format!(
                        "executor lost: {reason}; the database stored what it had received ({at})"
                    )),
                    tracking: Value::Object(tracking),
                    recording: None,
                    started_unix_ms: h.started_unix_ms,
                    finished_unix_ms: s.last_unix_ms.max(h.started_unix_ms),
                };
                let rec = w.ctx().add_run(&run)?;
                w.tx.execute("UPDATE run_streams SET run_id = ?2 WHERE id = ?1", params![id, rec.id])
                    .map_err(&err)?;
                lost.push(LostRun { stream: *id, run: rec.id, rows: s.rows });
            }
            Ok(lost)
        })
    }

    /// The samples of run `id`, stored from its stream when its executor was lost. A run its executor
    /// finished has none here: its samples are in its recording.
    pub fn stream_run_samples(&self, id: i64) -> Result<RunSamples> {
        let run = self.get_run(id)?;
        let stream: Option<(i64, String)> = self
            .conn
            .query_row("SELECT id, header FROM run_streams WHERE run_id = ?1", [id], |r| {
                Ok((r.get(0)?, r.get(1)?))
            })
            .optional()
            .map_err(|e| self.err(e))?;
        let Some((stream, header)) = stream else {
            return Err(Error::NotFound {
                kind: RecordKind::RunStream,
                name: match run.recording {
                    Some(r) => format!("of run {id} (its executor finished it: its samples are in {r})"),
                    None => format!("of run {id} (its executor finished it without a recording)"),
                },
            });
        };
        self.samples_of_stream(stream, &header)
    }

    /// The samples stream `stream` holds, open or stored as a lost run (what its chunks' acknowledgements
    /// promised).
    pub fn run_stream_samples(&self, stream: i64) -> Result<RunSamples> {
        let header: Option<String> = self
            .conn
            .query_row("SELECT header FROM run_streams WHERE id = ?1", [stream], |r| r.get(0))
            .optional()
            .map_err(|e| self.err(e))?;
        let header = header
            .ok_or_else(|| Error::NotFound { kind: RecordKind::RunStream, name: stream.to_string() })?;
        self.samples_of_stream(stream, &header)
    }

    fn samples_of_stream(&self, stream: i64, header: &str) -> Result<RunSamples> {
        let header: RunBegin = serde_json::from_str(header).map_err(|e| Error::CorruptStore {
            path: self.path.clone(),
            detail: format!("run stream {stream} header: {e}"),
        })?;
        let mut stmt = self
            .conn
            .prepare("SELECT samples FROM run_stream_chunks WHERE stream_id = ?1 ORDER BY first_row")
            .map_err(|e| self.err(e))?;
        let chunks = stmt.query_map([stream], |r| r.get::<_, String>(0)).map_err(|e| self.err(e))?;
        let mut all = RunSamples::with_capacity(header.dof, 0);
        for c in chunks {
            let c: RunSamples =
                serde_json::from_str(&c.map_err(|e| self.err(e))?).map_err(|e| Error::CorruptStore {
                    path: self.path.clone(),
                    detail: format!("run stream {stream} chunk: {e}"),
                })?;
            all.extend_from(&c, 0..c.len());
        }
        Ok(all)
    }
}
