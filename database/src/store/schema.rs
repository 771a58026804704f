//! The store's schema and its migrations.
//!
//! `PRAGMA user_version` holds the schema version: version v means `MIGRATIONS[..v]` have been applied.
//! Migrations run in one `BEGIN IMMEDIATE` transaction (so concurrent openers serialize and the second one
//! finds nothing to do). `PRAGMA application_id` marks the file as a reach store.
//!
//! To change the schema, append a migration (never edit a released one); `SCHEMA_VERSION` follows.

/// `PRAGMA application_id` of a reach store ("REAC").
pub const APPLICATION_ID: i64 = 0x5245_4143;

/// Each entry takes the schema from version `index` to `index + 1`.
pub const MIGRATIONS: &[&str] = &[
    // 1: demonstrations, CMPs, runs, built motion databases.
    r#"
    CREATE TABLE demonstrations (
        name            TEXT PRIMARY KEY NOT NULL,
        created_unix_ms INTEGER NOT NULL,
        updated_unix_ms INTEGER NOT NULL,
        metadata        TEXT NOT NULL CHECK (json_valid(metadata)),
        recording       TEXT,
        kinematic_dmp   TEXT NOT NULL CHECK (json_valid(kinematic_dmp))
    ) STRICT;

    CREATE TABLE cmps (
        name            TEXT PRIMARY KEY NOT NULL,
        revision        INTEGER NOT NULL UNIQUE,
        created_unix_ms INTEGER NOT NULL,
        updated_unix_ms INTEGER NOT NULL,
        provenance_kind TEXT NOT NULL CHECK (provenance_kind IN ('demonstrated', 'synthesized')),
        provenance      TEXT NOT NULL CHECK (json_valid(provenance)),
        body            TEXT NOT NULL CHECK (json_valid(body)),
        time_scales     TEXT NOT NULL CHECK (json_valid(time_scales)),
        fit_report      TEXT NOT NULL CHECK (json_valid(fit_report))
    ) STRICT;
    CREATE INDEX cmps_by_kind ON cmps (provenance_kind, name);

    CREATE TABLE runs (
        id               INTEGER PRIMARY KEY AUTOINCREMENT,
        cmp_name         TEXT NOT NULL REFERENCES cmps (name) ON DELETE RESTRICT,
        controller       TEXT NOT NULL CHECK (controller IN ('C_high', 'C_low', 'C_low+tau_ff')),
        time_scale       REAL NOT NULL CHECK (time_scale > 0),
        status           TEXT NOT NULL CHECK (status IN ('completed', 'aborted')),
        abort_reason     TEXT,
        tracking         TEXT NOT NULL CHECK (json_valid(tracking)),
        recording        TEXT,
        started_unix_ms  INTEGER NOT NULL,
        finished_unix_ms INTEGER NOT NULL,
        CHECK ((status = 'aborted') = (abort_reason IS NOT NULL))
    ) STRICT;
    CREATE INDEX runs_by_cmp ON runs (cmp_name, id);

    CREATE TABLE motion_databases (
        id              INTEGER PRIMARY KEY AUTOINCREMENT,
        created_unix_ms INTEGER NOT NULL,
        updated_unix_ms INTEGER NOT NULL,
        status          TEXT NOT NULL CHECK (status IN ('building', 'ready', 'failed')),
        error           TEXT,
        parameters      TEXT NOT NULL CHECK (json_valid(parameters)),
        cmp_set         TEXT NOT NULL CHECK (json_valid(cmp_set)),
        format_version  INTEGER,
        data            BLOB
    ) STRICT;

    -- Store-wide counter giving every CMP write a new revision (so a motion database can tell which CMP
    -- versions it was built from, even across overwrites and delete + re-add).
    CREATE TABLE counters (
        name  TEXT PRIMARY KEY NOT NULL,
        value INTEGER NOT NULL
    ) STRICT;
    INSERT INTO counters (name, value) VALUES ('cmp_revision', 0);
    "#,
    // 2: runs streamed while they execute, so that a run whose executor is lost is stored with what arrived.
    r#"
    CREATE TABLE run_streams (
        id              INTEGER PRIMARY KEY AUTOINCREMENT,
        executor        TEXT NOT NULL,
        header          TEXT NOT NULL CHECK (json_valid(header)),
        rows            INTEGER NOT NULL CHECK (rows >= 0),
        last_time       REAL,
        last_unix_ms    INTEGER NOT NULL,
        -- Set when the database stored the stream as an aborted run (its executor lost).
        run_id          INTEGER UNIQUE REFERENCES runs (id) ON DELETE CASCADE
    ) STRICT;
    CREATE TABLE run_stream_chunks (
        stream_id       INTEGER NOT NULL REFERENCES run_streams (id) ON DELETE CASCADE,
        first_row       INTEGER NOT NULL,
        samples         TEXT NOT NULL CHECK (json_valid(samples)),
        PRIMARY KEY (stream_id, first_row)
    ) STRICT;
    "#,
];

/// The schema version this code writes and understands.
pub const SCHEMA_VERSION: i64 = MIGRATIONS.len() as i64;
