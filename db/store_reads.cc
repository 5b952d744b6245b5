// The store's reads: sweeps with their counts, a sweep's results and CSV
// lines in index order, one trial, every trial's summary, the workers and
// the totals for /metrics. Reads need no transaction: each is one statement,
// or a few under the store's mutex, which no write interleaves with.
#include <algorithm>
#include <string>
#include <vector>

#include "db/store_rep.h"

namespace vigil {

using namespace store_internal;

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
  static const std::vector<std::string> kNames = SplitCsvRecord(TrialCsvHeader());
  static const std::size_t kFields = kNames.size();
  // The fields of the older layouts end before map_sha256 (schema version
  // 1), with it (before the patrol metrics) or with the patrol metrics
  // (before the role columns).
  static const std::size_t kSha =
      static_cast<std::size_t>(std::find(kNames.begin(), kNames.end(), "map_sha256") - kNames.begin());
  static const std::size_t kRoles =
      static_cast<std::size_t>(std::find(kNames.begin(), kNames.end(), "roles") - kNames.begin());
  st.Bind(sweep_id).Bind(after).Bind(kExportChunk);
  std::vector<std::pair<std::int64_t, std::string>> lines;
  std::size_t bytes = 0;
  // Bytes bound the chunk as well as lines: a line can be megabytes (a
  // result stored before its node count was checked).
  while (bytes < kExportChunkBytes) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    std::string line = st.Text(1);
    // A result stored before a column was added lacks the trailing fields
    // (map_sha256 before schema version 2, the patrol metrics before they
    // were columns, the role columns before those): its line gets empty
    // ones, so that it still fits today's header (the export and the
    // analysis of an upgraded database).
    if (const std::size_t have = SplitCsvRecord(line).size(); have == kSha || have == kSha + 1 || have == kRoles) {
      while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.pop_back();
      line.append(kFields - have, ',');
      line += '\n';
    }
    bytes += line.size();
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
    // No row: leased under a range, or never leased (lease_queue.cc).
    Result<Extent> extent = ExtentOf(sweep_id);
    if (!extent.ok() || index < 0 || index >= extent->total) {
      return Status::NotFound("no trial " + std::to_string(index) + " in sweep " + std::to_string(sweep_id));
    }
    TrialState t;
    if (index < extent->next) {
      ASSIGN_OR_RETURN(std::optional<RangeLease> r, CoveringRange(sweep_id, index));
      if (!r) return Status::IoError(path + ": trial " + std::to_string(index) + " has neither a row nor a range");
      t.state = TrialPhase::kLeased;
      t.worker_id = r->worker_id;
      t.lease_expires_ms = r->expires_ms;
      t.attempts = RangeLease::kAttempt;
    }
    return t;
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

Result<std::vector<TrialSummary>> ExperimentStore::Rep::ListTrials(std::int64_t sweep_id, std::int64_t first,
                                                                   std::int64_t end) {
  RETURN_IF_ERROR(SweepStateOf(sweep_id).status());
  ASSIGN_OR_RETURN(Extent extent, ExtentOf(sweep_id));
  const std::int64_t total = std::min(extent.total, end), next = extent.next;
  first = std::clamp<std::int64_t>(first, 0, std::max<std::int64_t>(total, 0));
  // The trials without rows, in index order: those of ranges, then the
  // never-leased ones from next_idx on.
  ASSIGN_OR_RETURN(std::vector<RangeLease> ranges, RangesOf(sweep_id));
  std::vector<TrialSummary> out;
  out.reserve(static_cast<std::size_t>(total - first));
  std::size_t range = 0;
  std::int64_t filled = first;  // trials first..filled-1 are in `out`
  auto fill_to = [&](std::int64_t end) {
    for (; filled < end; ++filled) {
      while (range < ranges.size() && ranges[range].end <= filled) ++range;
      TrialSummary t;
      t.index = filled;
      if (range < ranges.size() && ranges[range].first <= filled && filled < next) {
        t.state = TrialPhase::kLeased;
        t.worker_id = ranges[range].worker_id;
        t.attempts = RangeLease::kAttempt;
      }
      out.push_back(t);
    }
  };
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT idx, state, worker_id, attempts, idleness, ttf, found, role_switches FROM trials "
                                    "WHERE sweep_id = ? AND idx >= ? AND idx < ? ORDER BY idx"));
  st.Bind(sweep_id).Bind(first).Bind(total);
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    fill_to(st.Int(0));
    filled = st.Int(0) + 1;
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
      t.role_switches = st.IsNull(7) ? 0 : static_cast<int>(st.Int(7));  // NULL: none (schema 7)
    }
    out.push_back(t);
  }
  fill_to(total);
  return out;
}

Result<std::vector<WorkerRecord>> ExperimentStore::Rep::ListWorkers(int limit, std::int64_t heard_since_ms) {
  // The count reads the partial index of leased trials only, and for each
  // of the worker's ranges the rows inside it (its trials that left it).
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT w.id, w.name, w.host, w.threads, w.registered_ms, w.last_seen_ms, "
                                    "  (SELECT count(*) FROM trials t WHERE t.state = 'leased' "
                                    "     AND t.worker_id = w.id) + "
                                    "  (SELECT coalesce(sum(r.end_idx - r.first_idx - (SELECT count(*) FROM trials t "
                                    "     WHERE t.sweep_id = r.sweep_id AND t.idx >= r.first_idx "
                                    "       AND t.idx < r.end_idx)), 0) FROM lease_ranges r WHERE r.worker_id = w.id), "
                                    "  w.errors, w.recent_errors, w.last_error, w.last_error_ms, w.paused_until_ms, "
                                    "  w.left_ms "
                                    "FROM workers w WHERE w.last_seen_ms >= ? "
                                    "ORDER BY w.last_seen_ms DESC, w.id DESC LIMIT ?"));
  st.Bind(heard_since_ms).Bind(static_cast<std::int64_t>(limit));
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
    w.left_ms = st.IsNull(12) ? 0 : st.Int(12);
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

Result<ExperimentStore::QueueShare> ExperimentStore::Rep::ShareOf(std::int64_t worker_id) {
  // The holders: workers with a range (even one whose trials are all done,
  // until it expires) or a leased row (the partial index of leased rows).
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT (SELECT max(threads, 1) FROM workers WHERE id = ?1), "
                                    "  (SELECT coalesce(sum(c.queued), 0) FROM sweep_counts c JOIN sweeps s "
                                    "     ON s.id = c.sweep_id WHERE s.state IN ('queued', 'running')), "
                                    "  (SELECT coalesce(sum(max(w.threads, 1)), 0) FROM workers w WHERE w.id <> ?1 "
                                    "     AND w.id IN (SELECT worker_id FROM lease_ranges UNION "
                                    "       SELECT worker_id FROM trials WHERE state = 'leased'))"));
  ASSIGN_OR_RETURN(bool row, st.Bind(worker_id).Step());
  if (!row || st.IsNull(0)) return NoWorker(worker_id);
  QueueShare q;
  q.own_threads = st.Int(0);
  q.queued = st.Int(1);
  q.other_threads = st.Int(2);
  return q;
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

}  // namespace vigil
