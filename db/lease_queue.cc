// The lease queue's writes: sweeps stored, workers registered, claims,
// heartbeats, results, failures, releases and cancels, each one BEGIN
// IMMEDIATE transaction (Txn) with the store's mutex held.
//
// Trials are leased in ranges and have no row until they need one (schema
// version 5 on). A sweep's trials are, by index:
//
//   0 ............................ next_idx ................... total
//   | leased before: each has a row,  | never leased: queued,       |
//   | or is leased under the one      | no row                      |
//   | lease_ranges row that covers it |                             |
//
// A claim takes the queued rows first (trials given back, failed once, or
// whose lease ran out: the row statements below, as before ranges), then a
// run of never-leased trials: next_idx moves up and one lease_ranges row is
// written, whatever the run's length. A trial of a range gets a row when
// its result is stored (INSERT) or when it leaves the range on its own: its
// range expired, was released or cancelled, or the trial failed or was
// given back alone (Materialize*: a 'leased' row as the range says, which
// the row statements then treat as any leased trial). A row always says
// the trial's state, whatever range still covers it; no trial at or above
// next_idx has one.
//
// Storing a result is "UPDATE ... SET state = 'done' ... WHERE state <>
// 'done'" for a trial with a row, and "INSERT OR IGNORE" for one leased in
// a range: the first report writes the row, a later one changes nothing and
// is a duplicate. Because a result is only ever written by those statements
// inside a committed transaction, "exactly once" holds across crashes too.
//
// Sweep counts (queued/leased/done/failed) live in sweep_counts, updated by
// a trigger on every change of a row's state, in the same transaction, and
// by ClaimRange and Report for the trials without rows (a range claimed:
// queued -> leased; a result stored for a trial of a range: leased ->
// done). A GROUP BY over the (sweep_id, state) index was measured at 6-15 ms
// for an 87,480-trial sweep — fine once, too slow for vigild, which reads a
// sweep's progress on every claim and every streaming poll. Every test of
// the store checks the counts against the rows and ranges at its end.
#include <algorithm>
#include <limits>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "db/store_rep.h"

namespace vigil {

using namespace store_internal;

// ---- writes ----------------------------------------------------------------

// A sweep is visible (to Sweeps, SweepStateOf, Claim, Report...) once its
// sweep_counts row exists. InsertSweep writes it with the sweep, in one
// durable transaction; a sweep without one is what a vigild of schema 4 or
// earlier left when it was killed mid-way through its chunks of trial
// rows, which Open removes.
Result<std::int64_t> ExperimentStore::Rep::InsertSweep(const std::string& name, const std::string& spec_json,
                                                       std::int64_t total, bool record_telemetry,
                                                       std::int64_t now_ms) {
  if (total < 1) {
    return Status::InvalidArgument("a sweep needs at least one trial, got " + std::to_string(total));
  }
  // Checked first: SQLite alone would often accept a small sweep on a full
  // disk (into WAL space it already holds) and fail later, at random. The
  // trials have no rows yet; their results will need the room.
  RETURN_IF_ERROR(RoomForSweep(total));
  Txn txn(db, path, /*durable=*/true);
  RETURN_IF_ERROR(txn.Begin());
  std::int64_t id = 0;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO sweeps (name, state, total, created_ms, record_telemetry, next_idx) "
                                      "VALUES (?, 'queued', ?, ?, ?, 0)"));
    RETURN_IF_ERROR(st.Bind(name).Bind(total).Bind(now_ms).Bind(record_telemetry).Run());
    id = sqlite3_last_insert_rowid(db);
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO sweep_specs (sweep_id, spec_json) VALUES (?, ?)"));
    RETURN_IF_ERROR(st.Bind(id).Bind(spec_json).Run());
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO sweep_counts (sweep_id, queued) VALUES (?, ?)"));
    RETURN_IF_ERROR(st.Bind(id).Bind(total).Run());
  }
  RETURN_IF_ERROR(txn.Commit());
  return id;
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

