// The lease queue's writes: sweeps stored in chunks, workers registered,
// claims, heartbeats, results, failures, releases and cancels, each one
// BEGIN IMMEDIATE transaction (Txn) with the store's mutex held.
//
// A trial's queue state and its result live in one row. Storing a result is
// "UPDATE ... SET state = 'done' ... WHERE state <> 'done'": the first
// report changes the row, a later one changes nothing and is a duplicate.
// Because a result is only ever written by that one statement inside a
// committed transaction, "exactly once" holds across crashes too.
//
// Sweep counts (queued/leased/done/failed) live in sweep_counts, updated by
// a trigger on every change of a trial's state, in the same transaction. A
// GROUP BY over the (sweep_id, state) index was measured at 6-15 ms for an
// 87,480-trial sweep — fine once, too slow for vigild, which reads a sweep's
// progress on every claim and every streaming poll; the trigger costs about
// a microsecond per state change and cannot drift from the rows.
#include <algorithm>
#include <set>
#include <string>
#include <vector>

#include "db/store_rep.h"

namespace vigil {

using namespace store_internal;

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

}  // namespace vigil
