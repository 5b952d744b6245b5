// The result outbox: finished trials wait in results_ and failures_ (pool
// threads put them there) until the reporter sends them, report_every at a
// time or when the oldest has waited report_interval, retrying while vigild
// is away; an acknowledged entry leaves unreported_, so its lease is no
// longer heartbeated. A report vigild refuses for another reason is logged
// and dropped: its leases expire and the trials run again elsewhere.
#include <spdlog/spdlog.h>

#include "worker/rpc_retry.h"
#include "worker/worker.h"

namespace vigil::worker {

void Worker::ReportLoop() {
  std::unique_lock lock(mu_);
  for (;;) {
    const std::size_t n = results_.size() + failures_.size();
    const bool due = n >= static_cast<std::size_t>(opts_.report_every) ||
                     (n > 0 && (report_exit_ || std::chrono::steady_clock::now() >= oldest_ + opts_.report_interval));
    if (!due) {
      if (n == 0 && report_exit_) return;
      if (n == 0) {
        report_cv_.wait(lock);
      } else {
        report_cv_.wait_until(lock, oldest_ + opts_.report_interval);
      }
      continue;
    }
    // At most report_every per call, also after an outage left thousands.
    v1::ReportResultsRequest req;
    std::vector<Key> keys;
    const std::size_t max = static_cast<std::size_t>(std::max(1, opts_.report_every));
    const std::size_t nr = std::min(results_.size(), max), nf = std::min(failures_.size(), max - nr);
    for (std::size_t i = 0; i < nr; ++i) {
      keys.emplace_back(results_[i].sweep_id(), results_[i].index());
      *req.add_results() = std::move(results_[i]);
    }
    for (std::size_t i = 0; i < nf; ++i) {
      keys.emplace_back(failures_[i].sweep_id(), failures_[i].index());
      *req.add_failures() = std::move(failures_[i]);
    }
    results_.erase(results_.begin(), results_.begin() + static_cast<std::ptrdiff_t>(nr));
    failures_.erase(failures_.begin(), failures_.begin() + static_cast<std::ptrdiff_t>(nf));
    lock.unlock();
    v1::ReportResultsResponse resp;
    const grpc::Status s = Call(
        "ReportResults",
        [&](grpc::ClientContext& ctx, std::int64_t id) {
          req.set_worker_id(id);
          return stub_->ReportResults(&ctx, req, &resp);
        },
        [this] { return stop_now_; });
    lock.lock();
    for (const Key& k : keys) unreported_.erase(k);
    if (s.ok()) {
      stats_.reported += static_cast<std::int64_t>(keys.size());
      spdlog::debug("reported {} result(s), {} failure(s): {} stored, {} duplicate(s)", req.results_size(),
                    req.failures_size(), resp.stored(), resp.duplicates());
    } else {
      // Given up (stopping at once) or refused: the leases will expire and
      // the trials run again elsewhere.
      stats_.abandoned += static_cast<std::int64_t>(keys.size());
      spdlog::error("ReportResults: {}; {} result(s) not reported", Describe(s), keys.size());
    }
    cv_.notify_all();
  }
}

}  // namespace vigil::worker
