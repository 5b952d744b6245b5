// TrialTableCache, apart from the rest of trial_table_view.cc: it is the
// one part that reads the store and the sweep's plan (ServerState), so the
// query parsing and paging stay free of them and link without the server
// (fuzz/rest_request_fuzz.cc does exactly that).
//
// A table is built from the store's summaries of trials 0..E-1 (E the
// sweep's total, or for a sweep of more than kBuiltTrials its never-leased
// start, next_idx) and the plan's decoding of each; a page's tail rows are
// the same made for that page's window alone.
#include <algorithm>
#include <map>

#include "core/sweep_spec.h"
#include "core/trial_table.h"
#include "server/memory_release.h"
#include "server/server_state.h"
#include "server/trial_table_view.h"

namespace vigil::server {
namespace {

// The rows of these trials (in index order) of the sweep planned as `plan`.
Result<std::vector<TableRow>> BuildRows(ServerState& s, const SweepPlan& plan,
                                        const std::vector<TrialSummary>& states) {
  std::map<std::int64_t, std::string> names;
  const bool any_worker =
      std::any_of(states.begin(), states.end(), [](const TrialSummary& t) { return t.worker_id != 0; });
  if (any_worker) {
    auto workers = s.store().ListWorkers(1'000'000);
    if (!workers.ok()) return workers.status();
    for (const WorkerRecord& w : workers.value()) names[w.id] = w.name;
  }
  std::vector<TableRow> rows;
  rows.reserve(states.size());
  for (const TrialSummary& t : states) {
    const SweepTrial trial = plan.Trial(static_cast<std::uint64_t>(t.index));
    const TrialRow p = MakeTrialRow(trial.params, trial.repeat, TrialResult{});
    TableRow r;
    r.index = t.index;
    r.state = t.state;
    r.map = p.map;
    r.n = p.n;
    r.k = p.k;
    r.algorithm = p.algorithm;
    r.comm_range = trial.params.comm_range;
    r.comm_range_text = p.comm_range;
    r.pm = p.pm;
    r.source = p.source;
    r.repeat = p.repeat;
    r.seed = p.seed;
    r.distribution = DistributionOf(p.k, p.n);
    r.done = t.done;
    r.idleness = t.idleness;
    r.ttf = t.ttf;
    r.found = t.found;
    if (t.worker_id != 0) {
      const auto w = names.find(t.worker_id);
      r.worker = w != names.end() ? w->second : std::string(1, '#').append(std::to_string(t.worker_id));
    }
    r.attempts = t.attempts;
    r.roles = trial.params.roles;
    r.role_switches = t.role_switches;
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace

Result<std::vector<TableRow>> TrialTableCache::ReadRows(ServerState& s, std::int64_t sweep_id, std::int64_t first,
                                                        std::int64_t end) {
  auto plan = s.Plan(sweep_id);
  if (!plan.ok()) return plan.status();
  auto states = s.store().ListTrials(sweep_id, first, end);
  if (!states.ok()) return states.status();
  return BuildRows(s, *plan.value(), states.value());
}

std::size_t TrialTableCache::Bytes() {
  std::lock_guard lock(mu_);
  std::size_t bytes = 0;
  for (const auto& [id, e] : entries_) bytes += e.table->bytes;
  return bytes;
}

Result<std::shared_ptr<const TableSnapshot>> TrialTableCache::Get(ServerState& s, std::int64_t sweep_id) {
  auto info = s.store().GetSweep(sweep_id);
  if (!info.ok()) return info.status();
  // Every state change moves one of these counts (total is fixed).
  const std::int64_t version = ((info->done * 1'000'003) ^ (info->failed * 7'919)) * 31 + info->leased;
  const std::int64_t now = ServerState::NowMs();
  {
    std::lock_guard lock(mu_);
    auto it = entries_.find(sweep_id);
    if (it != entries_.end() && (it->second.version == version || now - it->second.built_ms < 1000)) {
      it->second.used_ms = now;
      return it->second.table;
    }
  }
  auto table = std::make_shared<TableSnapshot>();
  table->total = info->total;
  std::int64_t built = info->total;
  if (info->total > kBuiltTrials) {
    auto next = s.store().NeverLeasedFrom(sweep_id);
    if (!next.ok()) return next.status();
    built = next.value() <= kBuiltTrials ? next.value() : 0;
    table->tail_queued = next.value() <= kBuiltTrials;
  }
  if (built > 0) {
    auto rows = ReadRows(s, sweep_id, 0, built);
    if (!rows.ok()) return rows.status();
    table->head = std::move(rows.value());
  }
  table->bytes = sizeof(TableSnapshot) + TableBytes(table->head);
  const std::size_t bound = static_cast<std::size_t>(std::max<std::int64_t>(s.options().table_cache_bytes, 0));
  {
    std::lock_guard lock(mu_);
    entries_.erase(sweep_id);  // the table it replaces goes when its last page is served
    std::size_t held = 0;
    for (const auto& [id, e] : entries_) held += e.table->bytes;
    if (table->bytes <= bound) {
      held += table->bytes;
      while (!entries_.empty() && (entries_.size() >= kSweeps || held > bound)) {
        auto oldest = std::min_element(entries_.begin(), entries_.end(), [](const auto& a, const auto& b) {
          return a.second.used_ms < b.second.used_ms;
        });
        held -= oldest->second.table->bytes;
        entries_.erase(oldest);
      }
      entries_[sweep_id] = Entry{version, now, now, table};
    }  // else: served, not kept
    s.metrics().SetTableCacheBytes(static_cast<std::int64_t>(held));
  }
  // Building a table of a megabyte or more leaves as much freed behind it
  // (the summaries read, the table it replaced): give it back.
  if (table->bytes >= (1 << 20)) ReleaseFreedMemory();
  return std::shared_ptr<const TableSnapshot>(table);
}

}  // namespace vigil::server
