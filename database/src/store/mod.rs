//! The durable library: demonstrations, CMPs, runs and built motion databases in one SQLite file inside the
//! data directory (`<data dir>/reach.sqlite3`, next to `recordings/*.mcap`).
//!
//! - **Transactions.** Every write is one `BEGIN IMMEDIATE` transaction ([`Store::write`] groups several), so
//!   a crash (even SIGKILL) leaves each write either complete or absent. WAL journal, `synchronous = FULL`.
//! - **Several clients.** Each process or thread opens its own [`Store`]; writers queue on SQLite's lock for
//!   up to `StoreOptions::busy_timeout` (then `Error::Busy`). Readers never block writers (WAL).
//! - **Unique names.** Putting an existing name is `Error::AlreadyExists` unless `WriteMode::Overwrite`; two
//!   clients creating the same name concurrently: one wins, the other gets `AlreadyExists`.
//! - **Safe open.** An existing file is first opened read-only and checked (it is an SQLite database,
//!   `PRAGMA quick_check` passes, it is a reach store, its schema is not newer than this code's); only then is
//!   it opened for writing and migrated ([`schema`]). A file failing a check is never modified.

pub mod records;
pub mod schema;
mod streams;
mod tables;

use std::path::{Path, PathBuf};
use std::time::Duration;

use rusqlite::{Connection, ErrorCode, OpenFlags, TransactionBehavior};

pub use records::*;
pub use streams::{LostRun, OpenStream};

use crate::error::{Error, Result};

/// Name of the database file inside the data directory.
pub const DATABASE_FILE_NAME: &str = "reach.sqlite3";

/// How to open a store.
#[derive(Debug, Clone, PartialEq)]
pub struct StoreOptions {
    /// How long a write waits for another writer's lock before `Error::Busy`. Default 10 s.
    pub busy_timeout: Duration,
    /// Run `PRAGMA quick_check` on open (reads the whole file). Default true.
    pub quick_check: bool,
}

impl Default for StoreOptions {
    fn default() -> Self {
        StoreOptions { busy_timeout: Duration::from_secs(10), quick_check: true }
    }
}

/// A connection to the store. Not `Sync`: give each thread its own (they coordinate through SQLite).
#[derive(Debug)]
pub struct Store {
    conn: Connection,
    path: PathBuf,
    options: StoreOptions,
}

/// Writes (and reads) inside one transaction; see [`Store::write`].
pub struct Writer<'a> {
    tx: rusqlite::Transaction<'a>,
    path: &'a Path,
    options: &'a StoreOptions,
}

pub(crate) fn sql_error(path: &Path, options: &StoreOptions, e: rusqlite::Error) -> Error {
    match e.sqlite_error_code() {
        Some(ErrorCode::DatabaseBusy | ErrorCode::DatabaseLocked) => {
            Error::Busy { path: path.to_owned(), timeout_ms: options.busy_timeout.as_millis() }
        }
        Some(ErrorCode::NotADatabase | ErrorCode::DatabaseCorrupt) => {
            Error::CorruptStore { path: path.to_owned(), detail: e.to_string() }
        }
        _ => Error::Sqlite { path: path.to_owned(), source: e },
    }
}

/// Checks an existing file without modifying it.
fn check_existing(path: &Path, options: &StoreOptions) -> Result<()> {
    let corrupt = |detail: String| Error::CorruptStore { path: path.to_owned(), detail };
    let conn =
        Connection::open_with_flags(path, OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX)
            .map_err(|e| sql_error(path, options, e))?;
    let err = |e| sql_error(path, options, e);
    conn.busy_timeout(options.busy_timeout).map_err(err)?;
    // One read transaction, so that every check sees the same snapshot (another client may be migrating).
    let snapshot = conn.unchecked_transaction().map_err(err)?;
    let version: i64 = conn.pragma_query_value(None, "user_version", |r| r.get(0)).map_err(|e| {
        match e.sqlite_error_code() {
            Some(ErrorCode::NotADatabase) => corrupt("it is not an SQLite database".into()),
            _ => sql_error(path, options, e),
        }
    })?;
    if options.quick_check {
        let mut stmt = conn.prepare("PRAGMA quick_check(5)").map_err(err)?;
        let problems: Vec<String> =
            stmt.query_map([], |r| r.get(0)).map_err(err)?.collect::<rusqlite::Result<_>>().map_err(err)?;
        if problems != ["ok"] {
            return Err(corrupt(format!("PRAGMA quick_check failed: {}", problems.join("; "))));
        }
    }
    if version > schema::SCHEMA_VERSION {
        return Err(Error::NewerSchema {
            path: path.to_owned(),
            found: version,
            supported: schema::SCHEMA_VERSION,
        });
    }
    if version < 0 {
        return Err(corrupt(format!("negative schema version {version}")));
    }
    let application_id: i64 = conn.pragma_query_value(None, "application_id", |r| r.get(0)).map_err(err)?;
    if version > 0 && application_id != schema::APPLICATION_ID {
        return Err(corrupt(format!(
            "application_id is {application_id:#x}, a reach store has {:#x}: another program's database",
            schema::APPLICATION_ID
        )));
    }
    if version == 0 {
        let objects: i64 = conn
            .query_row("SELECT count(*) FROM sqlite_schema WHERE name NOT LIKE 'sqlite_%'", [], |r| r.get(0))
            .map_err(err)?;
        if objects > 0 {
            return Err(corrupt(format!("it has {objects} tables/indexes but no reach schema version")));
        }
    }
    snapshot.finish().map_err(err)
}

