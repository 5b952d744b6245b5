// ExperimentStore design.
//
// One SQLite connection per process, serialised by a mutex: vigild is the
// only client of the file, SQLite serialises writers anyway, and a single
// connection means no SQLITE_BUSY between our own threads. Every write is one
// BEGIN IMMEDIATE transaction, so each public call is all-or-nothing: on any
// error the transaction rolls back (Txn's destructor) and nothing the call
// did is visible. Prepared statements are cached and always reset after use,
// so a failed call leaves no state behind and the next call starts clean —
// that is what lets the store recover by itself after a full disk.
//
// A trial's queue state and its result live in one row. Storing a result is
// "UPDATE ... SET state = 'done' ... WHERE state <> 'done'": the first
// report changes the row, a later one changes nothing and is a duplicate.
// Because a result is only ever written by that one statement inside a
// committed transaction, "exactly once" holds across crashes too.
//
// Durability: WAL with synchronous=NORMAL for the queue traffic (claims,
// heartbeats, reports, failures). In WAL mode a commit is appended to the
// -wal file before COMMIT returns; NORMAL only skips the fsync. A crash of
// vigild — killed, aborted, out of memory — cannot lose a committed
// transaction, since the kernel already has the data; only a power loss or
// kernel crash can, and then SQLite rolls back to an earlier consistent
// commit. For this traffic that is harmless: a lost claim or report leaves
// its trial queued or leased, the lease expires and the trial (which is
// deterministic) runs again with the same result. Calls whose loss a user
// would notice — accepting a sweep, cancelling one, registering a worker
// (whose id must never be handed out twice) — switch to synchronous=FULL for
// their commit, which fsyncs the WAL and with it everything before.
//
// Sweep counts (queued/leased/done/failed) live in sweep_counts, updated by
// a trigger on every change of a trial's state, in the same transaction. A
// GROUP BY over the (sweep_id, state) index was measured at 6-15 ms for an
// 87,480-trial sweep — fine once, too slow for vigild, which reads a sweep's
// progress on every claim and every streaming poll; the trigger costs about
// a microsecond per state change and cannot drift from the rows.
#include "db/experiment_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <set>
#include <unordered_map>
#include <utility>

#include "db/migrations.h"
#include "db/sqlite_status.h"

#define VIGIL_CONCAT_INNER(a, b) a##b
#define VIGIL_CONCAT(a, b) VIGIL_CONCAT_INNER(a, b)
#define RETURN_IF_ERROR(expr)           \
  do {                                  \
    ::vigil::Status _status = (expr);   \
    if (!_status.ok()) return _status;  \
  } while (0)
#define ASSIGN_OR_RETURN_IMPL(tmp, lhs, expr) \
  auto tmp = (expr);                          \
  if (!tmp.ok()) return tmp.status();         \
  lhs = std::move(tmp).value()
#define ASSIGN_OR_RETURN(lhs, expr) ASSIGN_OR_RETURN_IMPL(VIGIL_CONCAT(_result_, __LINE__), lhs, expr)

namespace vigil {
namespace {

constexpr int kBusyTimeoutMs = 5000;
constexpr int kExportChunk = 1024;
// CreateSweep needs this much free space on the database's disk, plus
// kSweepBytesPerTrial for each trial (its queued row and index entries,
// once in the WAL and once in the database). The reserve is one WAL's worth
// (SQLite checkpoints at 1,000 pages, 4 MiB): a disk with less is full for
// practical purposes, and the results of the sweeps already running need it.
constexpr std::uint64_t kSweepReserveBytes = 4u << 20;
constexpr std::uint64_t kSweepBytesPerTrial = 128;
// CreateSweep inserts a sweep's trials this many per transaction and lets go
// of the store between them: about 30 ms each here, so a claim or heartbeat
// waits that long at most behind a 9-million-trial sweep being stored,
// instead of the whole 18 s (docs/STORAGE.md, "Accepting a sweep").
constexpr std::int64_t kCreateChunk = 16384;

std::int64_t WallClockMs() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

std::optional<SweepState> ParseSweepState(const std::string& s) {
  for (SweepState v : {SweepState::kQueued, SweepState::kRunning, SweepState::kDone, SweepState::kCancelled,
                       SweepState::kFailed}) {
    if (s == ToString(v)) return v;
  }
  return std::nullopt;
}

std::optional<TrialPhase> ParseTrialPhase(const std::string& s) {
  for (TrialPhase v : {TrialPhase::kQueued, TrialPhase::kLeased, TrialPhase::kDone, TrialPhase::kFailed}) {
    if (s == ToString(v)) return v;
  }
  return std::nullopt;
}

// Seeds are uint64; SQLite integers are int64. Same bits both ways.
std::int64_t SeedToDb(std::uint64_t s) { return static_cast<std::int64_t>(s); }
std::uint64_t SeedFromDb(std::int64_t s) { return static_cast<std::uint64_t>(s); }

}  // namespace

const char* ToString(SweepState s) {
  switch (s) {
    case SweepState::kQueued: return "queued";
    case SweepState::kRunning: return "running";
    case SweepState::kDone: return "done";
    case SweepState::kCancelled: return "cancelled";
    case SweepState::kFailed: return "failed";
  }
  return "?";
}

const char* ToString(TrialPhase p) {
  switch (p) {
    case TrialPhase::kQueued: return "queued";
    case TrialPhase::kLeased: return "leased";
    case TrialPhase::kDone: return "done";
    case TrialPhase::kFailed: return "failed";
  }
  return "?";
}

// A cached statement in use: binds parameters in order, steps, reads
// columns, and is reset (bindings cleared) when it goes out of scope.
class Stmt {
 public:
  Stmt(sqlite3* db, sqlite3_stmt* st, const std::string* path) : db_(db), st_(st), path_(path) {}
  Stmt(Stmt&& o) noexcept : db_(o.db_), st_(std::exchange(o.st_, nullptr)), path_(o.path_), next_(o.next_),
                            bind_rc_(o.bind_rc_) {}
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  Stmt& operator=(Stmt&&) = delete;
  ~Stmt() {
    if (st_ != nullptr) {
      sqlite3_reset(st_);
      sqlite3_clear_bindings(st_);
    }
  }

