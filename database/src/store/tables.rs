//! SQL for each record kind. Every function runs on a connection that is either in autocommit mode (reads)
//! or inside the caller's `BEGIN IMMEDIATE` transaction (writes).

use std::path::Path;

use rusqlite::{params, Connection, ErrorCode, OptionalExtension, Row};

use super::records::*;
use super::{now_unix_ms, sql_error, StoreOptions};
use crate::error::{Error, RecordKind, Result};

pub(crate) struct Ctx<'a> {
    pub conn: &'a Connection,
    pub path: &'a Path,
    pub options: &'a StoreOptions,
}

const DEMONSTRATION_COLUMNS: &str =
    "name, created_unix_ms, updated_unix_ms, metadata, recording, kinematic_dmp";
const CMP_COLUMNS: &str =
    "name, revision, created_unix_ms, updated_unix_ms, provenance, body, time_scales, fit_report";
const RUN_COLUMNS: &str = "id, cmp_name, controller, time_scale, status, abort_reason, tracking, recording, \
                           started_unix_ms, finished_unix_ms";
const MOTION_DB_COLUMNS: &str =
    "id, created_unix_ms, updated_unix_ms, status, error, parameters, cmp_set, format_version, length(data)";

fn is_unique_violation(e: &rusqlite::Error) -> bool {
    matches!(e, rusqlite::Error::SqliteFailure(f, _)
        if f.code == ErrorCode::ConstraintViolation
            && matches!(f.extended_code, rusqlite::ffi::SQLITE_CONSTRAINT_PRIMARYKEY | rusqlite::ffi::SQLITE_CONSTRAINT_UNIQUE))
}