// Deletes the workers that never held a lease and were last heard before
// silent_before, or are worker `only`. Nothing refers to such a worker
// (only a claim makes a trial, range or error name one), so the foreign
// keys are not checked: with them on, every deleted worker costs a scan of
// all trial rows, which have no index by worker. The pragma cannot change
// inside a transaction, hence this one of its own; changing it makes SQLite
// prepare the cached statements again, so it runs only when there is a
// worker to delete.
Status ExperimentStore::Rep::ForgetUnleasedWorkers(std::int64_t silent_before, std::int64_t only) {
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT 1 FROM workers WHERE leased_ever = 0 "
                                      "  AND (last_seen_ms < ? OR id = ?) LIMIT 1"));
    ASSIGN_OR_RETURN(bool any, st.Bind(silent_before).Bind(only).Step());
    if (!any) return Status::Ok();
  }
  if (const int rc = sqlite3_exec(db, "PRAGMA foreign_keys = OFF", nullptr, nullptr, nullptr); rc != SQLITE_OK) {
    return SqliteStatus(db, rc, path);
  }
  struct KeysOn {
    sqlite3* db;
    ~KeysOn() { sqlite3_exec(db, "PRAGMA foreign_keys = ON", nullptr, nullptr, nullptr); }
  } keys_on{db};
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  ASSIGN_OR_RETURN(Stmt st, Prepare("DELETE FROM workers WHERE leased_ever = 0 AND (last_seen_ms < ? OR id = ?)"));
  RETURN_IF_ERROR(st.Bind(silent_before).Bind(only).Run());
  return txn.Commit();
}

// Registration is where the workers table grows, so it is where workers
// are forgotten: a worker silent for forget_after_ms that never held a
// lease has nothing that names it, and goes.
Result<std::int64_t> ExperimentStore::Rep::RegisterWorker(const std::string& name, const std::string& host,
                                                          int threads, std::int64_t now_ms,
                                                          const WorkerRoster& roster) {
  const std::int64_t since = now_ms - roster.forget_after_ms;
  RETURN_IF_ERROR(ForgetUnleasedWorkers(since, /*only=*/0));
  Txn txn(db, path, /*durable=*/true);
  RETURN_IF_ERROR(txn.Begin());
  std::int64_t known = 0;
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT count(*) FROM workers WHERE last_seen_ms >= ? AND left_ms IS NULL"));
    ASSIGN_OR_RETURN(bool row, st.Bind(since).Step());
    if (row) known = st.Int(0);
  }
  if (known >= roster.max_workers) {
    return Status::ResourceExhausted(
        std::to_string(known) + " workers were heard from within the last " +
        std::to_string(roster.forget_after_ms / 1000) + " s, the most vigild keeps (--max-workers " +
        std::to_string(roster.max_workers) + "); nothing was stored: retry once some have left or gone silent "
        "(--forget-workers-ms)");
  }
  ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO workers (name, host, threads, registered_ms, last_seen_ms, "
                                    "  leased_ever) VALUES (?, ?, ?, ?, ?, 0)"));
  RETURN_IF_ERROR(st.Bind(name).Bind(host).Bind(threads).Bind(now_ms).Bind(now_ms).Run());
  const std::int64_t id = sqlite3_last_insert_rowid(db);
  RETURN_IF_ERROR(txn.Commit());
  return id;
}

Status ExperimentStore::Rep::Leave(std::int64_t worker_id, std::int64_t now_ms) {
  Txn txn(db, path, /*durable=*/false);
  RETURN_IF_ERROR(txn.Begin());
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET last_seen_ms = max(last_seen_ms, ?1), left_ms = ?1 "
                                      "WHERE id = ?2"));
    RETURN_IF_ERROR(st.Bind(now_ms).Bind(worker_id).Run());
    if (st.Changes() == 0) return NoWorker(worker_id);
  }
  RETURN_IF_ERROR(txn.Commit());
  return ForgetUnleasedWorkers(std::numeric_limits<std::int64_t>::min(), worker_id);
}

// Any call of a worker that said it left means it runs after all.
Status ExperimentStore::Rep::TouchWorker(std::int64_t worker_id, std::int64_t now_ms) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET last_seen_ms = max(last_seen_ms, ?), left_ms = NULL "
                                    "WHERE id = ?"));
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
  // Expired ranges become leased rows that expired: the statements below
  // then return them to the queue (or fail them) one by one, as any lease.
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT " VIGIL_RANGE_COLUMNS " FROM lease_ranges WHERE expires_ms < ?"));
    st.Bind(now_ms);
    ASSIGN_OR_RETURN(std::vector<RangeLease> expired, ReadRanges(st));
    for (const RangeLease& r : expired) RETURN_IF_ERROR(MaterializeRange(r));
  }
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