fn migrate(conn: &mut Connection, path: &Path, options: &StoreOptions) -> Result<()> {
    let err = |e| sql_error(path, options, e);
    let tx = conn.transaction_with_behavior(TransactionBehavior::Immediate).map_err(err)?;
    let version: i64 = tx.pragma_query_value(None, "user_version", |r| r.get(0)).map_err(err)?;
    if version > schema::SCHEMA_VERSION {
        return Err(Error::NewerSchema {
            path: path.to_owned(),
            found: version,
            supported: schema::SCHEMA_VERSION,
        });
    }
    if version == schema::SCHEMA_VERSION {
        return Ok(());
    }
    for migration in &schema::MIGRATIONS[version as usize..] {
        tx.execute_batch(migration).map_err(err)?;
    }
    tx.pragma_update(None, "application_id", schema::APPLICATION_ID).map_err(err)?;
    tx.pragma_update(None, "user_version", schema::SCHEMA_VERSION).map_err(err)?;
    tx.commit().map_err(err)
}

pub(crate) fn now_unix_ms() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| i64::try_from(d.as_millis()).unwrap_or(i64::MAX))
}

impl Store {
    /// Opens (creating if needed) the store of data directory `data_dir` with default options.
    pub fn open(data_dir: impl AsRef<Path>) -> Result<Store> {
        let dir = data_dir.as_ref();
        std::fs::create_dir_all(dir).map_err(|source| Error::Io { path: dir.to_owned(), source })?;
        Store::open_file(dir.join(DATABASE_FILE_NAME), StoreOptions::default())
    }

    /// Opens (creating if needed) the store file at `path`.
    ///
    /// Several clients may open (and create) the same file at once: SQLite answers some of the races of a
    /// first open (switching to WAL, recovery) with an immediate "busy", so the whole open is retried with a
    /// short back-off until `options.busy_timeout` has passed.
    pub fn open_file(path: impl AsRef<Path>, options: StoreOptions) -> Result<Store> {
        let path = path.as_ref().to_owned();
        let deadline = std::time::Instant::now() + options.busy_timeout;
        let mut attempt = 0u64;
        loop {
            match Store::try_open(&path, &options) {
                Err(Error::Busy { .. }) if std::time::Instant::now() < deadline => {
                    attempt += 1;
                    std::thread::sleep(Duration::from_millis(1 + attempt.min(25) * 2));
                }
                result => return result,
            }
        }
    }

    fn try_open(path: &Path, options: &StoreOptions) -> Result<Store> {
        let (path, options) = (path.to_owned(), options.clone());
        if path.exists() {
            check_existing(&path, &options)?;
        }
        let mut conn = Connection::open(&path).map_err(|e| sql_error(&path, &options, e))?;
        let err = |e| sql_error(&path, &options, e);
        conn.busy_timeout(options.busy_timeout).map_err(err)?;
        let mut mode: String = conn.query_row("PRAGMA journal_mode", [], |r| r.get(0)).map_err(err)?;
        if !mode.eq_ignore_ascii_case("wal") {
            mode = conn.query_row("PRAGMA journal_mode = WAL", [], |r| r.get(0)).map_err(err)?;
        }
        if !mode.eq_ignore_ascii_case("wal") {
            return Err(Error::InvalidValue {
                field: "journal_mode",
                value: mode,
                expected: format!(
                    "wal: {} must be on a file system that supports SQLite WAL",
                    path.display()
                ),
            });
        }
        conn.pragma_update(None, "synchronous", "FULL").map_err(err)?;
        conn.pragma_update(None, "foreign_keys", true).map_err(err)?;
        migrate(&mut conn, &path, &options)?;
        Ok(Store { conn, path, options })
    }

