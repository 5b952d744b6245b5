// SweepRates: each sweep's trials per second over its last ~10 s, from
// the counts its GetSweep and progress calls see. It keeps a few samples
// per sweep that was asked about; nothing is stored, so the rate starts
// again from zero after a restart. Thread-safe.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <utility>

#include "db/experiment_store.h"

namespace vigil::server {

class SweepRates {
 public:
  // Records `s.done` at `now_ms` (Unix ms) and returns the rate since the
  // oldest sample of the last 10 s (0 on the first call).
  double Rate(const SweepInfo& s, std::int64_t now_ms);

 private:
  std::mutex mu_;
  std::map<std::int64_t, std::deque<std::pair<std::int64_t, std::int64_t>>> samples_;  // (ms, done)
};

}  // namespace vigil::server
