// The inside of ExperimentStore, shared by its source files (experiment_
// store.cc, lease_queue.cc, store_reads.cc) and nothing else: the one
// connection and its mutex (Rep), cached prepared statements (Stmt) and
// write transactions (Txn). Every Rep operation is called with Rep::mu held
// and returns its errors without the operation's name, which the public
// method adds.
#pragma once

#include <sqlite3.h>

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <algorithm>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "db/experiment_store.h"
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
// A RangeLease's columns of lease_ranges, in its fields' order.
#define VIGIL_RANGE_COLUMNS "id, sweep_id, first_idx, end_idx, worker_id, expires_ms"

namespace vigil {
namespace store_internal {

constexpr int kBusyTimeoutMs = 5000;
constexpr int kExportChunk = 1024;
constexpr std::size_t kExportChunkBytes = 1 << 20;
// CreateSweep needs this much free space on the database's disk, plus
// kSweepBytesPerTrial for each trial (the row and index entries its result
// will take, once in the WAL and once in the database; the trials have no
// rows before). The reserve is one WAL's worth (SQLite checkpoints at 1,000
// pages, 4 MiB): a disk with less is full for practical purposes, and the
// results of the sweeps already running need it.
constexpr std::uint64_t kSweepReserveBytes = 4u << 20;
constexpr std::uint64_t kSweepBytesPerTrial = 128;

inline std::int64_t WallClockMs() {
  using namespace std::chrono;
  return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

inline std::optional<SweepState> ParseSweepState(const std::string& s) {
  for (SweepState v : {SweepState::kQueued, SweepState::kRunning, SweepState::kDone, SweepState::kCancelled,
                       SweepState::kFailed}) {
    if (s == ToString(v)) return v;
  }
  return std::nullopt;
}

inline std::optional<TrialPhase> ParseTrialPhase(const std::string& s) {
  for (TrialPhase v : {TrialPhase::kQueued, TrialPhase::kLeased, TrialPhase::kDone, TrialPhase::kFailed}) {
    if (s == ToString(v)) return v;
  }
  return std::nullopt;
}

// The lowest and highest trial index a call touched in each sweep: where
// to look for ranges it spent (Rep::DropSpentRanges).
class IndexSpans {
 public:
  void Add(std::int64_t sweep_id, std::int64_t index) {
    auto [it, fresh] = spans_.try_emplace(sweep_id, index, index);
    it->second.first = std::min(it->second.first, index);
    it->second.second = std::max(it->second.second, index);
  }
  const std::map<std::int64_t, std::pair<std::int64_t, std::int64_t>>& spans() const { return spans_; }

 private:
  std::map<std::int64_t, std::pair<std::int64_t, std::int64_t>> spans_;
};

// Seeds are uint64; SQLite integers are int64. Same bits both ways.
inline std::int64_t SeedToDb(std::uint64_t s) { return static_cast<std::int64_t>(s); }
inline std::uint64_t SeedFromDb(std::int64_t s) { return static_cast<std::uint64_t>(s); }

}  // namespace store_internal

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
  // Without a copy: `v` must outlive the statement's use (until this Stmt
  // is destroyed); never a temporary.
  Stmt& BindStatic(const std::string& v) {
    return Check(sqlite3_bind_text(st_, ++next_, v.data(), static_cast<int>(v.size()), SQLITE_STATIC));
  }
  Stmt& BindStatic(std::string&&) = delete;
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
  WriteHealth writes;
  std::function<void(const WriteHealth&)> on_writes_change;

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
  // Notes the outcome of a write call in `writes` (an I/O error fails
  // writes; success mends them once the disk has the reserve free) and
  // returns `s`.
  Status Wrote(const Status& s);

