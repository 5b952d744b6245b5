// ExperimentStore design. The store is four files: store_rep.h (the
// connection, its statements and transactions, shared by the others),
// lease_queue.cc (every write: sweeps, leases, results, failures),
// store_reads.cc (every read) and this one (opening the file, recovering
// from a read-only or full disk, and the public face that locks, runs and
// names the operation in errors).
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
#include "db/experiment_store.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>

#include "db/store_rep.h"

namespace vigil {

using namespace store_internal;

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

Status ExperimentStore::Rep::Wrote(const Status& s) {
  if (s.code() == Status::Code::kIoError) {
    if (writes.failing) {
      ++writes.failed;
    } else {
      writes = {true, s.message(), WallClockMs(), 1};
      if (on_writes_change) on_writes_change(writes);
    }
  } else if (s.ok() && writes.failing && RoomForSweep(0).ok()) {
    // The observer hears of the episode that ended.
    WriteHealth ended = writes;
    ended.failing = false;
    writes = WriteHealth();
    if (on_writes_change) on_writes_change(ended);
  }
  return s;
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
  if (gave_up && gave_up()) {
    return Status::Cancelled("create sweep: the caller gave up (deadline passed or cancelled); nothing was stored");
  }
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("create sweep: "));
  // A sweep too big for the room there is refuses the caller's input; a
  // disk without even the reserve fails every write.
  if (Status room = rep_->RoomForSweep(total_trials); !room.ok()) {
    room = room.WithPrefix("create sweep: ");
    return rep_->RoomForSweep(0).ok() ? room : rep_->Wrote(room);
  }
  Result<std::int64_t> r = rep_->InsertSweep(name, spec_json, total_trials, record_telemetry, now_ms);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("create sweep: "));
  rep_->Wrote(Status::Ok());
  return r;
}

Result<std::int64_t> ExperimentStore::RegisterWorker(const std::string& name, const std::string& host, int threads,
                                                     std::int64_t now_ms, const WorkerRoster& roster) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("register worker: "));
  Result<std::int64_t> r = rep_->RegisterWorker(name, host, threads, now_ms, roster);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("register worker: "));
  rep_->Wrote(Status::Ok());
  return r;
}

Status ExperimentStore::Leave(std::int64_t worker_id, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("leave: "));
  return rep_->Wrote(rep_->Leave(worker_id, now_ms).WithPrefix("leave: "));
}

Status ExperimentStore::TouchWorker(std::int64_t worker_id, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("touch worker: "));
  return rep_->Wrote(rep_->TouchWorker(worker_id, now_ms).WithPrefix("touch worker: "));
}

Result<std::vector<Lease>> ExperimentStore::Claim(std::int64_t worker_id, int max_trials, std::int64_t lease_ms,
                                                  std::int64_t now_ms, int max_attempts, WorkerHealth* paused,
                                                  const std::function<bool()>& gave_up) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("claim: "));
  Result<std::vector<Lease>> r = rep_->Claim(worker_id, max_trials, lease_ms, now_ms, max_attempts, paused, gave_up);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("claim: "));
  rep_->Wrote(Status::Ok());
  return r;
}

Result<std::vector<Lease>> ExperimentStore::Heartbeat(std::int64_t worker_id, const std::vector<Lease>& held,
                                                      std::int64_t lease_ms, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("heartbeat: "));
  Result<std::vector<Lease>> r = rep_->Heartbeat(worker_id, held, lease_ms, now_ms);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("heartbeat: "));
  rep_->Wrote(Status::Ok());
  return r;
}

Result<std::vector<ReportStatus>> ExperimentStore::Report(std::int64_t worker_id,
                                                          const std::vector<TrialOutcome>& outcomes,
                                                          std::int64_t now_ms) {
  if (outcomes.empty()) return std::vector<ReportStatus>();
  std::lock_guard<std::mutex> lock(rep_->mu);
  std::int64_t duplicates = 0;
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("report: "));
  Result<std::vector<ReportStatus>> r = rep_->Report(worker_id, outcomes, now_ms, &duplicates);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("report: "));
  rep_->Wrote(Status::Ok());
  rep_->stats.duplicate_reports += duplicates;
  return r;
}

