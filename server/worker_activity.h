// WorkerActivity: how many results each worker has had stored, and how fast
// they arrive, counted in memory as vigild stores them (so: since vigild
// started). What `vigil workers`, /api/v1/workers and the page show beside
// the store's own record of each worker.
#pragma once

#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <utility>

namespace vigil::server {

class WorkerActivity {
 public:
  // `count` results of the worker were stored at now_ms.
  void Stored(std::int64_t worker_id, int count, std::int64_t now_ms);

  struct Figures {
    std::int64_t done = 0;    // stored since vigild started
    double per_second = 0;    // over the last 10 s (or since its first result, if later)
  };
  Figures Of(std::int64_t worker_id, std::int64_t now_ms);

 private:
  static constexpr std::int64_t kWindowMs = 10000;
  struct Worker {
    std::int64_t done = 0;
    std::deque<std::pair<std::int64_t, int>> recent;  // (time, results) within the window
  };
  std::mutex mu_;
  std::map<std::int64_t, Worker> workers_;
};

}  // namespace vigil::server