  Stmt& Bind(std::int64_t v) { return Check(sqlite3_bind_int64(st_, ++next_, v)); }
  Stmt& Bind(int v) { return Bind(static_cast<std::int64_t>(v)); }
  Stmt& Bind(bool v) { return Bind(static_cast<std::int64_t>(v ? 1 : 0)); }
  Stmt& Bind(double v) { return Check(sqlite3_bind_double(st_, ++next_, v)); }
  Stmt& Bind(const std::string& v) {
    return Check(sqlite3_bind_text(st_, ++next_, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Stmt& BindNull() { return Check(sqlite3_bind_null(st_, ++next_)); }

  // True with a row, false when done.
  Result<bool> Step() {
    if (bind_rc_ != SQLITE_OK) return SqliteStatus(db_, bind_rc_, *path_);
    const int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    return SqliteStatus(db_, rc, *path_);
  }
  // Runs a statement that returns no rows.
  Status Run() {
    Result<bool> r = Step();
    if (!r.ok()) return r.status();
    return Status::Ok();
  }
  int Changes() const { return sqlite3_changes(db_); }

  bool IsNull(int c) const { return sqlite3_column_type(st_, c) == SQLITE_NULL; }
  std::int64_t Int(int c) const { return sqlite3_column_int64(st_, c); }
  double Real(int c) const { return sqlite3_column_double(st_, c); }
  std::string Text(int c) const {
    const unsigned char* p = sqlite3_column_text(st_, c);
    if (p == nullptr) return std::string();
    return std::string(reinterpret_cast<const char*>(p), static_cast<std::size_t>(sqlite3_column_bytes(st_, c)));
  }

 private:
  Stmt& Check(int rc) {
    if (rc != SQLITE_OK && bind_rc_ == SQLITE_OK) bind_rc_ = rc;
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* st_;
  const std::string* path_;
  int next_ = 0;
  int bind_rc_ = SQLITE_OK;
};

struct ExperimentStore::Rep {
  std::string path;
  sqlite3* db = nullptr;
  std::mutex mu;  // guards everything below and every use of db
  std::unordered_map<const char*, sqlite3_stmt*> cache;  // keyed by the SQL literal
  StoreStats stats;

  ~Rep() {
    for (auto& [sql, st] : cache) sqlite3_finalize(st);
    if (db != nullptr) sqlite3_close(db);
  }

  Result<Stmt> Prepare(const char* sql) {
    if (db == nullptr) {
      return Status::IoError(path + ": the database could not be opened again after it became writable; "
                             "the next write retries");
    }
    auto it = cache.find(sql);
    if (it == cache.end()) {
      sqlite3_stmt* st = nullptr;
      const int rc = sqlite3_prepare_v3(db, sql, -1, SQLITE_PREPARE_PERSISTENT, &st, nullptr);
      if (rc != SQLITE_OK) return SqliteStatus(db, rc, path);
      it = cache.emplace(sql, st).first;
    }
    return Stmt(db, it->second, &path);
  }

  Status Exec(const char* sql) {
    ASSIGN_OR_RETURN(Stmt st, Prepare(sql));
    return st.Run();
  }

  std::string Folder() const {
    const std::string f = std::filesystem::path(path).parent_path().string();
    return f.empty() ? "." : f;
  }
  // Called before every write: refuses it when the file or its folder is
  // read-only, and reopens a connection that SQLite opened read-only (the
  // file was not writable at Open) once the file is writable again.
  Status Writable();
  // Refuses a sweep of `trials` when the disk lacks the room for it.
  Status RoomForSweep(std::int64_t trials);

  // Operations, called with mu held; errors without the operation's name.
  // CreateSweep's steps: the sweep and its spec; trials [from, to); its
  // counts, which make it visible; or, on failure, its removal.
  Result<std::int64_t> BeginSweep(const std::string& name, const std::string& spec_json, std::int64_t total,
                                  bool record_telemetry, std::int64_t now_ms);
  Status InsertTrials(std::int64_t sweep_id, std::int64_t from, std::int64_t to);
  Status FinishSweep(std::int64_t sweep_id, std::int64_t total);
  Status DropTrials(std::int64_t sweep_id, std::int64_t from, std::int64_t to);
  Status DropUnfinishedSweep(std::int64_t sweep_id);
  // Sweeps a crash left half-inserted (no sweep_counts row): their ids.
  Result<std::vector<std::int64_t>> UnfinishedSweeps();
  Result<std::int64_t> RegisterWorker(const std::string& name, const std::string& host, int threads,
                                      std::int64_t now_ms);
  Status TouchWorker(std::int64_t worker_id, std::int64_t now_ms);
  Status CheckWorker(std::int64_t worker_id);
  Result<std::int64_t> ReclaimExpired(std::int64_t now_ms, int max_attempts);
  Result<std::vector<Lease>> Claim(std::int64_t worker_id, int max_trials, std::int64_t lease_ms,
                                   std::int64_t now_ms, int max_attempts, WorkerHealth* paused,
                                   const std::function<bool()>& gave_up);
  Result<WorkerHealth> Health(std::int64_t worker_id);
  Result<std::vector<Lease>> Heartbeat(std::int64_t worker_id, const std::vector<Lease>& held,
                                       std::int64_t lease_ms, std::int64_t now_ms);
  Result<std::vector<ReportStatus>> Report(std::int64_t worker_id, const std::vector<TrialOutcome>& outcomes,
                                           std::int64_t now_ms, std::int64_t* duplicates);
  Status Fail(std::int64_t worker_id, std::int64_t sweep_id, std::int64_t index, const std::string& error,
              int max_attempts, std::int64_t now_ms);
  Status Release(std::int64_t worker_id, const std::vector<Lease>& leases);
  Status ReleaseLocked(std::int64_t worker_id, const std::vector<Lease>& leases);
  Result<WorkerHealth> ReportWorkerError(std::int64_t worker_id, const std::vector<Lease>& leases,
                                         const std::string& error, const WorkerErrorPolicy& policy,
                                         std::int64_t now_ms);
  Result<std::int64_t> Cancel(std::int64_t sweep_id, std::int64_t now_ms);
  Status FinishIfComplete(std::int64_t sweep_id, std::int64_t now_ms);
  Result<SweepState> SweepStateOf(std::int64_t sweep_id);
  Result<std::vector<SweepInfo>> Sweeps(std::optional<std::int64_t> only, SweepView view);
  Result<std::vector<TrialRow>> Results(std::int64_t sweep_id);
  Result<std::vector<std::pair<std::int64_t, std::string>>> CsvChunk(std::int64_t sweep_id, std::int64_t after);
  Result<TrialState> GetTrial(std::int64_t sweep_id, std::int64_t index);
  Result<std::vector<TrialSummary>> ListTrials(std::int64_t sweep_id);
  Result<std::vector<WorkerRecord>> ListWorkers(int limit);
  Result<StoreSettings> Settings();
  Result<Totals> CountTotals(std::int64_t since_ms);
};

namespace {

// A write transaction. Destroyed before Commit() succeeded, it rolls back;
// with `durable`, its commit is fsynced (synchronous=FULL for this one).
class Txn {
 public:
  Txn(sqlite3* db, const std::string& path, bool durable) : db_(db), path_(path), durable_(durable) {}
  Txn(const Txn&) = delete;
  Txn& operator=(const Txn&) = delete;
  ~Txn() {
    if (sqlite3_get_autocommit(db_) == 0) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    if (durable_) sqlite3_exec(db_, "PRAGMA synchronous = NORMAL", nullptr, nullptr, nullptr);
  }
  Status Begin() {
    if (durable_) RETURN_IF_ERROR(Exec("PRAGMA synchronous = FULL"));
    return Exec("BEGIN IMMEDIATE");
  }
  Status Commit() { return Exec("COMMIT"); }

 private:
  Status Exec(const char* sql) {
    const int rc = sqlite3_exec(db_, sql, nullptr, nullptr, nullptr);
    return rc == SQLITE_OK ? Status::Ok() : SqliteStatus(db_, rc, path_);
  }
  sqlite3* db_;
  const std::string& path_;
  bool durable_;
};

Status NoSweep(std::int64_t id) { return Status::NotFound("no sweep " + std::to_string(id)); }
Status NoWorker(std::int64_t id) {
  return Status::NotFound("no worker " + std::to_string(id) + " (workers register first)");
}

TrialRow ReadRow(const Stmt& st, int c) {
  TrialRow r;
  r.map = st.Text(c + 0);
  r.n = static_cast<int>(st.Int(c + 1));
  r.k = static_cast<int>(st.Int(c + 2));
  r.algorithm = st.Text(c + 3);
  r.comm_range = st.Text(c + 4);
  r.pm = st.Int(c + 5) != 0;
  r.source = st.Text(c + 6);
  r.repeat = static_cast<int>(st.Int(c + 7));
  r.seed = SeedFromDb(st.Int(c + 8));
  r.idleness = st.Real(c + 9);
  r.ttf = st.Real(c + 10);
  r.found = st.Int(c + 11) != 0;
  r.map_sha256 = st.Text(c + 12);  // NULL (results stored before version 2) reads as ""
  return r;
}

#define VIGIL_ROW_COLUMNS \
  "map, n, k, algorithm, comm_range, pm, source, repeat, seed, idleness, ttf, found, map_sha256"
#define VIGIL_SWEEP_COLUMNS                                                                        \
  "s.id, s.name, s.state, s.total, s.created_ms, s.finished_ms, s.record_telemetry, " \
  "c.queued, c.leased, c.done, c.failed"

}  // namespace

// ---- writes ----------------------------------------------------------------

// A sweep is visible (to Sweeps, SweepStateOf, Claim, Report...) once its
// sweep_counts row exists: FinishSweep inserts that row, durably, after the
// last trial. Until then the sweep is being inserted, and nothing else can
// see or change it.
Result<std::int64_t> ExperimentStore::Rep::BeginSweep(const std::string& name, const std::string& spec_json,
                                                      std::int64_t total, bool record_telemetry,
                                                      std::int64_t now_ms) {
  if (total < 1) {
    return Status::InvalidArgument("a sweep needs at least one trial, got " + std::to_string(total));
  }
  // Checked first: SQLite alone would often accept a small sweep on a full
  // disk (into WAL space it already holds) and fail later, at random.
  RETURN_IF_ERROR(RoomForSweep(total));
  // Not fsynced: FinishSweep's durable commit covers everything before it.
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  std::int64_t id = 0;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO sweeps (name, state, total, created_ms, record_telemetry) "
                                      "VALUES (?, 'queued', ?, ?, ?)"));
    RETURN_IF_ERROR(st.Bind(name).Bind(total).Bind(now_ms).Bind(record_telemetry).Run());
    id = sqlite3_last_insert_rowid(db);
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO sweep_specs (sweep_id, spec_json) VALUES (?, ?)"));
    RETURN_IF_ERROR(st.Bind(id).Bind(spec_json).Run());
  }
  RETURN_IF_ERROR(txn.Commit());
  return id;
}

Status ExperimentStore::Rep::InsertTrials(std::int64_t sweep_id, std::int64_t from, std::int64_t to) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  // One statement generates the indices inside SQLite: about four times
  // faster than stepping an INSERT per row (87,480 rows in ~0.15 s).
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("WITH RECURSIVE i (n) AS (SELECT ?2 UNION ALL SELECT n + 1 FROM i "
                                      "  WHERE n + 1 < ?3) "
                                      "INSERT INTO trials (sweep_id, idx) SELECT ?1, n FROM i"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Bind(from).Bind(to).Run());
    if (st.Changes() != to - from) {
      return Status::IoError("stored " + std::to_string(st.Changes()) + " of " + std::to_string(to - from) +
                             " trials");
    }
  }
  return txn.Commit();
}