    /// The database file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The schema version of the open file (= `schema::SCHEMA_VERSION` after open).
    pub fn schema_version(&self) -> Result<i64> {
        self.conn.pragma_query_value(None, "user_version", |r| r.get(0)).map_err(|e| self.err(e))
    }

    /// Runs `PRAGMA quick_check` now; `Ok` if the file is intact.
    pub fn quick_check(&self) -> Result<()> {
        self.check("quick_check")
    }

    /// Runs `PRAGMA integrity_check` now: [`Store::quick_check`] and also every index against its table
    /// (UNIQUE constraints, index contents); slower, for tests and maintenance.
    pub fn integrity_check(&self) -> Result<()> {
        self.check("integrity_check")
    }

    fn check(&self, pragma: &str) -> Result<()> {
        let mut stmt = self.conn.prepare(&format!("PRAGMA {pragma}(5)")).map_err(|e| self.err(e))?;
        let problems: Vec<String> = stmt
            .query_map([], |r| r.get(0))
            .map_err(|e| self.err(e))?
            .collect::<rusqlite::Result<_>>()
            .map_err(|e| self.err(e))?;
        if problems == ["ok"] {
            Ok(())
        } else {
            Err(Error::CorruptStore { path: self.path.clone(), detail: problems.join("; ") })
        }
    }

    fn err(&self, e: rusqlite::Error) -> Error {
        sql_error(&self.path, &self.options, e)
    }

    fn ctx(&self) -> tables::Ctx<'_> {
        tables::Ctx { conn: &self.conn, path: &self.path, options: &self.options }
    }

    /// Runs `f` in one transaction: committed if it returns `Ok`, rolled back (nothing written) otherwise.
    pub fn write<T>(&mut self, f: impl FnOnce(&mut Writer<'_>) -> Result<T>) -> Result<T> {
        let path = &self.path;
        let options = &self.options;
        let tx = self
            .conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(|e| sql_error(path, options, e))?;
        let mut writer = Writer { tx, path, options };
        let value = f(&mut writer)?;
        writer.tx.commit().map_err(|e| sql_error(path, options, e))?;
        Ok(value)
    }

    // ----- demonstrations -----

    pub fn put_demonstration(
        &mut self,
        d: &NewDemonstration,
        mode: WriteMode,
    ) -> Result<DemonstrationRecord> {
        self.write(|w| w.put_demonstration(d, mode))
    }

    pub fn get_demonstration(&self, name: &str) -> Result<DemonstrationRecord> {
        self.ctx().get_demonstration(name)
    }

    /// Demonstrations matching `filter`, by name.
    pub fn list_demonstrations(&self, filter: &DemonstrationFilter) -> Result<Vec<DemonstrationRecord>> {
        self.ctx().list_demonstrations(filter)
    }

    /// Deletes a demonstration; `Error::InUse` while a demonstrated CMP refers to it.
    pub fn delete_demonstration(&mut self, name: &str) -> Result<()> {
        self.write(|w| w.delete_demonstration(name))
    }

    // ----- CMPs -----

    /// Stores a CMP; a demonstrated one needs its demonstration stored. Every write gets a new revision.
    pub fn put_cmp(&mut self, cmp: &NewCmp, mode: WriteMode) -> Result<CmpRecord> {
        self.write(|w| w.put_cmp(cmp, mode))
    }

    pub fn get_cmp(&self, name: &str) -> Result<CmpRecord> {
        self.ctx().get_cmp(name)
    }

    /// CMPs matching `filter`, by name.
    pub fn list_cmps(&self, filter: &CmpFilter) -> Result<Vec<CmpRecord>> {
        self.ctx().list_cmps(filter)
    }

    /// Deletes a CMP; `Error::InUse` while runs refer to it.
    pub fn delete_cmp(&mut self, name: &str) -> Result<()> {
        self.write(|w| w.delete_cmp(name))
    }

    /// Every CMP name with its current revision, by name: what a motion-database build records.
    pub fn cmp_set(&self) -> Result<Vec<CmpRevision>> {
        self.ctx().cmp_set()
    }

    // ----- runs -----

    /// Records a run of a stored CMP; returns it with its new id.
    pub fn add_run(&mut self, run: &NewRun) -> Result<RunRecord> {
        self.write(|w| w.add_run(run))
    }

    pub fn get_run(&self, id: i64) -> Result<RunRecord> {
        self.ctx().get_run(id)
    }

    /// Runs matching `filter`, oldest first.
    pub fn list_runs(&self, filter: &RunFilter) -> Result<Vec<RunRecord>> {
        self.ctx().list_runs(filter)
    }

    pub fn delete_run(&mut self, id: i64) -> Result<()> {
        self.write(|w| w.delete_run(id))
    }

    // ----- motion databases -----

    /// Stores a motion database (or a build job in `Building` state); returns its summary with the new id.
    pub fn add_motion_database(&mut self, db: &NewMotionDatabase) -> Result<MotionDatabaseSummary> {
        self.write(|w| w.add_motion_database(db))
    }

    /// Sets a build's status, data and error (e.g. `Building` → `Ready` with the data).
    pub fn update_motion_database(
        &mut self,
        id: i64,
        status: BuildStatus,
        data: Option<&[u8]>,
        error: Option<&str>,
    ) -> Result<MotionDatabaseSummary> {
        self.write(|w| w.update_motion_database(id, status, data, error))
    }

    pub fn get_motion_database(&self, id: i64) -> Result<MotionDatabaseRecord> {
        self.ctx().get_motion_database(id)
    }

    /// The newest `Ready` motion database, if any.
    pub fn latest_ready_motion_database(&self) -> Result<Option<MotionDatabaseRecord>> {
        self.ctx().latest_ready_motion_database()
    }

    /// Summaries (no data) matching `filter`, oldest first.
    pub fn list_motion_databases(&self, filter: &MotionDatabaseFilter) -> Result<Vec<MotionDatabaseSummary>> {
        self.ctx().list_motion_databases(filter)
    }

    pub fn delete_motion_database(&mut self, id: i64) -> Result<()> {
        self.write(|w| w.delete_motion_database(id))
    }

    /// Marks every build still `building` as `failed` with `reason`, in one transaction; returns their ids.
    /// For a database process starting: a build is only ever under way in the process that started it, so
    /// one left `building` in the file was interrupted (the process was killed or the machine stopped).
    pub fn fail_interrupted_builds(&mut self, reason: &str) -> Result<Vec<i64>> {
        self.write(|w| {
            let ids: Vec<i64> = w
                .ctx()
                .list_motion_databases(&MotionDatabaseFilter { status: Some(BuildStatus::Building) })?
                .into_iter()
                .map(|s| s.id)
                .collect();
            for &id in &ids {
                w.update_motion_database(id, BuildStatus::Failed, None, Some(reason))?;
            }
            Ok(ids)
        })
    }

    /// How the CMPs changed since motion database `id` was built (added, removed, newer revision).
    pub fn motion_database_staleness(&self, id: i64) -> Result<Staleness> {
        self.ctx().staleness(id)
    }
}

