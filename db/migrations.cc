// Migrations are plain SQL text compiled into vigild, so a binary and the
// schema it expects can never disagree, and a fresh file and an upgraded one
// go through exactly the same scripts. Version bookkeeping is a table, not
// PRAGMA user_version, so each applied step has a row saying when.
#include "db/migrations.h"

#include <sqlite3.h>

#include "db/sqlite_status.h"

namespace vigil {
namespace {

// Version 1: sweeps, their trials (queue state and result in one row, so a
// result and the end of its lease are a single row update), workers, and
// per-sweep counts of trials by state.
// Trial seeds are stored as the int64 with the same bits as the uint64 seed.
constexpr const char* kV1 = R"sql(
CREATE TABLE sweeps (
  id               INTEGER PRIMARY KEY,
  name             TEXT    NOT NULL,
  spec_json        TEXT    NOT NULL,
  state            TEXT    NOT NULL DEFAULT 'queued'
                   CHECK (state IN ('queued', 'running', 'done', 'cancelled', 'failed')),
  total            INTEGER NOT NULL CHECK (total > 0),
  created_ms       INTEGER NOT NULL,
  finished_ms      INTEGER,
  record_telemetry INTEGER NOT NULL DEFAULT 0 CHECK (record_telemetry IN (0, 1))
);

CREATE TABLE workers (
  id            INTEGER PRIMARY KEY,
  name          TEXT    NOT NULL,
  host          TEXT    NOT NULL,
  threads       INTEGER NOT NULL,
  registered_ms INTEGER NOT NULL,
  last_seen_ms  INTEGER NOT NULL
);

CREATE TABLE trials (
  sweep_id         INTEGER NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
  idx              INTEGER NOT NULL CHECK (idx >= 0),
  state            TEXT    NOT NULL DEFAULT 'queued'
                   CHECK (state IN ('queued', 'leased', 'done', 'failed')),
  worker_id        INTEGER REFERENCES workers (id),
  lease_expires_ms INTEGER,
  attempts         INTEGER NOT NULL DEFAULT 0,
  last_error       TEXT,
  map              TEXT,
  n                INTEGER,
  k                INTEGER,
  algorithm        TEXT,
  comm_range       TEXT,
  pm               INTEGER,
  source           TEXT,
  repeat           INTEGER,
  seed             INTEGER,
  idleness         REAL,
  ttf              REAL,
  found            INTEGER,
  csv_line         TEXT,
  finished_ms      INTEGER,
  PRIMARY KEY (sweep_id, idx),
  CHECK ((state = 'leased') = (lease_expires_ms IS NOT NULL)),
  CHECK ((state = 'done') = (csv_line IS NOT NULL))
);

-- Claims take a sweep's queued trials in index order and exports read its
-- done trials in index order: both are range scans of this index.
CREATE INDEX trials_by_state ON trials (sweep_id, state, idx);

-- Expired leases: only leased trials are in it, so it stays small.
CREATE INDEX trials_leased ON trials (lease_expires_ms) WHERE state = 'leased';

CREATE INDEX sweeps_by_state ON sweeps (state, id);

-- Trials per state for each sweep, so a sweep's progress is one row read
-- however large the sweep is. Trials are only ever inserted by CreateSweep,
-- which sets queued = total in the same transaction; every later change of
-- a trial's state, by any statement, is counted by the trigger.
CREATE TABLE sweep_counts (
  sweep_id INTEGER PRIMARY KEY REFERENCES sweeps (id) ON DELETE CASCADE,
  queued   INTEGER NOT NULL DEFAULT 0,
  leased   INTEGER NOT NULL DEFAULT 0,
  done     INTEGER NOT NULL DEFAULT 0,
  failed   INTEGER NOT NULL DEFAULT 0
);

CREATE TRIGGER trials_state_counted AFTER UPDATE OF state ON trials
WHEN OLD.state <> NEW.state BEGIN
  UPDATE sweep_counts SET
    queued = queued - (OLD.state = 'queued') + (NEW.state = 'queued'),
    leased = leased - (OLD.state = 'leased') + (NEW.state = 'leased'),
    done   = done   - (OLD.state = 'done')   + (NEW.state = 'done'),
    failed = failed - (OLD.state = 'failed') + (NEW.state = 'failed')
  WHERE sweep_id = NEW.sweep_id;
END;
)sql";

// Version 2: a worker's own faults apart from its trials'.
//  - trials.map_sha256: the content hash of the map a result ran on (also
//    the last field of its csv_line); NULL for results stored before.
//  - trials.error_worker_id: the first worker that reported the trial's own
//    error; a second, different worker reporting one fails the trial.
//  - workers: environment errors (a map that cannot be had, no memory...)
//    in all and in a row since the worker's last stored result, the latest
//    one, and until when Claim gives the worker nothing.
// ADD COLUMN only: existing rows keep their values, new columns start NULL
// or 0, and no table is rebuilt (a paper-sized database upgrades at once).
constexpr const char* kV2 = R"sql(
ALTER TABLE trials ADD COLUMN map_sha256 TEXT;
ALTER TABLE trials ADD COLUMN error_worker_id INTEGER REFERENCES workers (id);

ALTER TABLE workers ADD COLUMN errors          INTEGER NOT NULL DEFAULT 0;
ALTER TABLE workers ADD COLUMN recent_errors   INTEGER NOT NULL DEFAULT 0;
ALTER TABLE workers ADD COLUMN last_error      TEXT;
ALTER TABLE workers ADD COLUMN last_error_ms   INTEGER;
ALTER TABLE workers ADD COLUMN paused_until_ms INTEGER NOT NULL DEFAULT 0;
)sql";