Status ExperimentStore::Rep::FinishSweep(std::int64_t sweep_id, std::int64_t total) {
  Txn txn(db, path, /*durable=*/true);
  RETURN_IF_ERROR(txn.Begin());
  {
    // From here on the trigger on trials keeps the counts.
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO sweep_counts (sweep_id, queued) VALUES (?, ?)"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Bind(total).Run());
  }
  return txn.Commit();
}

Status ExperimentStore::Rep::DropTrials(std::int64_t sweep_id, std::int64_t from, std::int64_t to) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  {
    // Only a sweep still being inserted: never one that is visible.
    ASSIGN_OR_RETURN(Stmt st, Prepare("DELETE FROM trials WHERE sweep_id = ?1 AND idx >= ?2 AND idx < ?3 "
                                      "  AND ?1 NOT IN (SELECT sweep_id FROM sweep_counts)"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Bind(from).Bind(to).Run());
  }
  return txn.Commit();
}

Status ExperimentStore::Rep::DropUnfinishedSweep(std::int64_t sweep_id) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  {
    // Its spec and any trials left go by ON DELETE CASCADE.
    ASSIGN_OR_RETURN(Stmt st, Prepare("DELETE FROM sweeps WHERE id = ?1 "
                                      "  AND ?1 NOT IN (SELECT sweep_id FROM sweep_counts)"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Run());
  }
  return txn.Commit();
}

Result<std::vector<std::int64_t>> ExperimentStore::Rep::UnfinishedSweeps() {
  std::vector<std::int64_t> ids;
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT id FROM sweeps WHERE id NOT IN (SELECT sweep_id FROM sweep_counts) "
                                    "ORDER BY id"));
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    ids.push_back(st.Int(0));
  }
  return ids;
}

Result<std::int64_t> ExperimentStore::Rep::RegisterWorker(const std::string& name, const std::string& host,
                                                          int threads, std::int64_t now_ms) {
  Txn txn(db, path, /*durable=*/true);
  RETURN_IF_ERROR(txn.Begin());
  ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO workers (name, host, threads, registered_ms, last_seen_ms) "
                                    "VALUES (?, ?, ?, ?, ?)"));
  RETURN_IF_ERROR(st.Bind(name).Bind(host).Bind(threads).Bind(now_ms).Bind(now_ms).Run());
  const std::int64_t id = sqlite3_last_insert_rowid(db);
  RETURN_IF_ERROR(txn.Commit());
  return id;
}

Status ExperimentStore::Rep::TouchWorker(std::int64_t worker_id, std::int64_t now_ms) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET last_seen_ms = max(last_seen_ms, ?) WHERE id = ?"));
  RETURN_IF_ERROR(st.Bind(now_ms).Bind(worker_id).Run());
  if (st.Changes() == 0) return NoWorker(worker_id);
  return Status::Ok();
}

Status ExperimentStore::Rep::CheckWorker(std::int64_t worker_id) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT 1 FROM workers WHERE id = ?"));
  ASSIGN_OR_RETURN(bool found, st.Bind(worker_id).Step());
  if (!found) return NoWorker(worker_id);
  return Status::Ok();
}

Result<std::int64_t> ExperimentStore::Rep::ReclaimExpired(std::int64_t now_ms, int max_attempts) {
  std::int64_t changed = 0;
  // Each expired lease's worker joins the trial's expired_workers (once).
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET "
                                      "  expired_workers = COALESCE(expired_workers, ',') || worker_id || ',' "
                                      "WHERE state = 'leased' AND lease_expires_ms < ?1 "
                                      "  AND instr(COALESCE(expired_workers, ','), ',' || worker_id || ',') = 0"));
    RETURN_IF_ERROR(st.Bind(now_ms).Run());
  }
  if (max_attempts > 0) {
    // A trial that lost its lease on max_attempts different workers (a
    // trial that kills whatever runs it: each restart is a new worker)
    // fails for good instead of going round the workers for ever. One
    // worker that vanishes again and again (claims it never got, a flaky
    // host) is not evidence against the trial; 3 × max_attempts expiries
    // in all still end it, so nothing goes round for ever.
    std::vector<std::int64_t> sweeps;
    {
      ASSIGN_OR_RETURN(Stmt st,
                       Prepare("UPDATE trials SET state = 'failed', "
                               "  last_error = 'lease of worker ' || worker_id || ' expired: leases on ' || "
                               "    (length(expired_workers) - length(replace(expired_workers, ',', '')) - 1) || "
                               "    ' different workers (' || replace(trim(expired_workers, ','), ',', ', ') || "
                               "    ') ran out, attempt ' || attempts || ' (the limit: ' || ?2 || "
                               "    ' workers, or ' || (3 * ?2) || ' attempts)', "
                               "  lease_expires_ms = NULL, finished_ms = ?1 "
                               "WHERE state = 'leased' AND lease_expires_ms < ?1 "
                               "  AND ((length(expired_workers) - length(replace(expired_workers, ',', '')) - 1) >= ?2 "
                               "       OR attempts >= 3 * ?2) "
                               "RETURNING sweep_id"));
      st.Bind(now_ms).Bind(max_attempts);
      for (;;) {
        ASSIGN_OR_RETURN(bool row, st.Step());
        if (!row) break;
        sweeps.push_back(st.Int(0));
        ++changed;
      }
    }
    std::sort(sweeps.begin(), sweeps.end());
    sweeps.erase(std::unique(sweeps.begin(), sweeps.end()), sweeps.end());
    for (std::int64_t sweep : sweeps) RETURN_IF_ERROR(FinishIfComplete(sweep, now_ms));
  }
  ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'queued', "
                                    "  last_error = 'lease of worker ' || worker_id || ' expired', "
                                    "  worker_id = NULL, lease_expires_ms = NULL "
                                    "WHERE state = 'leased' AND lease_expires_ms < ?"));
  RETURN_IF_ERROR(st.Bind(now_ms).Run());
  return changed + static_cast<std::int64_t>(st.Changes());
}

Result<WorkerHealth> ExperimentStore::Rep::Health(std::int64_t worker_id) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT errors, recent_errors, last_error, last_error_ms, paused_until_ms "
                                    "FROM workers WHERE id = ?"));
  ASSIGN_OR_RETURN(bool row, st.Bind(worker_id).Step());
  if (!row) return NoWorker(worker_id);
  WorkerHealth h;
  h.errors = st.Int(0);
  h.recent_errors = static_cast<int>(st.Int(1));
  h.last_error = st.Text(2);
  h.last_error_ms = st.IsNull(3) ? 0 : st.Int(3);
  h.paused_until_ms = st.Int(4);
  return h;
}

