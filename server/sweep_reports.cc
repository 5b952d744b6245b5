// Why the pool and the shared futures: an analysis of a big sweep with a
// bootstrap takes seconds, and a page asks for several reports at once. On
// the request threads, a burst of them could take every core and every
// gRPC thread; here at most --analysis-threads cores are spent, a request
// beyond the queue is refused at once, and callers of one report wait for
// one analysis rather than each starting their own.
#include "server/sweep_reports.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <string>
#include <tuple>

#include "core/trial_table.h"
#include "report/analysis_report.h"
#include "server/memory_release.h"

namespace vigil::server {

SweepReports::SweepReports(ExperimentStore& store, Metrics& metrics, std::size_t cache_bytes, int analysis_threads)
    : store_(store),
      metrics_(metrics),
      reports_(cache_bytes),
      // Four waiting per thread: enough for a page's burst of calls, few
      // enough that a flood of distinct requests is refused at once.
      pool_(analysis_threads, 4 * static_cast<std::size_t>(std::max(1, analysis_threads))) {}

Result<SweepReports::Report> SweepReports::Get(std::int64_t sweep_id, int bootstrap, std::uint64_t seed,
                                               AnalysisUnit unit, Aggregate aggregate, std::int64_t now,
                                               const std::function<bool()>& abandoned) {
  auto info = store_.GetSweep(sweep_id);
  if (!info.ok()) return info.status();
  // The aggregate changes nothing under the trial unit: one cache entry.
  if (unit == AnalysisUnit::kTrial) aggregate = Aggregate::kMedian;
  const ReportCache::Key key{sweep_id, bootstrap, seed, unit, aggregate};
  const bool finished = info->state == SweepState::kDone || info->state == SweepState::kCancelled ||
                        info->state == SweepState::kFailed;
  // Fresh enough: nothing new, or (while running) computed in the last 5 s.
  auto fresh = [&](const ReportCache::Entry& c) {
    return c.done == info->done || (!finished && now - c.computed_ms < 5000);
  };
  std::shared_future<Result<Report>> pending;
  {
    std::lock_guard lock(mu_);
    const ReportCache::Entry* c = reports_.Find(key);
    if (c && fresh(*c)) return c->report;
    // While a running sweep's report is recomputed, the last one (at most
    // one analysis old) is served rather than waited for. A finished
    // sweep's report is always its final one.
    const bool serve_last = c && !finished;
    if (auto it = analysing_.find(key); it != analysing_.end()) {
      if (serve_last) return c->report;
      pending = it->second;
    } else {
      auto promise = std::make_shared<std::promise<Result<Report>>>();
      pending = promise->get_future().share();
      analysing_.emplace(key, pending);
      const std::int64_t done = info->done;
      const bool queued = pool_.Submit([this, key, done, now, promise] {
        Result<Report> r = Analyse(std::get<0>(key), std::get<1>(key), std::get<2>(key), std::get<3>(key),
                                   std::get<4>(key));
        {
          std::lock_guard lock(mu_);
          if (r.ok()) {
            reports_.Put(key, ReportCache::Entry{done, now, r.value()});
            metrics_.SetReportCacheBytes(static_cast<std::int64_t>(reports_.bytes()));
          }
          analysing_.erase(key);
        }
        promise->set_value(std::move(r));
        // The analysis's input (every stored line, then every row) is gone:
        // megabytes the allocator would otherwise keep (memory_release.h).
        ReleaseFreedMemory();
      });
      if (!queued) {
        analysing_.erase(key);
        if (serve_last) return c->report;
        return Status::IoError("results: " + std::to_string(pool_.queue_limit()) + " analyses are already " +
                               "waiting for the " + std::to_string(pool_.threads()) +
                               " analysis threads (--analysis-threads); retry shortly");
      }
      if (serve_last) return c->report;
    }
  }
  while (pending.wait_for(std::chrono::milliseconds(100)) != std::future_status::ready) {
    if (abandoned && abandoned()) return Status::IoError("results: the caller went away");
  }
  try {
    return pending.get();
  } catch (const std::future_error&) {
    return Status::IoError("results: vigild is stopping");
  }
}

// On a pool thread: one analysis, on this thread alone (the pool's size
// is what bounds the cores analyses take; the counts do not depend on it).
Result<SweepReports::Report> SweepReports::Analyse(std::int64_t sweep_id, int bootstrap, std::uint64_t seed,
                                                   AnalysisUnit unit, Aggregate aggregate) {
  // Analyse what `vigil export` would write, so the two always agree.
  std::string csv = TrialCsvHeader();
  Status s = store_.ForEachCsvLine(sweep_id, [&csv](const std::string& line) {
    csv += line;
    return true;
  });
  if (!s.ok()) return s;
  auto rows = ParseTrialCsv(csv, "sweep " + std::to_string(sweep_id));
  if (!rows.ok()) return rows.status();
  Report r;
  r.trials = static_cast<std::int64_t>(rows->size());
  if (!rows->empty()) {
    AnalysisOptions o;
    o.bootstrap = bootstrap;
    o.seed = seed;
    o.unit = unit;
    o.aggregate = aggregate;
    o.threads = 1;
    const AnalysisReport a = Analyze(rows.value(), o);
    r.json = ReportJson(a);
    r.table = ReportTable(a);
  }
  return r;
}

std::size_t SweepReports::CacheBytes() {
  std::lock_guard lock(mu_);
  return reports_.bytes();
}

}  // namespace vigil::server
