// Results and failures wait in two vectors because a report carries them in
// two lists; a batch takes from the front of both, so an outage that left
// thousands is reported report_every at a time, oldest first.
#include "worker/result_outbox.h"

#include <algorithm>

namespace vigil::worker {

bool ResultOutbox::Add(v1::TrialResult result, Clock::time_point now) {
  if (size() == 0) oldest_ = now;
  results_.push_back(std::move(result));
  return Added();
}

bool ResultOutbox::Add(v1::TrialFailure failure, Clock::time_point now) {
  if (size() == 0) oldest_ = now;
  failures_.push_back(std::move(failure));
  return Added();
}

bool ResultOutbox::Added() const {
  const std::size_t n = size();
  return n == 1 || n >= report_every_;
}

bool ResultOutbox::Due(Clock::time_point now, bool flushing) const {
  const std::size_t n = size();
  return n >= report_every_ || (n > 0 && (flushing || now >= oldest_ + interval_));
}

std::vector<TrialKey> ResultOutbox::Take(v1::ReportResultsRequest* req) {
  std::vector<TrialKey> keys;
  const std::size_t nr = std::min(results_.size(), report_every_);
  const std::size_t nf = std::min(failures_.size(), report_every_ - nr);
  keys.reserve(nr + nf);
  for (std::size_t i = 0; i < nr; ++i) {
    keys.emplace_back(results_[i].sweep_id(), results_[i].index());
    *req->add_results() = std::move(results_[i]);
  }
  for (std::size_t i = 0; i < nf; ++i) {
    keys.emplace_back(failures_[i].sweep_id(), failures_[i].index());
    *req->add_failures() = std::move(failures_[i]);
  }
  results_.erase(results_.begin(), results_.begin() + static_cast<std::ptrdiff_t>(nr));
  failures_.erase(failures_.begin(), failures_.begin() + static_cast<std::ptrdiff_t>(nf));
  return keys;
}

}  // namespace vigil::worker