Result<std::vector<Lease>> ExperimentStore::Rep::Claim(std::int64_t worker_id, int max_trials,
                                                       std::int64_t lease_ms, std::int64_t now_ms,
                                                       int max_attempts, WorkerHealth* paused,
                                                       const std::function<bool()>& gave_up) {
  if (max_trials < 1) return Status::InvalidArgument("max_trials must be >= 1, got " + std::to_string(max_trials));
  if (lease_ms < 1) return Status::InvalidArgument("lease_ms must be >= 1, got " + std::to_string(lease_ms));
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  RETURN_IF_ERROR(TouchWorker(worker_id, now_ms));
  ASSIGN_OR_RETURN(std::int64_t expired, ReclaimExpired(now_ms, max_attempts));

  // A worker that keeps failing gets nothing until its pause ends; the
  // expired leases above are reclaimed all the same, for the others.
  ASSIGN_OR_RETURN(WorkerHealth health, Health(worker_id));
  if (health.paused_until_ms > now_ms) {
    RETURN_IF_ERROR(txn.Commit());
    stats.expired_leases += expired;
    if (paused != nullptr) *paused = std::move(health);
    return std::vector<Lease>();
  }

  std::vector<std::int64_t> sweeps;
  {
    // Joined with sweep_counts: a sweep still being inserted is not offered.
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT s.id FROM sweeps s JOIN sweep_counts c ON c.sweep_id = s.id "
                                      "WHERE s.state IN ('queued', 'running') ORDER BY s.id"));
    for (;;) {
      ASSIGN_OR_RETURN(bool row, st.Step());
      if (!row) break;
      sweeps.push_back(st.Int(0));
    }
  }
  std::vector<Lease> leases;
  std::vector<std::int64_t> started;
  // Two passes: first the trials this worker has not failed, then (only if
  // that left room) those whose own error it reported — so that another
  // worker, if there is one, confirms or refutes the error first, while a
  // lone worker still retries them up to max_attempts.
  for (int pass = 0; pass < 2 && static_cast<int>(leases.size()) < max_trials; ++pass) {
    for (std::int64_t sweep : sweeps) {
      const int want = max_trials - static_cast<int>(leases.size());
      if (want <= 0) break;
      const std::size_t before = leases.size();
      {
        ASSIGN_OR_RETURN(Stmt st, pass == 0 ? Prepare("UPDATE trials SET state = 'leased', worker_id = ?1, "
                                                      "  lease_expires_ms = ?2, attempts = attempts + 1 "
                                                      "WHERE sweep_id = ?3 AND idx IN (SELECT idx FROM trials "
                                                      "  WHERE sweep_id = ?3 AND state = 'queued' "
                                                      "    AND error_worker_id IS NOT ?1 ORDER BY idx LIMIT ?4) "
                                                      "RETURNING idx, attempts")
                                            : Prepare("UPDATE trials SET state = 'leased', worker_id = ?1, "
                                                      "  lease_expires_ms = ?2, attempts = attempts + 1 "
                                                      "WHERE sweep_id = ?3 AND idx IN (SELECT idx FROM trials "
                                                      "  WHERE sweep_id = ?3 AND state = 'queued' "
                                                      "  ORDER BY idx LIMIT ?4) "
                                                      "RETURNING idx, attempts"));
        st.Bind(worker_id).Bind(now_ms + lease_ms).Bind(sweep).Bind(want);
        for (;;) {
          ASSIGN_OR_RETURN(bool row, st.Step());
          if (!row) break;
          leases.push_back(Lease{sweep, st.Int(0), static_cast<int>(st.Int(1))});
        }
      }
      if (leases.size() == before) continue;
      std::sort(leases.begin() + static_cast<std::ptrdiff_t>(before), leases.end(),
                [](const Lease& a, const Lease& b) { return a.index < b.index; });
      started.push_back(sweep);
    }
  }
  for (std::int64_t sweep : started) {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET state = 'running' WHERE id = ? AND state = 'queued'"));
    RETURN_IF_ERROR(st.Bind(sweep).Run());
  }
  // A caller that gave up while this claim waited for the store would never
  // hear of these leases; rolled back, they stay queued for the others.
  if (gave_up && gave_up()) {
    return Status::Cancelled("the caller gave up (deadline passed or cancelled) before the claim committed; "
                             "nothing was leased");
  }
  RETURN_IF_ERROR(txn.Commit());
  stats.expired_leases += expired;
  return leases;
}

Result<std::vector<Lease>> ExperimentStore::Rep::Heartbeat(std::int64_t worker_id, const std::vector<Lease>& held,
                                                           std::int64_t lease_ms, std::int64_t now_ms) {
  if (lease_ms < 1) return Status::InvalidArgument("lease_ms must be >= 1, got " + std::to_string(lease_ms));
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  RETURN_IF_ERROR(TouchWorker(worker_id, now_ms));
  std::vector<Lease> lost;
  for (const Lease& l : held) {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET lease_expires_ms = ? WHERE sweep_id = ? AND idx = ? "
                                      "AND state = 'leased' AND worker_id = ? AND attempts = ?"));
    RETURN_IF_ERROR(st.Bind(now_ms + lease_ms).Bind(l.sweep_id).Bind(l.index).Bind(worker_id).Bind(l.attempt).Run());
    if (st.Changes() == 0) lost.push_back(l);
  }
  RETURN_IF_ERROR(txn.Commit());
  return lost;
}

Result<std::vector<ReportStatus>> ExperimentStore::Rep::Report(std::int64_t worker_id,
                                                               const std::vector<TrialOutcome>& outcomes,
                                                               std::int64_t now_ms, std::int64_t* duplicates) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  RETURN_IF_ERROR(TouchWorker(worker_id, now_ms));
  std::vector<ReportStatus> out;
  out.reserve(outcomes.size());
  std::set<std::int64_t> touched;
  std::int64_t dups = 0;
  for (const TrialOutcome& o : outcomes) {
    {
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'done', worker_id = ?, lease_expires_ms = NULL, "
                                        "  map = ?, n = ?, k = ?, algorithm = ?, comm_range = ?, pm = ?, "
                                        "  source = ?, repeat = ?, seed = ?, idleness = ?, ttf = ?, found = ?, "
                                        "  map_sha256 = ?, csv_line = ?, finished_ms = ? "
                                        "WHERE sweep_id = ? AND idx = ? AND state <> 'done' "
                                        "  AND sweep_id IN (SELECT sweep_id FROM sweep_counts)"));
      const TrialRow& r = o.row;
      st.Bind(worker_id).Bind(r.map).Bind(r.n).Bind(r.k).Bind(r.algorithm).Bind(r.comm_range).Bind(r.pm);
      st.Bind(r.source).Bind(r.repeat).Bind(SeedToDb(r.seed)).Bind(r.idleness).Bind(r.ttf).Bind(r.found);
      if (r.map_sha256.empty()) {
        st.BindNull();
      } else {
        st.Bind(r.map_sha256);
      }
      st.Bind(o.csv_line).Bind(now_ms).Bind(o.sweep_id).Bind(o.index);
      RETURN_IF_ERROR(st.Run());
      if (st.Changes() == 1) {
        out.push_back(ReportStatus::kStored);
        touched.insert(o.sweep_id);
        continue;
      }
    }
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT 1 FROM trials WHERE sweep_id = ? AND idx = ? "
                                      "  AND sweep_id IN (SELECT sweep_id FROM sweep_counts)"));
    ASSIGN_OR_RETURN(bool exists, st.Bind(o.sweep_id).Bind(o.index).Step());
    out.push_back(exists ? ReportStatus::kDuplicate : ReportStatus::kUnknown);
    if (exists) ++dups;
  }
  if (!touched.empty() || dups > 0) {
    // The worker ran trials to the end: whatever failed it before is over.
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET recent_errors = 0, paused_until_ms = 0 "
                                      "WHERE id = ? AND (recent_errors <> 0 OR paused_until_ms <> 0)"));
    RETURN_IF_ERROR(st.Bind(worker_id).Run());
  }
  for (std::int64_t sweep : touched) {
    {
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET state = 'running' WHERE id = ? AND state = 'queued'"));
      RETURN_IF_ERROR(st.Bind(sweep).Run());
    }
    RETURN_IF_ERROR(FinishIfComplete(sweep, now_ms));
  }
  RETURN_IF_ERROR(txn.Commit());
  *duplicates = dups;
  return out;
}

