// SweepReports: the analysis of each sweep's stored results, exactly as
// `vigil analyze` of its exported CSV computes it, computed off the
// callers' threads and kept.
//
// A report is recomputed only when results arrived since, and at most
// every 5 s while the sweep runs; while one caller recomputes a running
// sweep's report, the others get the previous one. Analyses run on an
// BoundedPool (--analysis-threads), never on the caller's thread; callers
// of one key share one analysis. When the pool's queue is full the answer
// is an IoError (UNAVAILABLE: retry) naming --analysis-threads. Reports are
// kept in a ReportCache of --report-cache-bytes. Thread-safe; the
// destructor joins the pool's threads after their current analysis.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
#include <map>
#include <mutex>

#include "core/analysis.h"
#include "core/status.h"
#include "db/experiment_store.h"
#include "server/bounded_pool.h"
#include "server/metrics.h"
#include "server/report_cache.h"

namespace vigil::server {

class SweepReports {
 public:
  using Report = AnalysisReportText;

  // `store` and `metrics` must outlive this; `metrics` gets the cache's size.
  SweepReports(ExperimentStore& store, Metrics& metrics, std::size_t cache_bytes, int analysis_threads);

  // The report of sweep `sweep_id` at `now_ms` (Unix ms). `abandoned`,
  // polled while waiting, lets a caller that has gone stop waiting (the
  // analysis still completes and is kept).
  Result<Report> Get(std::int64_t sweep_id, int bootstrap, std::uint64_t seed, AnalysisUnit unit,
                     Aggregate aggregate, std::int64_t now_ms, const std::function<bool()>& abandoned);
  // The bytes the report cache holds now.
  std::size_t CacheBytes();

 private:
  Result<Report> Analyse(std::int64_t sweep_id, int bootstrap, std::uint64_t seed, AnalysisUnit unit,
                         Aggregate aggregate);

  ExperimentStore& store_;
  Metrics& metrics_;
  std::mutex mu_;  // guards reports_ and analysing_
  ReportCache reports_;
  std::map<ReportCache::Key, std::shared_future<Result<Report>>> analysing_;  // queued or running
  // Last: its threads run analyses that use everything above, so it is
  // destroyed (and joined) first.
  BoundedPool pool_;
};

}  // namespace vigil::server