// Version 3: a worker that vanishes is not evidence against the
// trial it held.
//  - trials.expired_workers: the workers whose lease on the trial ran out,
//    as ",3,7,"; a trial fails for its expiries only once --max-attempts
//    different workers lost it (or after 3 × --max-attempts expiries).
constexpr const char* kV3 = R"sql(
ALTER TABLE trials ADD COLUMN expired_workers TEXT;
)sql";

// Version 4: a sweep's spec in a table of its own. In sweeps, a spec_json
// column before the columns every progress read needs (state, total, ...)
// makes each such read walk the spec's overflow pages (10 MB for a 10 MB
// spec), slowing every claim, list and watch. In its own table the spec is
// read only by the calls that need it (planning, GetSweep's FULL view).
constexpr const char* kV4 = R"sql(
CREATE TABLE sweep_specs (
  sweep_id  INTEGER PRIMARY KEY REFERENCES sweeps (id) ON DELETE CASCADE,
  spec_json TEXT    NOT NULL
);
INSERT INTO sweep_specs (sweep_id, spec_json) SELECT id, spec_json FROM sweeps;
ALTER TABLE sweeps DROP COLUMN spec_json;
)sql";

// Version 5: trials leased in ranges, with no row until they
// need one.
//  - sweeps.next_idx: trials next_idx..total-1 have never been leased. A
//    claim leases a run of them by moving next_idx and storing one
//    lease_ranges row, instead of one UPDATE per trial; CreateSweep stores
//    no trial rows at all.
//  - lease_ranges: a live range lease, first_idx..end_idx-1 to one worker;
//    always the trials' first lease (attempt 1): a trial leased again is
//    leased by its row.
//  - A trials row exists only for a trial below next_idx that has a result,
//    failed, or fell out of its range (the range expired, was released or
//    cancelled, or the trial failed or was given back on its own); a row
//    always says the trial's state. A trial below next_idx without a row is
//    leased under the range that covers it; one at or above is queued.
//  - trials_by_state gives way to a partial index of the queued rows.
// The sweeps stored before keep their rows: their next_idx is their total.
constexpr const char* kV5 = R"sql(
ALTER TABLE sweeps ADD COLUMN next_idx INTEGER NOT NULL DEFAULT 0;
UPDATE sweeps SET next_idx = total;

CREATE TABLE lease_ranges (
  id         INTEGER PRIMARY KEY,
  sweep_id   INTEGER NOT NULL REFERENCES sweeps (id) ON DELETE CASCADE,
  first_idx  INTEGER NOT NULL CHECK (first_idx >= 0),
  end_idx    INTEGER NOT NULL,
  worker_id  INTEGER NOT NULL REFERENCES workers (id),
  expires_ms INTEGER NOT NULL,
  CHECK (end_idx > first_idx)
);
CREATE UNIQUE INDEX lease_ranges_by_first ON lease_ranges (sweep_id, first_idx);
CREATE INDEX lease_ranges_by_expiry ON lease_ranges (expires_ms);

-- Claims look for queued rows only, a few; every other read by state
-- walks a sweep's rows in index order anyway. So a result stored writes no
-- index entry by state (which would be a quarter of its cost).
DROP INDEX trials_by_state;
CREATE INDEX trials_queued ON trials (sweep_id, idx) WHERE state = 'queued';
)sql";

// Version 6: workers vigild may forget, and workers that said they left.
//  - workers.leased_ever: 0 until the worker is first leased a trial. No
//    trial, range or error refers to a worker that never held a lease, so
//    registration deletes such a worker once it has been silent for
//    --forget-workers-ms; the others keep their rows (their trials name
//    them) and are only hidden from the list. Workers stored before count
//    as leased.
//  - workers.left_ms: when the worker said it exits (ReleaseTrials'
//    leaving); NULL while it runs, and again once it calls anything else.
constexpr const char* kV6 = R"sql(
ALTER TABLE workers ADD COLUMN leased_ever INTEGER NOT NULL DEFAULT 1;
ALTER TABLE workers ADD COLUMN left_ms     INTEGER;
)sql";

// Version 7: a result's role policy (TrialRow::roles, role_config) and its
// number of role changes, so that the analysis tells policies apart. NULL
// for static, no parameters and no change: a result of a static trial
// stores nothing more.
constexpr const char* kV7 = R"sql(
ALTER TABLE trials ADD COLUMN roles         TEXT;
ALTER TABLE trials ADD COLUMN role_config   TEXT;
ALTER TABLE trials ADD COLUMN role_switches INTEGER;
)sql";