Status ExperimentStore::Rep::Fail(std::int64_t worker_id, std::int64_t sweep_id, std::int64_t index,
                                  const std::string& error, int max_attempts, std::int64_t now_ms) {
  if (max_attempts < 1) {
    return Status::InvalidArgument("max_attempts must be >= 1, got " + std::to_string(max_attempts));
  }
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  RETURN_IF_ERROR(TouchWorker(worker_id, now_ms));
  std::string state;
  std::int64_t holder = 0, attempts = 0, first = 0;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT state, worker_id, attempts, error_worker_id FROM trials "
                                      "WHERE sweep_id = ? AND idx = ?"));
    ASSIGN_OR_RETURN(bool found, st.Bind(sweep_id).Bind(index).Step());
    if (!found) {
      return Status::NotFound("no trial " + std::to_string(index) + " in sweep " + std::to_string(sweep_id));
    }
    state = st.Text(0);
    holder = st.IsNull(1) ? 0 : st.Int(1);
    attempts = st.Int(2);
    first = st.IsNull(3) ? 0 : st.Int(3);
  }
  if (state == "leased" && holder == worker_id) {
    // Two workers agreeing is what makes an error the trial's own: one
    // worker alone might misjudge its own trouble as the trial's.
    const bool confirmed = first != 0 && first != worker_id;
    if (confirmed || attempts >= max_attempts) {
      const std::string why = confirmed ? error + " (failed on workers " + std::to_string(first) + " and " +
                                              std::to_string(worker_id) + ")"
                                        : error;
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'failed', lease_expires_ms = NULL, "
                                        "  last_error = ?, finished_ms = ? WHERE sweep_id = ? AND idx = ?"));
      RETURN_IF_ERROR(st.Bind(why).Bind(now_ms).Bind(sweep_id).Bind(index).Run());
      RETURN_IF_ERROR(FinishIfComplete(sweep_id, now_ms));
    } else {
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'queued', worker_id = NULL, "
                                        "  lease_expires_ms = NULL, last_error = ?, "
                                        "  error_worker_id = coalesce(error_worker_id, ?) "
                                        "WHERE sweep_id = ? AND idx = ?"));
      RETURN_IF_ERROR(st.Bind(error).Bind(worker_id).Bind(sweep_id).Bind(index).Run());
    }
  } else if (state != "done") {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET last_error = ? WHERE sweep_id = ? AND idx = ?"));
    RETURN_IF_ERROR(st.Bind(error).Bind(sweep_id).Bind(index).Run());
  }
  return txn.Commit();
}

Status ExperimentStore::Rep::ReleaseLocked(std::int64_t worker_id, const std::vector<Lease>& leases) {
  for (const Lease& l : leases) {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'queued', worker_id = NULL, "
                                      "  lease_expires_ms = NULL, attempts = attempts - 1 "
                                      "WHERE sweep_id = ? AND idx = ? AND state = 'leased' AND worker_id = ? "
                                      "  AND attempts = ?"));
    RETURN_IF_ERROR(st.Bind(l.sweep_id).Bind(l.index).Bind(worker_id).Bind(l.attempt).Run());
  }
  return Status::Ok();
}

Status ExperimentStore::Rep::Release(std::int64_t worker_id, const std::vector<Lease>& leases) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  RETURN_IF_ERROR(CheckWorker(worker_id));
  RETURN_IF_ERROR(ReleaseLocked(worker_id, leases));
  return txn.Commit();
}

Result<WorkerHealth> ExperimentStore::Rep::ReportWorkerError(std::int64_t worker_id, const std::vector<Lease>& leases,
                                                             const std::string& error,
                                                             const WorkerErrorPolicy& policy, std::int64_t now_ms) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  RETURN_IF_ERROR(TouchWorker(worker_id, now_ms));
  // The trials were not at fault: back to the queue as if never leased.
  RETURN_IF_ERROR(ReleaseLocked(worker_id, leases));
  int recent = 0;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET errors = errors + 1, recent_errors = recent_errors + 1, "
                                      "  last_error = ?, last_error_ms = ? WHERE id = ? RETURNING recent_errors"));
    ASSIGN_OR_RETURN(bool row, st.Bind(error).Bind(now_ms).Bind(worker_id).Step());
    if (!row) return NoWorker(worker_id);
    recent = static_cast<int>(st.Int(0));
    ASSIGN_OR_RETURN(bool more, st.Step());  // runs the statement to its end
    (void)more;
  }
  if (policy.pause_after > 0 && recent >= policy.pause_after) {
    // pause_ms, doubled for every error past pause_after, up to the cap.
    const int doublings = std::min(recent - policy.pause_after, 30);
    const std::int64_t pause = std::min(policy.pause_ms << doublings, policy.max_pause_ms);
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET paused_until_ms = ? WHERE id = ?"));
    RETURN_IF_ERROR(st.Bind(now_ms + pause).Bind(worker_id).Run());
  }
  ASSIGN_OR_RETURN(WorkerHealth health, Health(worker_id));
  RETURN_IF_ERROR(txn.Commit());
  ++stats.worker_errors;
  return health;
}

Result<std::int64_t> ExperimentStore::Rep::Cancel(std::int64_t sweep_id, std::int64_t now_ms) {
  Txn txn(db, path, /*durable=*/true);
  RETURN_IF_ERROR(txn.Begin());
  ASSIGN_OR_RETURN(SweepState state, SweepStateOf(sweep_id));
  if (state == SweepState::kQueued || state == SweepState::kRunning) {
    {
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET state = 'cancelled', finished_ms = ? WHERE id = ?"));
      RETURN_IF_ERROR(st.Bind(now_ms).Bind(sweep_id).Run());
    }
    // An interrupted lease is not a failed attempt.
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'queued', worker_id = NULL, "
                                      "  lease_expires_ms = NULL, attempts = attempts - 1 "
                                      "WHERE sweep_id = ? AND state = 'leased'"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Run());
  }
  std::int64_t done = 0;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT done FROM sweep_counts WHERE sweep_id = ?"));
    ASSIGN_OR_RETURN(bool row, st.Bind(sweep_id).Step());
    if (row) done = st.Int(0);
  }
  RETURN_IF_ERROR(txn.Commit());
  return done;
}

// A queued, running or failed sweep with nothing queued or leased left is
// finished: failed if any trial failed for good, otherwise done.
Status ExperimentStore::Rep::FinishIfComplete(std::int64_t sweep_id, std::int64_t now_ms) {
  ASSIGN_OR_RETURN(SweepState state, SweepStateOf(sweep_id));
  if (state == SweepState::kDone || state == SweepState::kCancelled) return Status::Ok();
  bool open = false, any_failed = false;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT queued + leased, failed FROM sweep_counts WHERE sweep_id = ?"));
    ASSIGN_OR_RETURN(bool row, st.Bind(sweep_id).Step());
    if (!row) return NoSweep(sweep_id);
    open = st.Int(0) != 0;
    any_failed = st.Int(1) != 0;
  }
  if (open) return Status::Ok();
  const SweepState target = any_failed ? SweepState::kFailed : SweepState::kDone;
  if (target == state) return Status::Ok();
  ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET state = ?, finished_ms = ? WHERE id = ?"));
  return st.Bind(std::string(ToString(target))).Bind(now_ms).Bind(sweep_id).Run();
}

// ---- reads -----------------------------------------------------------------

Result<SweepState> ExperimentStore::Rep::SweepStateOf(std::int64_t sweep_id) {
  // A sweep still being inserted (no counts yet) does not exist for anyone.
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT s.state FROM sweeps s JOIN sweep_counts c ON c.sweep_id = s.id "
                                    "WHERE s.id = ?"));
  ASSIGN_OR_RETURN(bool row, st.Bind(sweep_id).Step());
  if (!row) return NoSweep(sweep_id);
  std::optional<SweepState> s = ParseSweepState(st.Text(0));
  if (!s) {
    return Status::IoError(path + ": sweep " + std::to_string(sweep_id) + " has unknown state '" + st.Text(0) + "'");
  }
  return *s;
}