Result<std::vector<ExperimentStore::Rep::RangeLease>> ExperimentStore::Rep::ReadRanges(Stmt& st) {
  std::vector<RangeLease> out;
  for (;;) {
    ASSIGN_OR_RETURN(bool row, st.Step());
    if (!row) break;
    out.push_back({st.Int(0), st.Int(1), st.Int(2), st.Int(3), st.Int(4), st.Int(5)});
  }
  return out;
}

Result<std::vector<ExperimentStore::Rep::RangeLease>> ExperimentStore::Rep::RangesOf(std::int64_t sweep_id) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT " VIGIL_RANGE_COLUMNS " FROM lease_ranges WHERE sweep_id = ? "
                                    "ORDER BY first_idx"));
  st.Bind(sweep_id);
  return ReadRanges(st);
}

Result<std::optional<ExperimentStore::Rep::RangeLease>> ExperimentStore::Rep::CoveringRange(std::int64_t sweep_id,
                                                                                            std::int64_t index) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT " VIGIL_RANGE_COLUMNS " FROM lease_ranges "
                                    "WHERE sweep_id = ? AND first_idx <= ? ORDER BY first_idx DESC LIMIT 1"));
  st.Bind(sweep_id).Bind(index);
  ASSIGN_OR_RETURN(std::vector<RangeLease> one, ReadRanges(st));
  if (one.empty() || one[0].end <= index) return std::optional<RangeLease>();
  return std::optional<RangeLease>(one[0]);
}

Status ExperimentStore::Rep::MaterializeRange(const RangeLease& r) {
  {
    // Leased -> leased: the counts do not change.
    ASSIGN_OR_RETURN(Stmt st, Prepare("WITH RECURSIVE i (n) AS (SELECT ?2 UNION ALL SELECT n + 1 FROM i "
                                      "  WHERE n + 1 < ?3) "
                                      "INSERT OR IGNORE INTO trials (sweep_id, idx, state, worker_id, "
                                      "  lease_expires_ms, attempts) SELECT ?1, n, 'leased', ?4, ?5, ?6 FROM i"));
    RETURN_IF_ERROR(st.Bind(r.sweep_id).Bind(r.first).Bind(r.end).Bind(r.worker_id).Bind(r.expires_ms)
                        .Bind(static_cast<std::int64_t>(RangeLease::kAttempt)).Run());
  }
  ASSIGN_OR_RETURN(Stmt st, Prepare("DELETE FROM lease_ranges WHERE id = ?"));
  return st.Bind(r.id).Run();
}

Result<bool> ExperimentStore::Rep::MaterializeTrial(std::int64_t sweep_id, std::int64_t index) {
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT 1 FROM trials WHERE sweep_id = ? AND idx = ?"));
    ASSIGN_OR_RETURN(bool row, st.Bind(sweep_id).Bind(index).Step());
    if (row) return true;
  }
  ASSIGN_OR_RETURN(std::optional<RangeLease> r, CoveringRange(sweep_id, index));
  if (!r) return false;
  ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO trials (sweep_id, idx, state, worker_id, lease_expires_ms, attempts) "
                                    "VALUES (?, ?, 'leased', ?, ?, ?)"));
  RETURN_IF_ERROR(st.Bind(sweep_id).Bind(index).Bind(r->worker_id).Bind(r->expires_ms)
                      .Bind(static_cast<std::int64_t>(RangeLease::kAttempt)).Run());
  return true;
}

Status ExperimentStore::Rep::DropSpentRanges(std::int64_t sweep_id, std::int64_t first, std::int64_t last) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("DELETE FROM lease_ranges WHERE sweep_id = ?1 AND first_idx <= ?3 "
                                    "  AND end_idx > ?2 AND end_idx - first_idx = (SELECT count(*) FROM trials t "
                                    "    WHERE t.sweep_id = ?1 AND t.idx >= lease_ranges.first_idx "
                                    "      AND t.idx < lease_ranges.end_idx)"));
  return st.Bind(sweep_id).Bind(first).Bind(last).Run();
}

Result<ExperimentStore::Rep::Extent> ExperimentStore::Rep::ExtentOf(std::int64_t sweep_id) {
  ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT total, next_idx FROM sweeps WHERE id = ?"));
  ASSIGN_OR_RETURN(bool row, st.Bind(sweep_id).Step());
  if (!row) return NoSweep(sweep_id);
  return Extent{st.Int(0), st.Int(1)};
}

