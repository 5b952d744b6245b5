// BoundedPool: a fixed set of threads with a bounded queue in front of
// them. A job past the queue is refused at once, so that a caller answers
// "busy" instead of piling up work (or threads) behind a slow job.
//
// vigild runs two kinds of work on it: results requests' analyses
// (--analysis-threads: at most that many cores go to them, and a slow one
// holds one thread, not the others) and the REST port's connections
// (--http-threads: one thread per open connection, the connections beyond
// the queue answered 503).
//
// Submit is thread-safe. Shutdown (and the destructor) runs nothing more:
// it drops the jobs still queued (their closures are destroyed unrun, so a
// promise or a socket they hold is let go) and joins the threads after
// their current job.
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace vigil::server {

class BoundedPool {
 public:
  BoundedPool(int threads, std::size_t queue);  // at least one thread
  ~BoundedPool();  // Shutdown()
  BoundedPool(const BoundedPool&) = delete;
  BoundedPool& operator=(const BoundedPool&) = delete;

  // Queues `job`; false (and `job` dropped) when `queue` jobs already
  // wait, or once Shutdown has begun.
  bool Submit(std::function<void()> job);
  // Drops the queued jobs and joins the threads; idempotent.
  void Shutdown();

  // Jobs queued that no free thread is about to start: they wait for a
  // busy one (0 while a job is only being handed to an idle thread).
  std::size_t waiting() const { return waiting_.load(std::memory_order_relaxed); }
  int threads() const { return threads_count_; }
  std::size_t queue_limit() const { return queue_limit_; }

 private:
  void Run();
  void UpdateWaiting();  // under mu_

  const std::size_t queue_limit_;
  const int threads_count_;
  std::atomic<std::size_t> waiting_{0};
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::function<void()>> jobs_;
  std::size_t idle_ = 0;  // threads waiting for a job
  bool stop_ = false;
  std::mutex join_mu_;  // one Shutdown joins
  std::vector<std::thread> threads_;
};

}  // namespace vigil::server