Result<std::vector<SweepInfo>> ExperimentStore::Rep::Sweeps(std::optional<std::int64_t> only, SweepView view) {
  std::vector<SweepInfo> out;
  // The spec (up to 1 MiB) only when asked for: a list or a progress poll
  // never reads it (schema v4 keeps it in its own table for that reason).
  const bool with_spec = only && view == SweepView::kWithSpec;
  ASSIGN_OR_RETURN(Stmt st, with_spec ? Prepare("SELECT " VIGIL_SWEEP_COLUMNS ", p.spec_json FROM sweeps s "
                                                "JOIN sweep_counts c ON c.sweep_id = s.id "
                                                "LEFT JOIN sweep_specs p ON p.sweep_id = s.id WHERE s.id = ?")
                            : only    ? Prepare("SELECT " VIGIL_SWEEP_COLUMNS " FROM sweeps s "
                                                "JOIN sweep_counts c ON c.sweep_id = s.id WHERE s.id = ?")
                                      : Prepare("SELECT " VIGIL_SWEEP_COLUMNS " FROM sweeps s "
                                                "JOIN sweep_counts c ON c.sweep_id = s.id ORDER BY s.id"));
  if (only) st.Bind(*only);
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    SweepInfo s;
    s.id = st.Int(0);
    s.name = st.Text(1);
    std::optional<SweepState> state = ParseSweepState(st.Text(2));
    if (!state) {
      return Status::IoError(path + ": sweep " + std::to_string(s.id) + " has unknown state '" + st.Text(2) + "'");
    }
    s.state = *state;
    s.total = st.Int(3);
    s.created_ms = st.Int(4);
    s.finished_ms = st.IsNull(5) ? 0 : st.Int(5);
    s.record_telemetry = st.Int(6) != 0;
    s.queued = st.Int(7);
    s.leased = st.Int(8);
    s.done = st.Int(9);
    s.failed = st.Int(10);
    if (with_spec) s.spec_json = st.Text(11);
    out.push_back(std::move(s));
  }
  if (only && out.empty()) return NoSweep(*only);
  return out;
}

Result<std::vector<TrialRow>> ExperimentStore::Rep::Results(std::int64_t sweep_id) {
  RETURN_IF_ERROR(SweepStateOf(sweep_id).status());
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT " VIGIL_ROW_COLUMNS " FROM trials "
                                    "WHERE sweep_id = ? AND state = 'done' ORDER BY idx"));
  st.Bind(sweep_id);
  std::vector<TrialRow> rows;
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    rows.push_back(ReadRow(st, 0));
  }
  return rows;
}

Result<std::vector<std::pair<std::int64_t, std::string>>> ExperimentStore::Rep::CsvChunk(std::int64_t sweep_id,
                                                                                          std::int64_t after) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT idx, csv_line FROM trials WHERE sweep_id = ? AND state = 'done' "
                                    "AND idx > ? ORDER BY idx LIMIT ?"));
  static const std::size_t kFields = SplitCsvRecord(TrialCsvHeader()).size();
  st.Bind(sweep_id).Bind(after).Bind(kExportChunk);
  std::vector<std::pair<std::int64_t, std::string>> lines;
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    std::string line = st.Text(1);
    // A result stored before schema version 2 has no map_sha256 field (the
    // last): its line gets an empty one, so that it still fits today's
    // header (the export and the analysis of an upgraded database).
    if (SplitCsvRecord(line).size() + 1 == kFields) {
      while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
      line += ",\n";
    }
    lines.emplace_back(st.Int(0), std::move(line));
  }
  return lines;
}

Result<TrialState> ExperimentStore::Rep::GetTrial(std::int64_t sweep_id, std::int64_t index) {
  RETURN_IF_ERROR(SweepStateOf(sweep_id).status());  // a sweep being inserted has no trials yet
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT state, worker_id, lease_expires_ms, attempts, last_error, finished_ms, "
                                    "csv_line, " VIGIL_ROW_COLUMNS " FROM trials WHERE sweep_id = ? AND idx = ?"));
  ASSIGN_OR_RETURN(bool row, st.Bind(sweep_id).Bind(index).Step());
  if (!row) {
    return Status::NotFound("no trial " + std::to_string(index) + " in sweep " + std::to_string(sweep_id));
  }
  TrialState t;
  std::optional<TrialPhase> phase = ParseTrialPhase(st.Text(0));
  if (!phase) return Status::IoError(path + ": trial has unknown state '" + st.Text(0) + "'");
  t.state = *phase;
  t.worker_id = st.IsNull(1) ? 0 : st.Int(1);
  t.lease_expires_ms = st.IsNull(2) ? 0 : st.Int(2);
  t.attempts = static_cast<int>(st.Int(3));
  t.last_error = st.Text(4);
  t.finished_ms = st.IsNull(5) ? 0 : st.Int(5);
  if (t.state == TrialPhase::kDone) {
    t.csv_line = st.Text(6);
    t.row = ReadRow(st, 7);
  }
  return t;
}

Result<std::vector<TrialSummary>> ExperimentStore::Rep::ListTrials(std::int64_t sweep_id) {
  RETURN_IF_ERROR(SweepStateOf(sweep_id).status());
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT idx, state, worker_id, attempts, idleness, ttf, found FROM trials "
                                    "WHERE sweep_id = ? ORDER BY idx"));
  st.Bind(sweep_id);
  std::vector<TrialSummary> out;
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    TrialSummary t;
    t.index = st.Int(0);
    std::optional<TrialPhase> phase = ParseTrialPhase(st.Text(1));
    if (!phase) return Status::IoError(path + ": trial has unknown state '" + st.Text(1) + "'");
    t.state = *phase;
    t.worker_id = st.IsNull(2) ? 0 : st.Int(2);
    t.attempts = static_cast<int>(st.Int(3));
    t.done = t.state == TrialPhase::kDone;
    if (t.done) {
      t.idleness = st.Real(4);
      t.ttf = st.Real(5);
      t.found = st.Int(6) != 0;
    }
    out.push_back(t);
  }
  return out;
}

Result<std::vector<WorkerRecord>> ExperimentStore::Rep::ListWorkers(int limit) {
  // The count reads the partial index of leased trials only.
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT w.id, w.name, w.host, w.threads, w.registered_ms, w.last_seen_ms, "
                                    "  (SELECT count(*) FROM trials t WHERE t.state = 'leased' "
                                    "     AND t.worker_id = w.id), "
                                    "  w.errors, w.recent_errors, w.last_error, w.last_error_ms, w.paused_until_ms "
                                    "FROM workers w ORDER BY w.last_seen_ms DESC, w.id DESC LIMIT ?"));
  st.Bind(static_cast<std::int64_t>(limit));
  std::vector<WorkerRecord> out;
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    WorkerRecord w;
    w.id = st.Int(0);
    w.name = st.Text(1);
    w.host = st.Text(2);
    w.threads = static_cast<int>(st.Int(3));
    w.registered_ms = st.Int(4);
    w.last_seen_ms = st.Int(5);
    w.leased = st.Int(6);
    w.health.errors = st.Int(7);
    w.health.recent_errors = static_cast<int>(st.Int(8));
    w.health.last_error = st.Text(9);
    w.health.last_error_ms = st.IsNull(10) ? 0 : st.Int(10);
    w.health.paused_until_ms = st.Int(11);
    out.push_back(std::move(w));
  }
  return out;
}

Result<ExperimentStore::Totals> ExperimentStore::Rep::CountTotals(std::int64_t since_ms) {
  Totals t;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT coalesce(sum(queued), 0), coalesce(sum(leased), 0), "
                                      "  coalesce(sum(done), 0), coalesce(sum(failed), 0) FROM sweep_counts"));
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (row) {
      t.queued = st.Int(0);
      t.leased = st.Int(1);
      t.done = st.Int(2);
      t.failed = st.Int(3);
    }
  }
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT count(*), coalesce(sum(recent_errors > 0), 0) FROM workers "
                                    "WHERE last_seen_ms >= ?"));
  ASSIGN_OR_RETURN(bool row, st.Bind(since_ms).Step());
  if (row) {
    t.workers_seen = st.Int(0);
    t.workers_unhealthy = st.Int(1);
  }
  return t;
}