  // Operations, called with mu held; errors without the operation's name.
  // CreateSweep: the sweep, its spec and its counts (which make it
  // visible), in one durable transaction; its trials need no rows.
  Result<std::int64_t> InsertSweep(const std::string& name, const std::string& spec_json, std::int64_t total,
                                   bool record_telemetry, std::int64_t now_ms);
  Status DropUnfinishedSweep(std::int64_t sweep_id);
  // Sweeps a crash left half-inserted (no sweep_counts row): their ids.
  Result<std::vector<std::int64_t>> UnfinishedSweeps();
  Result<std::int64_t> RegisterWorker(const std::string& name, const std::string& host, int threads,
                                      std::int64_t now_ms, const WorkerRoster& roster);
  Status Leave(std::int64_t worker_id, std::int64_t now_ms);
  Status ForgetUnleasedWorkers(std::int64_t silent_before, std::int64_t only);
  Status TouchWorker(std::int64_t worker_id, std::int64_t now_ms);
  Status CheckWorker(std::int64_t worker_id);
  Result<std::int64_t> ReclaimExpired(std::int64_t now_ms, int max_attempts);
  // Range leases (lease_queue.cc explains them). The range covering trial
  // `index`, if any.
  struct RangeLease {
    static constexpr int kAttempt = 1;  // a range is always its trials' first lease
    std::int64_t id = 0, sweep_id = 0, first = 0, end = 0, worker_id = 0, expires_ms = 0;
  };
  Result<std::optional<RangeLease>> CoveringRange(std::int64_t sweep_id, std::int64_t index);
  Result<std::vector<RangeLease>> RangesOf(std::int64_t sweep_id);  // by first index
  // The rows of a statement that selects VIGIL_RANGE_COLUMNS.
  static Result<std::vector<RangeLease>> ReadRanges(Stmt& st);
  // Every trial of the range without a row gets one, leased as the range
  // says (so the row statements take it from there); the range goes.
  Status MaterializeRange(const RangeLease& r);
  // The trial's row, made from its range if it has none: false when it has
  // neither (queued, never leased; or no such trial).
  Result<bool> MaterializeTrial(std::int64_t sweep_id, std::int64_t index);
  // Deletes the ranges of the sweep that overlap first..last and whose
  // trials all have rows now: they lease nothing any more.
  Status DropSpentRanges(std::int64_t sweep_id, std::int64_t first, std::int64_t last);
  // A sweep's trial count and next_idx (NotFound: no such sweep).
  struct Extent {
    std::int64_t total = 0, next = 0;
  };
  Result<Extent> ExtentOf(std::int64_t sweep_id);
  // Leases up to `want` never-leased trials of the sweep as one range.
  Status ClaimRange(std::int64_t sweep_id, std::int64_t worker_id, int want, std::int64_t expires_ms,
                    std::vector<Lease>& leases);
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
  Result<std::vector<TrialSummary>> ListTrials(std::int64_t sweep_id, std::int64_t first, std::int64_t end);
  Result<std::vector<WorkerRecord>> ListWorkers(int limit, std::int64_t heard_since_ms);
  Result<StoreSettings> Settings();
  Result<Totals> CountTotals(std::int64_t since_ms);
  Result<QueueShare> ShareOf(std::int64_t worker_id);
};

namespace store_internal {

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

inline Status NoSweep(std::int64_t id) { return Status::NotFound("no sweep " + std::to_string(id)); }
inline Status NoWorker(std::int64_t id) {
  return Status::NotFound("no worker " + std::to_string(id) + " (workers register first)");
}

inline TrialRow ReadRow(const Stmt& st, int c) {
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
  // NULL: static, no parameters, no change (and every result stored
  // before version 7).
  if (!st.IsNull(c + 13)) r.roles = st.Text(c + 13);
  r.role_config = st.Text(c + 14);
  r.role_switches = st.IsNull(c + 15) ? 0 : static_cast<int>(st.Int(c + 15));
  return r;
}

#define VIGIL_ROW_COLUMNS \
  "map, n, k, algorithm, comm_range, pm, source, repeat, seed, idleness, ttf, found, map_sha256, " \
  "roles, role_config, role_switches"
#define VIGIL_SWEEP_COLUMNS                                                                        \
  "s.id, s.name, s.state, s.total, s.created_ms, s.finished_ms, s.record_telemetry, " \
  "c.queued, c.leased, c.done, c.failed"

}  // namespace store_internal
}  // namespace vigil
