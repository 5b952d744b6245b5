#include "server/bounded_pool.h"

#include <algorithm>

namespace vigil::server {

BoundedPool::BoundedPool(int threads, std::size_t queue)
    : queue_limit_(queue), threads_count_(std::max(1, threads)) {
  for (int i = 0; i < threads_count_; ++i) threads_.emplace_back([this] { Run(); });
}

BoundedPool::~BoundedPool() { Shutdown(); }

void BoundedPool::Shutdown() {
  std::deque<std::function<void()>> dropped;
  {
    std::lock_guard lock(mu_);
    stop_ = true;
    dropped.swap(jobs_);
    waiting_ = 0;
  }
  cv_.notify_all();
  // Dropped before the join (a queued job must not wait for a running one
  // to let go of what it holds) and outside the lock: breaking a promise
  // wakes its waiter, which must not find the pool's mutex held.
  dropped.clear();
  {
    std::lock_guard lock(join_mu_);
    for (std::thread& t : threads_) {
      if (t.joinable()) t.join();
    }
  }
}

void BoundedPool::UpdateWaiting() { waiting_ = jobs_.size() > idle_ ? jobs_.size() - idle_ : 0; }

bool BoundedPool::Submit(std::function<void()> job) {
  {
    std::lock_guard lock(mu_);
    if (stop_ || jobs_.size() >= queue_limit_) return false;
    jobs_.push_back(std::move(job));
    UpdateWaiting();
  }
  cv_.notify_one();
  return true;
}

void BoundedPool::Run() {
  for (;;) {
    std::function<void()> job;
    {
      std::unique_lock lock(mu_);
      ++idle_;
      UpdateWaiting();
      cv_.wait(lock, [&] { return stop_ || !jobs_.empty(); });
      --idle_;
      if (stop_) return;
      job = std::move(jobs_.front());
      jobs_.pop_front();
      UpdateWaiting();
    }
    job();
  }
}

}  // namespace vigil::server
