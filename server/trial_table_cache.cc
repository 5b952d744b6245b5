// TrialTableCache::Get, apart from the rest of trial_table_view.cc: it is
// the one part that reads the store and the sweep's plan (ServerState), so
// the query parsing and paging stay free of them and link without the
// server (fuzz/rest_request_fuzz.cc does exactly that).
#include <algorithm>

#include "core/sweep_spec.h"
#include "core/trial_table.h"
#include "server/server_state.h"
#include "server/trial_table_view.h"

namespace vigil::server {

Result<std::shared_ptr<const std::vector<TableRow>>> TrialTableCache::Get(ServerState& s, std::int64_t sweep_id) {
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
      return it->second.rows;
    }
  }
  auto plan = s.Plan(sweep_id);
  if (!plan.ok()) return plan.status();
  auto states = s.store().ListTrials(sweep_id);
  if (!states.ok()) return states.status();
  auto workers = s.store().ListWorkers(1'000'000);
  if (!workers.ok()) return workers.status();
  std::map<std::int64_t, std::string> names;
  for (const WorkerRecord& w : workers.value()) names[w.id] = w.name;

  auto rows = std::make_shared<std::vector<TableRow>>();
  rows->reserve(states->size());
  for (const TrialSummary& t : states.value()) {
    const SweepTrial trial = plan.value()->Trial(static_cast<std::uint64_t>(t.index));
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
    rows->push_back(std::move(r));
  }
  std::lock_guard lock(mu_);
  if (entries_.size() >= kSweeps && !entries_.count(sweep_id)) {
    auto oldest = std::min_element(entries_.begin(), entries_.end(),
                                   [](const auto& a, const auto& b) { return a.second.used_ms < b.second.used_ms; });
    entries_.erase(oldest);
  }
  entries_[sweep_id] = Entry{version, now, now, rows};
  return std::shared_ptr<const std::vector<TableRow>>(rows);
}

}  // namespace vigil::server