Status ExperimentStore::Rep::ClaimRange(std::int64_t sweep_id, std::int64_t worker_id, int want,
                                        std::int64_t expires_ms, std::vector<Lease>& leases) {
  ASSIGN_OR_RETURN(Extent extent, ExtentOf(sweep_id));
  const std::int64_t first = extent.next;
  const std::int64_t take = std::min<std::int64_t>(want, extent.total - first);
  if (take <= 0) return Status::Ok();
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET next_idx = ? WHERE id = ?"));
    RETURN_IF_ERROR(st.Bind(first + take).Bind(sweep_id).Run());
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT INTO lease_ranges (sweep_id, first_idx, end_idx, worker_id, "
                                      "  expires_ms) VALUES (?, ?, ?, ?, ?)"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Bind(first).Bind(first + take).Bind(worker_id).Bind(expires_ms).Run());
  }
  {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweep_counts SET queued = queued - ?1, leased = leased + ?1 "
                                      "WHERE sweep_id = ?2"));
    RETURN_IF_ERROR(st.Bind(take).Bind(sweep_id).Run());
  }
  for (std::int64_t i = first; i < first + take; ++i) leases.push_back(Lease{sweep_id, i, RangeLease::kAttempt});
  return Status::Ok();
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
      std::sort(leases.begin() + static_cast<std::ptrdiff_t>(before), leases.end(),
                [](const Lease& a, const Lease& b) { return a.index < b.index; });
      // Then, above every trial with a row, a run of never-leased ones.
      const int more = max_trials - static_cast<int>(leases.size());
      if (pass == 0 && more > 0) RETURN_IF_ERROR(ClaimRange(sweep, worker_id, more, now_ms + lease_ms, leases));
      if (leases.size() == before) continue;
      started.push_back(sweep);
    }
  }
  for (std::int64_t sweep : started) {
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET state = 'running' WHERE id = ? AND state = 'queued'"));
    RETURN_IF_ERROR(st.Bind(sweep).Run());
  }
  if (!leases.empty()) {
    // From now on trials name it: it is never deleted (RegisterWorker).
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET leased_ever = 1 WHERE id = ? AND leased_ever = 0"));
    RETURN_IF_ERROR(st.Bind(worker_id).Run());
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
  std::optional<RangeLease> extended;  // the range extended last: the held trials come in runs
  for (const Lease& l : held) {
    {
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET lease_expires_ms = ? WHERE sweep_id = ? AND idx = ? "
                                        "AND state = 'leased' AND worker_id = ? AND attempts = ?"));
      RETURN_IF_ERROR(
          st.Bind(now_ms + lease_ms).Bind(l.sweep_id).Bind(l.index).Bind(worker_id).Bind(l.attempt).Run());
      if (st.Changes() == 1) continue;
    }
    {
      // A row in another state (done, queued, someone else's): lost.
      ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT 1 FROM trials WHERE sweep_id = ? AND idx = ?"));
      ASSIGN_OR_RETURN(bool row, st.Bind(l.sweep_id).Bind(l.index).Step());
      if (row) {
        lost.push_back(l);
        continue;
      }
    }
    auto mine = [&](const RangeLease& r) {
      return r.sweep_id == l.sweep_id && r.first <= l.index && l.index < r.end && r.worker_id == worker_id &&
             l.attempt == RangeLease::kAttempt;
    };
    if (extended && mine(*extended)) continue;
    ASSIGN_OR_RETURN(std::optional<RangeLease> r, CoveringRange(l.sweep_id, l.index));
    if (!r || !mine(*r)) {
      lost.push_back(l);
      continue;
    }
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE lease_ranges SET expires_ms = ? WHERE id = ?"));
    RETURN_IF_ERROR(st.Bind(now_ms + lease_ms).Bind(r->id).Run());
    extended = r;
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
  std::map<std::int64_t, std::int64_t> from_ranges;  // sweep -> results stored for trials of ranges
  IndexSpans spans;  // of those
  std::int64_t dups = 0;
  // Each sweep's next_idx, read once per batch; -1 for a sweep that is not
  // visible (unknown, or left half-inserted by a vigild of schema 4 or earlier).
  std::map<std::int64_t, std::int64_t> next_of;
  auto next_idx = [&](std::int64_t sweep) -> Result<std::int64_t> {
    if (auto it = next_of.find(sweep); it != next_of.end()) return it->second;
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT s.next_idx FROM sweeps s JOIN sweep_counts c ON c.sweep_id = s.id "
                                      "WHERE s.id = ?"));
    ASSIGN_OR_RETURN(bool row, st.Bind(sweep).Step());
    const std::int64_t n = row ? st.Int(0) : -1;
    next_of.emplace(sweep, n);
    return n;
  };
  // The range that covered the latest result of a trial without a row:
  // results come in runs of one range.
  std::optional<RangeLease> range;
  auto covering = [&](std::int64_t sweep, std::int64_t index) -> Result<std::optional<RangeLease>> {
    if (range && range->sweep_id == sweep && range->first <= index && index < range->end) return range;
    ASSIGN_OR_RETURN(std::optional<RangeLease> r, CoveringRange(sweep, index));
    if (r) range = r;
    return r;
  };
  for (const TrialOutcome& o : outcomes) {
    const TrialRow& r = o.row;
    // The strings are bound without a copy: o outlives each statement.
    auto bind_row = [&](Stmt& st) {
      st.BindStatic(r.map).Bind(r.n).Bind(r.k).BindStatic(r.algorithm).BindStatic(r.comm_range).Bind(r.pm);
      st.BindStatic(r.source).Bind(r.repeat).Bind(SeedToDb(r.seed)).Bind(r.idleness).Bind(r.ttf).Bind(r.found);
      if (r.map_sha256.empty()) {
        st.BindNull();
      } else {
        st.BindStatic(r.map_sha256);
      }
      st.BindStatic(o.csv_line).Bind(now_ms);
      // NULL for what a static trial has (schema 7).
      if (r.roles == "static") {
        st.BindNull();
      } else {
        st.BindStatic(r.roles);
      }
      if (r.role_config.empty()) {
        st.BindNull();
      } else {
        st.BindStatic(r.role_config);
      }
      if (r.role_switches == 0) {
        st.BindNull();
      } else {
        st.Bind(r.role_switches);
      }
    };
    ASSIGN_OR_RETURN(std::int64_t next, next_idx(o.sweep_id));
    std::optional<RangeLease> in_range;  // the range that covers the trial, if any
    if (o.index >= 0 && o.index < next) {
      ASSIGN_OR_RETURN(in_range, covering(o.sweep_id, o.index));
    }
    if (in_range && in_range->worker_id == worker_id) {
      // Most results: a trial of this worker's range, which has no row yet.
      // (A range is always a trial's first lease.) A trial with a row is
      // ignored here and updated below.
      ASSIGN_OR_RETURN(Stmt st, Prepare("INSERT OR IGNORE INTO trials (sweep_id, idx, state, worker_id, attempts, "
                                        "  map, n, k, algorithm, comm_range, pm, source, repeat, seed, idleness, "
                                        "  ttf, found, map_sha256, csv_line, finished_ms, roles, role_config, "
                                        "  role_switches) "
                                        "VALUES (?, ?, 'done', ?, 1, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, "
                                        "  ?, ?, ?)"));
      st.Bind(o.sweep_id).Bind(o.index).Bind(worker_id);
      bind_row(st);
      RETURN_IF_ERROR(st.Run());
      if (st.Changes() == 1) {
        out.push_back(ReportStatus::kStored);
        touched.insert(o.sweep_id);
        ++from_ranges[o.sweep_id];
        spans.Add(o.sweep_id, o.index);
        continue;
      }
    }
    {
      // A trial with a row takes the result of its holder (whose lease may
      // have run out), or of a worker whose lease of it expired or was
      // cancelled (expired_workers): workers it was leased to.
      ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'done', worker_id = ?1, lease_expires_ms = NULL, "
                                        "  map = ?2, n = ?3, k = ?4, algorithm = ?5, comm_range = ?6, pm = ?7, "
                                        "  source = ?8, repeat = ?9, seed = ?10, idleness = ?11, ttf = ?12, "
                                        "  found = ?13, map_sha256 = ?14, csv_line = ?15, finished_ms = ?16, "
                                        "  roles = ?17, role_config = ?18, role_switches = ?19 "
                                        "WHERE sweep_id = ?20 AND idx = ?21 AND state <> 'done' "
                                        "  AND (worker_id = ?1 "
                                        "       OR instr(COALESCE(expired_workers, ','), ',' || ?1 || ',') > 0) "
                                        "  AND sweep_id IN (SELECT sweep_id FROM sweep_counts)"));
      st.Bind(worker_id);
      bind_row(st);
      st.Bind(o.sweep_id).Bind(o.index);
      RETURN_IF_ERROR(st.Run());
      if (st.Changes() == 1) {
        out.push_back(ReportStatus::kStored);
        touched.insert(o.sweep_id);
        continue;
      }
    }
    ASSIGN_OR_RETURN(Stmt st, Prepare("SELECT state = 'done' FROM trials WHERE sweep_id = ? AND idx = ? "
                                      "  AND sweep_id IN (SELECT sweep_id FROM sweep_counts)"));
    ASSIGN_OR_RETURN(bool exists, st.Bind(o.sweep_id).Bind(o.index).Step());
    if (exists && st.Int(0) != 0) {
      out.push_back(ReportStatus::kDuplicate);
      ++dups;
    } else if (exists || in_range) {
      out.push_back(ReportStatus::kNotHolder);  // leased to others only (or never to anyone since)
    } else {
      out.push_back(ReportStatus::kUnknown);
    }
  }
  if (!touched.empty() || dups > 0) {
    // The worker ran trials to the end: whatever failed it before is over.
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE workers SET recent_errors = 0, paused_until_ms = 0 "
                                      "WHERE id = ? AND (recent_errors <> 0 OR paused_until_ms <> 0)"));
    RETURN_IF_ERROR(st.Bind(worker_id).Run());
  }
  for (const auto& [sweep, n] : from_ranges) {
    // Inserted rows: no trigger counted them.
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweep_counts SET leased = leased - ?1, done = done + ?1 "
                                      "WHERE sweep_id = ?2"));
    RETURN_IF_ERROR(st.Bind(n).Bind(sweep).Run());
  }
  for (const auto& [sweep, span] : spans.spans()) RETURN_IF_ERROR(DropSpentRanges(sweep, span.first, span.second));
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
  // A trial of a range leaves it with a row; a queued trial that was never
  // leased has none and keeps none (no row may sit at or above next_idx).
  ASSIGN_OR_RETURN(bool has_row, MaterializeTrial(sweep_id, index));
  if (has_row) RETURN_IF_ERROR(DropSpentRanges(sweep_id, index, index));
  if (!has_row) {
    Result<Extent> extent = ExtentOf(sweep_id);
    if (!extent.ok() || index < 0 || index >= extent->total) {
      return Status::NotFound("no trial " + std::to_string(index) + " in sweep " + std::to_string(sweep_id));
    }
    return txn.Commit();
  }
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
  IndexSpans spans;
  for (const Lease& l : leases) {
    spans.Add(l.sweep_id, l.index);
    // A trial of a range leaves it (the statement below then checks it is
    // this worker's); one never leased has no row and nothing to release.
    ASSIGN_OR_RETURN(bool has_row, MaterializeTrial(l.sweep_id, l.index));
    if (!has_row) continue;
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'queued', worker_id = NULL, "
                                      "  lease_expires_ms = NULL, attempts = attempts - 1 "
                                      "WHERE sweep_id = ? AND idx = ? AND state = 'leased' AND worker_id = ? "
                                      "  AND attempts = ?"));
    RETURN_IF_ERROR(st.Bind(l.sweep_id).Bind(l.index).Bind(worker_id).Bind(l.attempt).Run());
  }
  for (const auto& [sweep, span] : spans.spans()) RETURN_IF_ERROR(DropSpentRanges(sweep, span.first, span.second));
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
    ASSIGN_OR_RETURN(std::vector<RangeLease> ranges, RangesOf(sweep_id));
    for (const RangeLease& r : ranges) RETURN_IF_ERROR(MaterializeRange(r));
    // An interrupted lease is not a failed attempt. Its worker joins
    // expired_workers, so that a result it still sends is taken (Report);
    // no cancelled trial is leased again, so the list counts no expiry.
    ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE trials SET state = 'queued', worker_id = NULL, "
                                      "  lease_expires_ms = NULL, attempts = attempts - 1, "
                                      "  expired_workers = CASE "
                                      "    WHEN instr(COALESCE(expired_workers, ','), ',' || worker_id || ',') = 0 "
                                      "    THEN COALESCE(expired_workers, ',') || worker_id || ',' "
                                      "    ELSE expired_workers END "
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
  {
    // Every trial has a row now: the ranges cover nothing any more.
    ASSIGN_OR_RETURN(Stmt st, Prepare("DELETE FROM lease_ranges WHERE sweep_id = ?"));
    RETURN_IF_ERROR(st.Bind(sweep_id).Run());
  }
  if (target == state) return Status::Ok();
  ASSIGN_OR_RETURN(Stmt st, Prepare("UPDATE sweeps SET state = ?, finished_ms = ? WHERE id = ?"));
  return st.Bind(std::string(ToString(target))).Bind(now_ms).Bind(sweep_id).Run();
}

}  // namespace vigil