Status ExperimentStore::Fail(std::int64_t worker_id, std::int64_t sweep_id, std::int64_t index,
                             const std::string& error, int max_attempts, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("fail: "));
  return rep_->Wrote(rep_->Fail(worker_id, sweep_id, index, error, max_attempts, now_ms).WithPrefix("fail: "));
}

Status ExperimentStore::Release(std::int64_t worker_id, const std::vector<Lease>& leases) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("release: "));
  return rep_->Wrote(rep_->Release(worker_id, leases).WithPrefix("release: "));
}

Result<WorkerHealth> ExperimentStore::ReportWorkerError(std::int64_t worker_id, const std::vector<Lease>& leases,
                                                        const std::string& error, const WorkerErrorPolicy& policy,
                                                        std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("worker error: "));
  Result<WorkerHealth> r = rep_->ReportWorkerError(worker_id, leases, error, policy, now_ms);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("worker error: "));
  rep_->Wrote(Status::Ok());
  return r;
}

Result<std::int64_t> ExperimentStore::Cancel(std::int64_t sweep_id, std::int64_t now_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (Status w = rep_->Writable(); !w.ok()) return rep_->Wrote(w.WithPrefix("cancel: "));
  Result<std::int64_t> r = rep_->Cancel(sweep_id, now_ms);
  if (!r.ok()) return rep_->Wrote(r.status().WithPrefix("cancel: "));
  rep_->Wrote(Status::Ok());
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
    if (chunk.empty()) return Status::Ok();  // a chunk ends early at kExportChunkBytes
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
  return ListTrials(sweep_id, 0, std::numeric_limits<std::int64_t>::max());
}

Result<std::vector<TrialSummary>> ExperimentStore::ListTrials(std::int64_t sweep_id, std::int64_t first,
                                                              std::int64_t end) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<TrialSummary>> r = rep_->ListTrials(sweep_id, first, end);
  if (!r.ok()) return r.status().WithPrefix("list trials: ");
  return r;
}

Result<std::int64_t> ExperimentStore::NeverLeasedFrom(std::int64_t sweep_id) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<Rep::Extent> r = rep_->ExtentOf(sweep_id);
  if (!r.ok()) return r.status().WithPrefix("list trials: ");
  return r->next;
}

Result<std::vector<WorkerRecord>> ExperimentStore::ListWorkers(int limit, std::int64_t heard_since_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<std::vector<WorkerRecord>> r = rep_->ListWorkers(limit, heard_since_ms);
  if (!r.ok()) return r.status().WithPrefix("list workers: ");
  return r;
}

Result<ExperimentStore::Totals> ExperimentStore::CountTotals(std::int64_t since_ms) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<Totals> r = rep_->CountTotals(since_ms);
  if (!r.ok()) return r.status().WithPrefix("totals: ");
  return r;
}

Result<ExperimentStore::QueueShare> ExperimentStore::ShareOf(std::int64_t worker_id) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  Result<QueueShare> r = rep_->ShareOf(worker_id);
  if (!r.ok()) return r.status().WithPrefix("queue share: ");
  return r;
}

WriteHealth ExperimentStore::Writes() {
  std::lock_guard<std::mutex> lock(rep_->mu);
  return rep_->writes;
}

void ExperimentStore::OnWritesChange(std::function<void(const WriteHealth&)> observer) {
  std::lock_guard<std::mutex> lock(rep_->mu);
  rep_->on_writes_change = std::move(observer);
}

void ExperimentStore::ProbeWrites() {
  std::lock_guard<std::mutex> lock(rep_->mu);
  if (!rep_->writes.failing) return;
  if (!rep_->Writable().ok() || rep_->db == nullptr) return;
  // One page rewritten as it is: a real write to the WAL, no change of
  // content. Its failure is not counted (no client's write failed).
  Txn txn(rep_->db, rep_->path, /*durable=*/false);
  Status s = txn.Begin();
  if (s.ok()) {
    s = rep_->Exec("UPDATE schema_version SET applied_ms = applied_ms "
                   "WHERE version = (SELECT MAX(version) FROM schema_version)");
  }
  if (s.ok()) s = txn.Commit();
  if (s.ok()) rep_->Wrote(s);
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