impl Writer<'_> {
    fn ctx(&self) -> tables::Ctx<'_> {
        tables::Ctx { conn: &self.tx, path: self.path, options: self.options }
    }

    pub fn put_demonstration(
        &mut self,
        d: &NewDemonstration,
        mode: WriteMode,
    ) -> Result<DemonstrationRecord> {
        self.ctx().put_demonstration(d, mode)
    }
    pub fn get_demonstration(&self, name: &str) -> Result<DemonstrationRecord> {
        self.ctx().get_demonstration(name)
    }
    pub fn delete_demonstration(&mut self, name: &str) -> Result<()> {
        self.ctx().delete_demonstration(name)
    }
    pub fn put_cmp(&mut self, cmp: &NewCmp, mode: WriteMode) -> Result<CmpRecord> {
        self.ctx().put_cmp(cmp, mode)
    }
    pub fn get_cmp(&self, name: &str) -> Result<CmpRecord> {
        self.ctx().get_cmp(name)
    }
    pub fn delete_cmp(&mut self, name: &str) -> Result<()> {
        self.ctx().delete_cmp(name)
    }
    pub fn cmp_set(&self) -> Result<Vec<CmpRevision>> {
        self.ctx().cmp_set()
    }
    pub fn add_run(&mut self, run: &NewRun) -> Result<RunRecord> {
        self.ctx().add_run(run)
    }
    pub fn delete_run(&mut self, id: i64) -> Result<()> {
        self.ctx().delete_run(id)
    }
    pub fn add_motion_database(&mut self, db: &NewMotionDatabase) -> Result<MotionDatabaseSummary> {
        self.ctx().add_motion_database(db)
    }
    pub fn update_motion_database(
        &mut self,
        id: i64,
        status: BuildStatus,
        data: Option<&[u8]>,
        error: Option<&str>,
    ) -> Result<MotionDatabaseSummary> {
        self.ctx().update_motion_database(id, status, data, error)
    }
    pub fn delete_motion_database(&mut self, id: i64) -> Result<()> {
        self.ctx().delete_motion_database(id)
    }
}