const std::vector<Migration> kMigrations = {
    {1, kV1},
    {2, kV2},
    {3, kV3},
    {4, kV4},
    {5, kV5},
    {6, kV6},
    {7, kV7},
};

// Runs `sql` (possibly several statements); on failure the Status.
Status Exec(sqlite3* db, const char* sql, const std::string& path) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql, nullptr, nullptr, &err);
  sqlite3_free(err);  // the same text as sqlite3_errmsg, which SqliteStatus reads
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, path);
  return Status::Ok();
}

void RollbackIfOpen(sqlite3* db) {
  if (sqlite3_get_autocommit(db) == 0) sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
}

// A single integer from `sql`, or `fallback` when it yields no row or NULL.
Result<long long> QueryInt(sqlite3* db, const char* sql, long long fallback) {
  sqlite3_stmt* st = nullptr;
  int rc = sqlite3_prepare_v2(db, sql, -1, &st, nullptr);
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, "");
  long long v = fallback;
  rc = sqlite3_step(st);
  if (rc == SQLITE_ROW) {
    if (sqlite3_column_type(st, 0) != SQLITE_NULL) v = sqlite3_column_int64(st, 0);
  } else if (rc != SQLITE_DONE) {
    Status s = SqliteStatus(db, rc, "");
    sqlite3_finalize(st);
    return s;
  }
  sqlite3_finalize(st);
  return v;
}

}  // namespace

const std::vector<Migration>& SchemaMigrations() { return kMigrations; }

Result<int> SchemaVersion(sqlite3* db) {
  Result<long long> has_table = QueryInt(
      db, "SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'schema_version'", 0);
  if (!has_table.ok()) return has_table.status();
  if (has_table.value() == 0) return 0;
  Result<long long> v = QueryInt(db, "SELECT max(version) FROM schema_version", 0);
  if (!v.ok()) return v.status();
  return static_cast<int>(v.value());
}

Result<int> ApplyMigrations(sqlite3* db, const std::vector<Migration>& migrations, const std::string& path,
                            long long now_ms) {
  const int latest = migrations.empty() ? 0 : migrations.back().version;
  auto too_new = [&](int v) {
    return Status::InvalidArgument(path + ": schema version " + std::to_string(v) +
                                   " is newer than this vigil understands (" + std::to_string(latest) +
                                   "); it was written by a newer vigild — run that version, or a copy of "
                                   "the file with it");
  };
  // Read-only first: a file already up to date opens without a write.
  Result<int> current = SchemaVersion(db);
  if (!current.ok()) return current.status().WithPrefix("reading the schema version: ");
  if (current.value() > latest) return too_new(current.value());
  if (current.value() == latest) return latest;
  if (current.value() == 0) {
    Result<long long> tables = QueryInt(db, "SELECT count(*) FROM sqlite_master", 0);
    if (!tables.ok()) return tables.status().WithPrefix("reading the schema: ");
    if (tables.value() != 0) {
      return Status::InvalidArgument(path + ": not a vigil database (it has tables but no schema_version)");
    }
  }

  for (const Migration& m : migrations) {
    // Each step re-reads the version inside its own write transaction.
    Status s = Exec(db, "BEGIN IMMEDIATE", path);
    if (!s.ok()) return s.WithPrefix("migration " + std::to_string(m.version) + ": ");
    s = Exec(db,
             "CREATE TABLE IF NOT EXISTS schema_version ("
             "  version INTEGER PRIMARY KEY, applied_ms INTEGER NOT NULL)",
             path);
    Result<int> v = s.ok() ? SchemaVersion(db) : Result<int>(s);
    if (!v.ok()) {
      RollbackIfOpen(db);
      return v.status().WithPrefix("migration " + std::to_string(m.version) + ": ");
    }
    if (v.value() > latest) {
      RollbackIfOpen(db);
      return too_new(v.value());
    }
    if (v.value() >= m.version) {
      RollbackIfOpen(db);
      continue;
    }
    if (v.value() != m.version - 1) {
      RollbackIfOpen(db);
      return Status::InvalidArgument(path + ": schema version " + std::to_string(v.value()) +
                                     " cannot be upgraded by migration " + std::to_string(m.version));
    }
    s = Exec(db, m.sql, path);
    if (s.ok()) {
      const std::string mark = "INSERT INTO schema_version (version, applied_ms) VALUES (" +
                               std::to_string(m.version) + ", " + std::to_string(now_ms) + ")";
      s = Exec(db, mark.c_str(), path);
    }
    if (s.ok()) s = Exec(db, "COMMIT", path);
    if (!s.ok()) {
      RollbackIfOpen(db);
      return s.WithPrefix("migration " + std::to_string(m.version) + ": ");
    }
  }
  return latest;
}

}  // namespace vigil