Result<StoreSettings> ExperimentStore::Rep::Settings() {
  StoreSettings s;
  s.path = path;
  if (db == nullptr) return Prepare("").status();
  ASSIGN_OR_RETURN(s.schema_version, SchemaVersion(db));
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("PRAGMA journal_mode"));
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (row) s.journal_mode = st.Text(0);
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("PRAGMA synchronous"));
    ASSIGN_OR_RETURN(bool row, st.Step());
    static const char* const kNames[] = {"off", "normal", "full", "extra"};
    if (row && st.Int(0) >= 0 && st.Int(0) <= 3) s.synchronous = kNames[st.Int(0)];
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("PRAGMA foreign_keys"));
    ASSIGN_OR_RETURN(bool row, st.Step());
    s.foreign_keys = row && st.Int(0) == 1;
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("PRAGMA busy_timeout"));
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (row) s.busy_timeout_ms = static_cast<int>(st.Int(0));
  }
  s.read_only = sqlite3_db_readonly(db, "main") == 1;
  return s;
}

// ---- the public face: lock, run, name the operation in errors ---------------

ExperimentStore::ExperimentStore(std::unique_ptr<Rep> rep) : rep_(std::move(rep)) {}
ExperimentStore::~ExperimentStore() = default;

int ExperimentStore::LatestSchemaVersion() { return SchemaMigrations().back().version; }

namespace {

// Opens `path` and sets the connection up as docs/STORAGE.md says; `flags`
// are sqlite3_open_v2's. Null with an error that does not name the call.
Result<sqlite3*> OpenConnection(const std::string& path, int flags) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  struct Closer {
    sqlite3*& db;
    bool keep = false;
    ~Closer() {
      if (!keep && db != nullptr) sqlite3_close(db);
    }
  } closer{db};
  if (rc != SQLITE_OK) return SqliteStatus(db, rc, path);
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  auto exec = [&](const char* sql, std::string* first = nullptr) -> Status {
    sqlite3_stmt* st = nullptr;
    int r = sqlite3_prepare_v2(db, sql, -1, &st, nullptr);
    if (r == SQLITE_OK) {
      r = sqlite3_step(st);
      if (r == SQLITE_ROW) {
        if (first != nullptr) {
          const unsigned char* t = sqlite3_column_text(st, 0);
          *first = t != nullptr ? reinterpret_cast<const char*>(t) : "";
        }
        r = SQLITE_DONE;
      }
    }
    Status s = r == SQLITE_DONE || r == SQLITE_OK ? Status::Ok() : SqliteStatus(db, r, path);
    sqlite3_finalize(st);
    return s;
  };
  std::string mode;
  RETURN_IF_ERROR(exec("PRAGMA journal_mode = WAL", &mode));
  if (mode != "wal") {
    return Status::IoError("cannot switch the database to WAL (journal mode is '" + mode +
                           "'); is it on a file system without shared memory, such as a network share?");
  }
  // temp_store = MEMORY keeps statement journals in small in-memory chunks;
  // by default each multi-index UPDATE allocated and freed a 64 KiB buffer,
  // and that heap churn (brk/trim) cost two thirds of the queue's speed.
  for (const char* pragma : {"PRAGMA synchronous = NORMAL", "PRAGMA foreign_keys = ON",
                             "PRAGMA journal_size_limit = 67108864", "PRAGMA temp_store = MEMORY"}) {
    RETURN_IF_ERROR(exec(pragma));
  }
  closer.keep = true;
  return db;
}

bool ReadOnlyErrno(int e) { return e == EROFS || e == EACCES || e == EPERM; }

}  // namespace

Status ExperimentStore::Rep::Writable() {
  // faccessat with AT_EACCESS asks about this process's effective ids, as
  // SQLite's own open would: root may write a folder without write bits,
  // nobody writes a read-only file system.
  for (const std::string& p : {Folder(), path}) {
    if (faccessat(AT_FDCWD, p.c_str(), W_OK, AT_EACCESS) != 0 && ReadOnlyErrno(errno)) {
      return Status::IoError(p + ": " + std::strerror(errno) + " (" + path +
                             ": the file or its folder is read-only; nothing was written, retry when it is writable)");
    }
  }
  if (db != nullptr && sqlite3_db_readonly(db, "main") != 1) return Status::Ok();
  // Opened read-only (the file or folder was read-only at Open), and
  // writable now: open it again. The old connection goes first, with its
  // statements: SQLite shares a file's -shm mapping between the connections
  // of a process, and the old one mapped it read-only.
  for (auto& [sql, st] : cache) sqlite3_finalize(st);
  cache.clear();
  if (db != nullptr) sqlite3_close(db);
  db = nullptr;
  Result<sqlite3*> fresh = OpenConnection(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  if (!fresh.ok()) return fresh.status();  // reads fail too now; the next write tries again
  db = fresh.value();
  if (sqlite3_db_readonly(db, "main") != 0) {
    return Status::IoError("attempt to write a readonly database (" + path +
                           ": the file or its folder is read-only)");
  }
  Result<int> version = ApplyMigrations(db, SchemaMigrations(), path, WallClockMs());
  if (!version.ok()) return version.status();
  return Status::Ok();
}

Status ExperimentStore::Rep::RoomForSweep(std::int64_t trials) {
  struct statvfs fs {};
  if (statvfs(Folder().c_str(), &fs) != 0) return Status::Ok();  // SQLite will tell
  const std::uint64_t free = static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize;
  const std::uint64_t need = kSweepReserveBytes + static_cast<std::uint64_t>(trials) * kSweepBytesPerTrial;
  if (free >= need) return Status::Ok();
  return Status::IoError("database or disk is full (" + path + ": the disk is full: " +
                         std::to_string(free >> 10) + " KiB free, a sweep of " + std::to_string(trials) +
                         " trials needs " + std::to_string(need >> 10) +
                         " KiB; nothing was written, retry when there is space)");
}

Result<std::unique_ptr<ExperimentStore>> ExperimentStore::Open(const std::string& path) {
  auto fail = [&](const Status& s) { return s.WithPrefix("open " + path + ": "); };
  namespace fs = std::filesystem;
  const fs::path parent = fs::path(path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) return fail(Status::IoError("cannot create the folder " + parent.string() + ": " + ec.message()));
  }
  auto rep = std::make_unique<Rep>();
  rep->path = path;
  // A file that is not writable is opened read-only: reads work, writes
  // are refused until it is writable again (Rep::Writable reopens it).
  Result<sqlite3*> db = OpenConnection(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
  if (!db.ok()) return fail(db.status());
  rep->db = db.value();
  Result<int> version = ApplyMigrations(rep->db, SchemaMigrations(), path, WallClockMs());
  if (!version.ok()) return fail(version.status());
  Result<StoreSettings> settings = rep->Settings();
  if (!settings.ok()) return fail(settings.status());
  if (!settings->foreign_keys) {
    return fail(Status::IoError("this SQLite library does not enforce foreign keys"));
  }
  // A CreateSweep that a crash interrupted never answered its caller: what
  // it had inserted goes (a read-only file keeps it, hidden, until the next
  // writable Open).
  if (!settings->read_only) {
    Result<std::vector<std::int64_t>> unfinished = rep->UnfinishedSweeps();
    if (!unfinished.ok()) return fail(unfinished.status());
    for (std::int64_t id : unfinished.value()) {
      if (Status d = rep->DropUnfinishedSweep(id); !d.ok()) {
        return fail(d.WithPrefix("removing a sweep a crash left half-stored: "));
      }
    }
  }
  return std::unique_ptr<ExperimentStore>(new ExperimentStore(std::move(rep)));
}

Result<std::int64_t> ExperimentStore::CreateSweep(const std::string& name, const std::string& spec_json,
                                                  std::int64_t total_trials, bool record_telemetry,
                                                  std::int64_t now_ms, const std::function<bool()>& gave_up) {
  std::int64_t id = 0;
  {
    std::lock_guard<std::mutex> lock(rep_->mu);
    if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("create sweep: ");
    Result<std::int64_t> r = rep_->BeginSweep(name, spec_json, total_trials, record_telemetry, now_ms);
    if (!r.ok()) return r.status().WithPrefix("create sweep: ");
    id = r.value();
  }
  // The trials in chunks, the store unlocked between them: every other call
  // gets its turn while a big sweep is stored.
  Status s;
  std::int64_t inserted = 0;
  while (s.ok() && inserted < total_trials) {
    if (gave_up && gave_up()) {
      s = Status::Cancelled("the caller gave up (deadline passed or cancelled) after " + std::to_string(inserted) +
                            " of " + std::to_string(total_trials) + " trials; nothing was kept");
      break;
    }
    const std::int64_t to = std::min(total_trials, inserted + kCreateChunk);
    std::lock_guard<std::mutex> lock(rep_->mu);
    s = rep_->Writable();
    if (s.ok()) s = rep_->InsertTrials(id, inserted, to);
    if (s.ok()) inserted = to;
  }
  if (s.ok()) {
    std::lock_guard<std::mutex> lock(rep_->mu);
    s = rep_->Writable();
    if (s.ok()) s = rep_->FinishSweep(id, total_trials);
    if (s.ok()) return id;
  }
  // Nothing half-stored: the trials inserted so far go, a chunk at a time as
  // they came, then the sweep. Should that fail too (the disk went away),
  // the next Open removes what is left; until then nothing can see it.
  for (std::int64_t to = inserted; to > 0; to -= kCreateChunk) {
    std::lock_guard<std::mutex> lock(rep_->mu);
    if (!rep_->DropTrials(id, std::max<std::int64_t>(0, to - kCreateChunk), to).ok()) break;
  }
  {
    std::lock_guard<std::mutex> lock(rep_->mu);
    (void)rep_->DropUnfinishedSweep(id);
  }
  return s.WithPrefix("create sweep: ");
}

Result<std::int64_t> ExperimentStore::RegisterWorker(const std::string& name, const std::string& host, int threads,
                                                     std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("register worker: ");
  Result<std::int64_t> r = rep_->RegisterWorker(name, host, threads, now_ms);
  if (!r.ok()) return r.status().WithPrefix("register worker: ");
  return r;
}

Status ExperimentStore::TouchWorker(std::int64_t worker_id, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("touch worker: ");
  return rep_->TouchWorker(worker_id, now_ms).WithPrefix("touch worker: ");
}

Result<std::vector<Lease>> ExperimentStore::Claim(std::int64_t worker_id, int max_trials, std::int64_t lease_ms,
                                                  std::int64_t now_ms, int max_attempts, WorkerHealth* paused,
                                                  const std::function<bool()>& gave_up) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("claim: ");
  Result<std::vector<Lease>> r = rep_->Claim(worker_id, max_trials, lease_ms, now_ms, max_attempts, paused, gave_up);
  if (!r.ok()) return r.status().WithPrefix("claim: ");
  return r;
}

