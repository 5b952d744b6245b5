// AnalysisPool: the few threads every results request's analysis runs on
// (--analysis-threads), with a bounded queue in front of them.
//
// Why: an analysis used to run on the request's own thread and start one
// more thread per core, one analysis at a time, so a single bootstrap of
// a million resamples held every other results request for 22 s and every
// core with it. Here analyses run on a fixed set of threads, one thread
// each, so at most `threads` cores are ever spent on them and a slow one
// holds one thread, not the others; requests beyond the queue are refused
// at once (the caller answers RESOURCE_EXHAUSTED) instead of piling up
// request threads behind it.
//
// Submit is thread-safe. The destructor runs nothing more: it drops the
// jobs still queued (their closures are destroyed unrun, so a promise they
// hold is broken) and joins the threads after their current job.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace vigil::server {

class AnalysisPool {
 public:
  AnalysisPool(int threads, std::size_t queue);
  ~AnalysisPool();
  AnalysisPool(const AnalysisPool&) = delete;
  AnalysisPool& operator=(const AnalysisPool&) = delete;

  // Queues `job`; false (and `job` dropped) when `queue` jobs already wait.
  bool Submit(std::function<void()> job);

  int threads() const { return static_cast<int>(threads_.size()); }
  std::size_t queue_limit() const { return queue_limit_; }

 private:
  void Run();

  const std::size_t queue_limit_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  bool stop_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace vigil::server