impl Ctx<'_> {
    fn err(&self, e: rusqlite::Error) -> Error {
        sql_error(self.path, self.options, e)
    }

    fn bad(&self, what: String) -> Error {
        Error::CorruptStore { path: self.path.to_owned(), detail: what }
    }

    fn json<T: serde::de::DeserializeOwned>(&self, text: &str, what: impl FnOnce() -> String) -> Result<T> {
        serde_json::from_str(text).map_err(|e| self.bad(format!("{}: {e}", what())))
    }

    fn not_found(kind: RecordKind, name: impl ToString) -> Error {
        Error::NotFound { kind, name: name.to_string() }
    }

    // ----- demonstrations -----

    fn demonstration_row(&self, row: &Row<'_>) -> rusqlite::Result<Result<DemonstrationRecord>> {
        let name: String = row.get(0)?;
        let metadata: String = row.get(3)?;
        let dmp: String = row.get(5)?;
        Ok((|| {
            Ok(DemonstrationRecord {
                metadata: self.json(&metadata, || format!("demonstration {name:?} metadata"))?,
                kinematic_dmp: self.json(&dmp, || format!("demonstration {name:?} kinematic_dmp"))?,
                created_unix_ms: row.get(1).map_err(|e| self.err(e))?,
                updated_unix_ms: row.get(2).map_err(|e| self.err(e))?,
                recording: row.get(4).map_err(|e| self.err(e))?,
                name: name.clone(),
            })
        })())
    }

    pub fn put_demonstration(&self, d: &NewDemonstration, mode: WriteMode) -> Result<DemonstrationRecord> {
        validate_name(RecordKind::Demonstration, &d.name)?;
        validate_recording("recording", &d.recording)?;
        let now = now_unix_ms();
        let metadata = d.metadata.to_string();
        let dmp = d.kinematic_dmp.to_string();
        let sql = match mode {
            WriteMode::Create => {
                "INSERT INTO demonstrations (name, created_unix_ms, updated_unix_ms, metadata, recording, \
                 kinematic_dmp) VALUES (?1, ?2, ?2, ?3, ?4, ?5)"
            }
            WriteMode::Overwrite => {
                "INSERT INTO demonstrations (name, created_unix_ms, updated_unix_ms, metadata, recording, \
                 kinematic_dmp) VALUES (?1, ?2, ?2, ?3, ?4, ?5) ON CONFLICT (name) DO UPDATE SET \
                 updated_unix_ms = excluded.updated_unix_ms, metadata = excluded.metadata, \
                 recording = excluded.recording, kinematic_dmp = excluded.kinematic_dmp"
            }
        };
        self.conn.execute(sql, params![d.name, now, metadata, d.recording, dmp]).map_err(|e| {
            if is_unique_violation(&e) {
                Error::AlreadyExists { kind: RecordKind::Demonstration, name: d.name.clone() }
            } else {
                self.err(e)
            }
        })?;
        self.get_demonstration(&d.name)
    }

    pub fn get_demonstration(&self, name: &str) -> Result<DemonstrationRecord> {
        self.conn
            .query_row(
                &format!("SELECT {DEMONSTRATION_COLUMNS} FROM demonstrations WHERE name = ?1"),
                [name],
                |row| self.demonstration_row(row),
            )
            .optional()
            .map_err(|e| self.err(e))?
            .ok_or_else(|| Self::not_found(RecordKind::Demonstration, name))?
    }

    pub fn list_demonstrations(&self, filter: &DemonstrationFilter) -> Result<Vec<DemonstrationRecord>> {
        let prefix = filter.name_prefix.clone().unwrap_or_default();
        let mut stmt = self
            .conn
            .prepare(&format!(
                "SELECT {DEMONSTRATION_COLUMNS} FROM demonstrations \
                 WHERE substr(name, 1, length(?1)) = ?1 ORDER BY name"
            ))
            .map_err(|e| self.err(e))?;
        let rows = stmt.query_map([prefix], |row| self.demonstration_row(row)).map_err(|e| self.err(e))?;
        rows.map(|r| r.map_err(|e| self.err(e))?).collect()
    }

    pub fn delete_demonstration(&self, name: &str) -> Result<()> {
        let users = self.names(
            "SELECT name FROM cmps WHERE provenance_kind = 'demonstrated' \
             AND json_extract(provenance, '$.demonstration') = ?1 ORDER BY name",
            name,
        )?;
        if !users.is_empty() {
            return Err(Error::InUse {
                kind: RecordKind::Demonstration,
                name: name.to_owned(),
                used_by: describe_users("CMP", &users),
            });
        }
        let n = self
            .conn
            .execute("DELETE FROM demonstrations WHERE name = ?1", [name])
            .map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(Self::not_found(RecordKind::Demonstration, name));
        }
        Ok(())
    }

    fn names(&self, sql: &str, key: &str) -> Result<Vec<String>> {
        let mut stmt = self.conn.prepare(sql).map_err(|e| self.err(e))?;
        let rows = stmt.query_map([key], |r| r.get(0)).map_err(|e| self.err(e))?;
        rows.collect::<rusqlite::Result<_>>().map_err(|e| self.err(e))
    }

    // ----- CMPs -----

    fn cmp_row(&self, row: &Row<'_>) -> rusqlite::Result<Result<CmpRecord>> {
        let name: String = row.get(0)?;
        let provenance: String = row.get(4)?;
        let body: String = row.get(5)?;
        let time_scales: String = row.get(6)?;
        let fit: String = row.get(7)?;
        let revision: i64 = row.get(1)?;
        let created: i64 = row.get(2)?;
        let updated: i64 = row.get(3)?;
        Ok((|| {
            Ok(CmpRecord {
                provenance: self.json(&provenance, || format!("CMP {name:?} provenance"))?,
                body: self.json(&body, || format!("CMP {name:?} body"))?,
                time_scales: self.json(&time_scales, || format!("CMP {name:?} time_scales"))?,
                fit_report: self.json(&fit, || format!("CMP {name:?} fit_report"))?,
                revision,
                created_unix_ms: created,
                updated_unix_ms: updated,
                name: name.clone(),
            })
        })())
    }

    pub fn put_cmp(&self, cmp: &NewCmp, mode: WriteMode) -> Result<CmpRecord> {
        validate_name(RecordKind::Cmp, &cmp.name)?;
        validate_time_scales(&cmp.time_scales)?;
        match &cmp.provenance {
            Provenance::Demonstrated { demonstration } => {
                validate_name(RecordKind::Demonstration, demonstration)?;
                self.get_demonstration(demonstration)?;
            }
            Provenance::Synthesized { level, .. } => {
                if *level == 0 {
                    return Err(Error::InvalidValue {
                        field: "provenance.level",
                        value: "0".into(),
                        expected: "a motion-database level ≥ 1 (1 = the root)".into(),
                    });
                }
            }
        }
        // A taught movement's CMP (and the torques learned for it) is never replaced by a synthesized one:
        // a plan named like a demonstration would otherwise overwrite what the library is built from.
        if cmp.provenance.kind() == ProvenanceKind::Synthesized {
            let existing: Option<String> = self
                .conn
                .query_row("SELECT provenance_kind FROM cmps WHERE name = ?1", params![cmp.name], |r| {
                    r.get(0)
                })
                .optional()
                .map_err(|e| self.err(e))?;
            if existing.as_deref() == Some(ProvenanceKind::Demonstrated.as_str()) {
                return Err(Error::TaughtName { name: cmp.name.clone() });
            }
        }
        let provenance = serde_json::to_string(&cmp.provenance).expect("provenance serializes");
        let time_scales = serde_json::to_string(&cmp.time_scales).expect("floats serialize");
        let revision: i64 = self
            .conn
            .query_row(
                "UPDATE counters SET value = value + 1 WHERE name = 'cmp_revision' RETURNING value",
                [],
                |r| r.get(0),
            )
            .map_err(|e| self.err(e))?;
        let sql = match mode {
            WriteMode::Create => {
                "INSERT INTO cmps (name, revision, created_unix_ms, updated_unix_ms, provenance_kind, provenance, \
                 body, time_scales, fit_report) VALUES (?1, ?2, ?3, ?3, ?4, ?5, ?6, ?7, ?8)"
            }
            WriteMode::Overwrite => {
                "INSERT INTO cmps (name, revision, created_unix_ms, updated_unix_ms, provenance_kind, provenance, \
                 body, time_scales, fit_report) VALUES (?1, ?2, ?3, ?3, ?4, ?5, ?6, ?7, ?8) \
                 ON CONFLICT (name) DO UPDATE SET revision = excluded.revision, \
                 updated_unix_ms = excluded.updated_unix_ms, provenance_kind = excluded.provenance_kind, \
                 provenance = excluded.provenance, body = excluded.body, time_scales = excluded.time_scales, \
                 fit_report = excluded.fit_report"
            }
        };
        self.conn
            .execute(
                sql,
                params![
                    cmp.name,
                    revision,
                    now_unix_ms(),
                    cmp.provenance.kind().as_str(),
                    provenance,
                    cmp.body.to_string(),
                    time_scales,
                    cmp.fit_report.to_string()
                ],
            )
            .map_err(|e| {
                if is_unique_violation(&e) {
                    Error::AlreadyExists { kind: RecordKind::Cmp, name: cmp.name.clone() }
                } else {
                    self.err(e)
                }
            })?;
        self.get_cmp(&cmp.name)
    }

    pub fn get_cmp(&self, name: &str) -> Result<CmpRecord> {
        self.conn
            .query_row(&format!("SELECT {CMP_COLUMNS} FROM cmps WHERE name = ?1"), [name], |row| {
                self.cmp_row(row)
            })
            .optional()
            .map_err(|e| self.err(e))?
            .ok_or_else(|| Self::not_found(RecordKind::Cmp, name))?
    }

    pub fn list_cmps(&self, filter: &CmpFilter) -> Result<Vec<CmpRecord>> {
        let mut stmt = self
            .conn
            .prepare(&format!(
                "SELECT {CMP_COLUMNS} FROM cmps WHERE substr(name, 1, length(?1)) = ?1 \
                 AND (?2 IS NULL OR provenance_kind = ?2) \
                 AND (?3 IS NULL OR (provenance_kind = 'demonstrated' \
                      AND json_extract(provenance, '$.demonstration') = ?3)) ORDER BY name"
            ))
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map(
                params![
                    filter.name_prefix.clone().unwrap_or_default(),
                    filter.kind.map(ProvenanceKind::as_str),
                    filter.demonstration
                ],
                |row| self.cmp_row(row),
            )
            .map_err(|e| self.err(e))?;
        rows.map(|r| r.map_err(|e| self.err(e))?).collect()
    }

    pub fn delete_cmp(&self, name: &str) -> Result<()> {
        let runs: i64 = self
            .conn
            .query_row("SELECT count(*) FROM runs WHERE cmp_name = ?1", [name], |r| r.get(0))
            .map_err(|e| self.err(e))?;
        if runs > 0 {
            return Err(Error::InUse {
                kind: RecordKind::Cmp,
                name: name.to_owned(),
                used_by: format!("{runs} run{}", if runs == 1 { "" } else { "s" }),
            });
        }
        let n = self.conn.execute("DELETE FROM cmps WHERE name = ?1", [name]).map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(Self::not_found(RecordKind::Cmp, name));
        }
        Ok(())
    }

    pub fn cmp_set(&self) -> Result<Vec<CmpRevision>> {
        let mut stmt =
            self.conn.prepare("SELECT name, revision FROM cmps ORDER BY name").map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([], |r| Ok(CmpRevision { name: r.get(0)?, revision: r.get(1)? }))
            .map_err(|e| self.err(e))?;
        rows.collect::<rusqlite::Result<_>>().map_err(|e| self.err(e))
    }

    // ----- runs -----

    fn run_row(&self, row: &Row<'_>) -> rusqlite::Result<Result<RunRecord>> {
        let id: i64 = row.get(0)?;
        let controller: String = row.get(2)?;
        let status: String = row.get(4)?;
        let reason: Option<String> = row.get(5)?;
        let tracking: String = row.get(6)?;
        let cmp: String = row.get(1)?;
        let time_scale: f64 = row.get(3)?;
        let recording: Option<String> = row.get(7)?;
        let started: i64 = row.get(8)?;
        let finished: i64 = row.get(9)?;
        Ok((|| {
            let controller = Controller::parse(&controller)
                .ok_or_else(|| self.bad(format!("run {id}: unknown controller {controller:?}")))?;
            let outcome = match (status.as_str(), reason) {
                ("completed", None) => RunOutcome::Completed,
                ("aborted", Some(r)) => RunOutcome::Aborted(r),
                (s, _) => return Err(self.bad(format!("run {id}: inconsistent status {s:?}"))),
            };
            Ok(RunRecord {
                id,
                cmp,
                controller,
                time_scale,
                outcome,
                tracking: self.json(&tracking, || format!("run {id} tracking"))?,
                recording,
                started_unix_ms: started,
                finished_unix_ms: finished,
            })
        })())
    }

    pub fn add_run(&self, run: &NewRun) -> Result<RunRecord> {
        if !(run.time_scale.is_finite() && run.time_scale > 0.0) {
            return Err(Error::InvalidValue {
                field: "time_scale",
                value: run.time_scale.to_string(),
                expected: "a finite κ > 0".into(),
            });
        }
        validate_recording("recording", &run.recording)?;
        if run.finished_unix_ms < run.started_unix_ms {
            return Err(Error::InvalidValue {
                field: "finished_unix_ms",
                value: run.finished_unix_ms.to_string(),
                expected: format!("≥ started_unix_ms = {}", run.started_unix_ms),
            });
        }
        let (status, reason) = match &run.outcome {
            RunOutcome::Completed => ("completed", None),
            RunOutcome::Aborted(r) if r.trim().is_empty() => {
                return Err(Error::InvalidValue {
                    field: "outcome",
                    value: "Aborted(\"\")".into(),
                    expected: "an abort reason that says what happened (e.g. \"watchdog timeout\")".into(),
                })
            }
            RunOutcome::Aborted(r) => ("aborted", Some(r.as_str())),
        };
        self.get_cmp(&run.cmp)?;
        self.conn
            .execute(
                "INSERT INTO runs (cmp_name, controller, time_scale, status, abort_reason, tracking, recording, \
                 started_unix_ms, finished_unix_ms) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)",
                params![
                    run.cmp,
                    run.controller.as_str(),
                    run.time_scale,
                    status,
                    reason,
                    run.tracking.to_string(),
                    run.recording,
                    run.started_unix_ms,
                    run.finished_unix_ms
                ],
            )
            .map_err(|e| self.err(e))?;
        self.get_run(self.conn.last_insert_rowid())
    }

    pub fn get_run(&self, id: i64) -> Result<RunRecord> {
        self.conn
            .query_row(&format!("SELECT {RUN_COLUMNS} FROM runs WHERE id = ?1"), [id], |row| {
                self.run_row(row)
            })
            .optional()
            .map_err(|e| self.err(e))?
            .ok_or_else(|| Self::not_found(RecordKind::Run, id))?
    }

    pub fn list_runs(&self, filter: &RunFilter) -> Result<Vec<RunRecord>> {
        let status = filter.completed.map(|c| if c { "completed" } else { "aborted" });
        let mut stmt = self
            .conn
            .prepare(&format!(
                "SELECT {RUN_COLUMNS} FROM runs WHERE (?1 IS NULL OR cmp_name = ?1) \
                 AND (?2 IS NULL OR controller = ?2) AND (?3 IS NULL OR status = ?3) \
                 AND (?4 IS NULL OR abs(time_scale - ?4) <= 1e-9 * abs(?4)) ORDER BY id"
            ))
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map(
                params![filter.cmp, filter.controller.map(Controller::as_str), status, filter.time_scale],
                |row| self.run_row(row),
            )
            .map_err(|e| self.err(e))?;
        rows.map(|r| r.map_err(|e| self.err(e))?).collect()
    }

    pub fn delete_run(&self, id: i64) -> Result<()> {
        let n = self.conn.execute("DELETE FROM runs WHERE id = ?1", [id]).map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(Self::not_found(RecordKind::Run, id));
        }
        Ok(())
    }

    // ----- motion databases -----

    fn motion_db_row(&self, row: &Row<'_>) -> rusqlite::Result<Result<MotionDatabaseSummary>> {
        let id: i64 = row.get(0)?;
        let created: i64 = row.get(1)?;
        let updated: i64 = row.get(2)?;
        let status: String = row.get(3)?;
        let error: Option<String> = row.get(4)?;
        let parameters: String = row.get(5)?;
        let cmp_set: String = row.get(6)?;
        let format_version: Option<i64> = row.get(7)?;
        let data_bytes: Option<i64> = row.get(8)?;
        Ok((|| {
            Ok(MotionDatabaseSummary {
                id,
                created_unix_ms: created,
                updated_unix_ms: updated,
                status: BuildStatus::parse(&status)
                    .ok_or_else(|| self.bad(format!("motion database {id}: unknown status {status:?}")))?,
                error,
                parameters: self.json(&parameters, || format!("motion database {id} parameters"))?,
                cmp_set: self.json(&cmp_set, || format!("motion database {id} cmp_set"))?,
                format_version: format_version.map(|v| v as u32),
                data_bytes: data_bytes.map(|v| v as u64),
            })
        })())
    }

    fn check_build_state(
        status: BuildStatus,
        data: Option<&[u8]>,
        error: Option<&str>,
    ) -> Result<Option<u32>> {
        let version = match data {
            None => None,
            Some(bytes) => {
                if bytes.len() < 12 || &bytes[..8] != b"REACHMDB" {
                    return Err(Error::InvalidValue {
                        field: "data",
                        value: format!("{} bytes not starting with REACHMDB", bytes.len()),
                        expected: "MotionDatabase::to_bytes() output".into(),
                    });
                }
                Some(u32::from_le_bytes(bytes[8..12].try_into().expect("4 bytes")))
            }
        };
        let ok = match status {
            BuildStatus::Building => error.is_none(),
            BuildStatus::Ready => data.is_some() && error.is_none(),
            BuildStatus::Failed => error.is_some_and(|e| !e.trim().is_empty()),
        };
        if !ok {
            return Err(Error::InvalidValue {
                field: "status",
                value: format!("{status:?} (data: {}, error: {:?})", data.is_some(), error),
                expected:
                    "Building without error, Ready with data and no error, or Failed with an error message"
                        .into(),
            });
        }
        Ok(version)
    }

    pub fn add_motion_database(&self, db: &NewMotionDatabase) -> Result<MotionDatabaseSummary> {
        let version = Self::check_build_state(db.status, db.data.as_deref(), db.error.as_deref())?;
        let now = now_unix_ms();
        let mut cmp_set = db.cmp_set.clone();
        cmp_set.sort();
        self.conn
            .execute(
                "INSERT INTO motion_databases (created_unix_ms, updated_unix_ms, status, error, parameters, \
                 cmp_set, format_version, data) VALUES (?1, ?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                params![
                    now,
                    db.status.as_str(),
                    db.error,
                    db.parameters.to_string(),
                    serde_json::to_string(&cmp_set).expect("serializes"),
                    version,
                    db.data
                ],
            )
            .map_err(|e| self.err(e))?;
        self.motion_database_summary(self.conn.last_insert_rowid())
    }

    pub fn update_motion_database(
        &self,
        id: i64,
        status: BuildStatus,
        data: Option<&[u8]>,
        error: Option<&str>,
    ) -> Result<MotionDatabaseSummary> {
        let version = Self::check_build_state(status, data, error)?;
        let n = self
            .conn
            .execute(
                "UPDATE motion_databases SET updated_unix_ms = ?2, status = ?3, error = ?4, format_version = ?5, \
                 data = ?6 WHERE id = ?1",
                params![id, now_unix_ms(), status.as_str(), error, version, data],
            )
            .map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(Self::not_found(RecordKind::MotionDatabase, id));
        }
        self.motion_database_summary(id)
    }

    fn motion_database_summary(&self, id: i64) -> Result<MotionDatabaseSummary> {
        self.conn
            .query_row(
                &format!("SELECT {MOTION_DB_COLUMNS} FROM motion_databases WHERE id = ?1"),
                [id],
                |row| self.motion_db_row(row),
            )
            .optional()
            .map_err(|e| self.err(e))?
            .ok_or_else(|| Self::not_found(RecordKind::MotionDatabase, id))?
    }

    fn motion_database_by(&self, condition: &str, key: Option<i64>) -> Result<Option<MotionDatabaseRecord>> {
        let sql = format!("SELECT {MOTION_DB_COLUMNS}, data FROM motion_databases WHERE {condition}");
        let mut stmt = self.conn.prepare(&sql).map_err(|e| self.err(e))?;
        let mut rows = match key {
            Some(k) => stmt.query([k]),
            None => stmt.query([]),
        }
        .map_err(|e| self.err(e))?;
        let Some(row) = rows.next().map_err(|e| self.err(e))? else { return Ok(None) };
        let summary = self.motion_db_row(row).map_err(|e| self.err(e))??;
        let data: Option<Vec<u8>> = row.get(9).map_err(|e| self.err(e))?;
        Ok(Some(MotionDatabaseRecord { summary, data }))
    }

    pub fn get_motion_database(&self, id: i64) -> Result<MotionDatabaseRecord> {
        self.motion_database_by("id = ?1", Some(id))?
            .ok_or_else(|| Self::not_found(RecordKind::MotionDatabase, id))
    }

    pub fn latest_ready_motion_database(&self) -> Result<Option<MotionDatabaseRecord>> {
        self.motion_database_by("status = 'ready' ORDER BY id DESC LIMIT 1", None)
    }

    pub fn list_motion_databases(&self, filter: &MotionDatabaseFilter) -> Result<Vec<MotionDatabaseSummary>> {
        let mut stmt = self
            .conn
            .prepare(&format!(
                "SELECT {MOTION_DB_COLUMNS} FROM motion_databases WHERE (?1 IS NULL OR status = ?1) ORDER BY id"
            ))
            .map_err(|e| self.err(e))?;
        let rows = stmt
            .query_map([filter.status.map(BuildStatus::as_str)], |row| self.motion_db_row(row))
            .map_err(|e| self.err(e))?;
        rows.map(|r| r.map_err(|e| self.err(e))?).collect()
    }

    pub fn delete_motion_database(&self, id: i64) -> Result<()> {
        let n =
            self.conn.execute("DELETE FROM motion_databases WHERE id = ?1", [id]).map_err(|e| self.err(e))?;
        if n == 0 {
            return Err(Self::not_found(RecordKind::MotionDatabase, id));
        }
        Ok(())
    }

    pub fn staleness(&self, id: i64) -> Result<Staleness> {
        let built = self.motion_database_summary(id)?.cmp_set;
        let now = self.cmp_set()?;
        let before: std::collections::BTreeMap<&str, i64> =
            built.iter().map(|c| (c.name.as_str(), c.revision)).collect();
        let after: std::collections::BTreeMap<&str, i64> =
            now.iter().map(|c| (c.name.as_str(), c.revision)).collect();
        let mut staleness = Staleness::default();
        for (name, revision) in &after {
            match before.get(name) {
                None => staleness.added.push((*name).to_owned()),
                Some(r) if r != revision => staleness.changed.push((*name).to_owned()),
                Some(_) => {}
            }
        }
        staleness.removed =
            before.keys().filter(|n| !after.contains_key(*n)).map(|n| (*n).to_owned()).collect();
        Ok(staleness)
    }
}

/// "CMP a", "CMPs a, b, c", "CMPs a, b, c and 7 more".
fn describe_users(kind: &str, names: &[String]) -> String {
    const SHOWN: usize = 3;
    let list = names.iter().take(SHOWN).cloned().collect::<Vec<_>>().join(", ");
    let plural = if names.len() == 1 { "" } else { "s" };
    if names.len() > SHOWN {
        format!("{kind}{plural} {list} and {} more", names.len() - SHOWN)
    } else {
        format!("{kind}{plural} {list}")
    }
}