Result<std::vector<Lease>> ExperimentStore::Heartbeat(std::int64_t worker_id, const std::vector<Lease>& held,
                                                      std::int64_t lease_ms, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("heartbeat: ");
  Result<std::vector<Lease>> r = rep_->Heartbeat(worker_id, held, lease_ms, now_ms);
  if (!r.ok()) return r.status().WithPrefix("heartbeat: ");
  return r;
}

Result<std::vector<ReportStatus>> ExperimentStore::Report(std::int64_t worker_id,
                                                          const std::vector<TrialOutcome>& outcomes,
                                                          std::int64_t now_ms) {
  if (outcomes.empty()) return std::vector<ReportStatus>();
  std::lock_guard<std::mutex> lock(rep_->mu);
  std::int64_t duplicates = 0;
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("report: ");
  Result<std::vector<ReportStatus>> r = rep_->Report(worker_id, outcomes, now_ms, &duplicates);
  if (!r.ok()) return r.status().WithPrefix("report: ");
  rep_->stats.duplicate_reports += duplicates;
  return r;
}

Status ExperimentStore::Fail(std::int64_t worker_id, std::int64_t sweep_id, std::int64_t index,
                             const std::string& error, int max_attempts, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("fail: ");
  return rep_->Fail(worker_id, sweep_id, index, error, max_attempts, now_ms).WithPrefix("fail: ");
}

Status ExperimentStore::Release(std::int64_t worker_id, const std::vector<Lease>& leases) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("release: ");
  return rep_->Release(worker_id, leases).WithPrefix("release: ");
}

Result<WorkerHealth> ExperimentStore::ReportWorkerError(std::int64_t worker_id, const std::vector<Lease>& leases,
                                                        const std::string& error, const WorkerErrorPolicy& policy,
                                                        std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("worker error: ");
  Result<WorkerHealth> r = rep_->ReportWorkerError(worker_id, leases, error, policy, now_ms);
  if (!r.ok()) return r.status().WithPrefix("worker error: ");
  return r;
}

Result<std::int64_t> ExperimentStore::Cancel(std::int64_t sweep_id, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return w.WithPrefix("cancel: ");
  Result<std::int64_t> r = rep_->Cancel(sweep_id, now_ms);
  if (!r.ok()) return r.status().WithPrefix("cancel: ");
  return r;
}

Result<SweepInfo> ExperimentStore::GetSweep(std::int64_t sweep_id, SweepView view) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<SweepInfo>> r = rep_->Sweeps(sweep_id, view);
  if (!r.ok()) return r.status().WithPrefix("get sweep: ");
  return std::move(r.value().front());
}

Result<SweepState> ExperimentStore::StateOf(std::int64_t sweep_id) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  return rep_->SweepStateOf(sweep_id);
}

Result<std::vector<SweepInfo>> ExperimentStore::ListSweeps() {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<SweepInfo>> r = rep_->Sweeps(std::nullopt, SweepView::kBasic);
  if (!r.ok()) return r.status().WithPrefix("list sweeps: ");
  return r;
}

Result<std::vector<TrialRow>> ExperimentStore::Results(std::int64_t sweep_id) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<TrialRow>> r = rep_->Results(sweep_id);
  if (!r.ok()) return r.status().WithPrefix("results: ");
  return r;
}

Status ExperimentStore::ForEachCsvLine(std::int64_t sweep_id,
                                       const std::function<bool(const std::string& line)>& line) {
  {
    std::lock_guard<std::mutex> lock(rep_->mu);
    Status s = rep_->SweepStateOf(sweep_id).status();
    if (!s.ok()) return s.WithPrefix("export: ");
  }
  std::int64_t after = -1;
  for (;;) {
    std::vector<std::pair<std::int64_t, std::string>> chunk;
    {
      std::lock_guard<std::mutex> lock(rep_->mu);
      Result<std::vector<std::pair<std::int64_t, std::string>>> r = rep_->CsvChunk(sweep_id, after);
      if (!r.ok()) return r.status().WithPrefix("export: ");
      chunk = std::move(r.value());
    }
    for (const auto& [idx, text] : chunk) {
      if (!line(text)) return Status::Ok();
    }
    if (chunk.size() < static_cast<std::size_t>(kExportChunk)) return Status::Ok();
    after = chunk.back().first;
  }
}

Result<TrialState> ExperimentStore::GetTrial(std::int64_t sweep_id, std::int64_t index) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<TrialState> r = rep_->GetTrial(sweep_id, index);
  if (!r.ok()) return r.status().WithPrefix("get trial: ");
  return r;
}

Result<std::vector<TrialSummary>> ExperimentStore::ListTrials(std::int64_t sweep_id) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<TrialSummary>> r = rep_->ListTrials(sweep_id);
  if (!r.ok()) return r.status().WithPrefix("list trials: ");
  return r;
}

Result<std::vector<WorkerRecord>> ExperimentStore::ListWorkers(int limit) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<WorkerRecord>> r = rep_->ListWorkers(limit);
  if (!r.ok()) return r.status().WithPrefix("list workers: ");
  return r;
}

Result<ExperimentStore::Totals> ExperimentStore::CountTotals(std::int64_t since_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<Totals> r = rep_->CountTotals(since_ms);
  if (!r.ok()) return r.status().WithPrefix("totals: ");
  return r;
}

StoreStats ExperimentStore::Stats() {
  std::lock_guard<std::mutex> lock(rep_->mu);
  return rep_->stats;
}

Result<StoreSettings> ExperimentStore::Settings() {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<StoreSettings> r = rep_->Settings();
  if (!r.ok()) return r.status().WithPrefix("settings: ");
  return r;
}

}  // namespace vigil
