// The book is a queue and three maps; a claim's trials are matched against
// the queue with an index built once per claim (claims can hold thousands),
// and a heartbeat's lost trials leave the queue in one pass.
#include "worker/lease_book.h"

#include <spdlog/spdlog.h>

#include <algorithm>

namespace vigil::worker {

namespace {

bool SameLease(const Lease& lost, int attempt) { return lost.attempt == 0 || lost.attempt == attempt; }

}  // namespace

int LeaseBook::Add(std::vector<QueuedTrial> trials) {
  // Where each queued trial is, to find the ones leased to us again.
  std::map<TrialKey, std::size_t> where;
  for (std::size_t i = 0; i < queue_.size(); ++i) where.emplace(TrialKey{queue_[i].sweep_id, queue_[i].index}, i);
  int added = 0;
  for (QueuedTrial& t : trials) {
    const TrialKey key{t.sweep_id, t.index};
    if (auto q = where.find(key); q != where.end()) {
      queue_[q->second] = std::move(t);  // leased to us again (the old lease expired): keep the new attempt
      continue;
    }
    // Already running or done here (our old lease expired, say while the
    // server was away, and the trial came back to us): the result we
    // report settles it. Keep the new attempt so that the heartbeats
    // extend the lease the server now knows; with the old one they would
    // be told it is lost, the new lease would run out too and count as
    // yet another attempt (up to failing the trial for good).
    if (auto r = running_.find(key); r != running_.end()) {
      r->second.attempt = t.attempt;
      continue;
    }
    if (auto u = unreported_.find(key); u != unreported_.end()) {
      u->second = t.attempt;
      continue;
    }
    where.emplace(key, queue_.size());
    queue_.push_back(std::move(t));
    ++added;
  }
  return added;
}

bool LeaseBook::Start(bool stop, QueuedTrial* trial, RunningTrial* record) {
  if (queue_.empty()) return false;
  *trial = std::move(queue_.front());
  queue_.pop_front();
  const TrialKey key{trial->sweep_id, trial->index};
  RunningTrial& r = running_[key];
  r.attempt = trial->attempt;
  r.watched = std::make_shared<std::atomic<bool>>(trial->send_telemetry || watched_.count(key) > 0);
  r.control = std::make_shared<TrialControl>();
  if (stop) r.control->stop = true;
  *record = r;
  return true;
}

RunningTrial LeaseBook::Finish(const TrialKey& key) {
  auto it = running_.find(key);
  if (it == running_.end()) return {};
  RunningTrial r = std::move(it->second);
  running_.erase(it);
  return r;
}

void LeaseBook::SetBare(const TrialKey& key, bool bare) {
  if (auto it = running_.find(key); it != running_.end()) it->second.bare = bare;
}

bool LeaseBook::cancelled(const TrialKey& key) const {
  auto it = running_.find(key);
  return it != running_.end() && it->second.cancelled;
}

void LeaseBook::Unreported(const TrialKey& key, int attempt) { unreported_[key] = attempt; }

void LeaseBook::Acknowledged(const std::vector<TrialKey>& keys) {
  for (const TrialKey& k : keys) unreported_.erase(k);
}

void LeaseBook::Requeue(QueuedTrial trial) { queue_.push_front(std::move(trial)); }

std::vector<Lease> LeaseBook::TakeQueued() {
  std::vector<Lease> out;
  for (const QueuedTrial& t : queue_) out.push_back({t.sweep_id, t.index, t.attempt});
  queue_.clear();
  return out;
}

std::vector<Lease> LeaseBook::RunningLeases() const {
  std::vector<Lease> out;
  for (const auto& [k, r] : running_) out.push_back({k.first, k.second, r.attempt});
  return out;
}

void LeaseBook::Fault(const TrialKey& key, int attempt, const std::string& error) {
  faulty_.push_back({key.first, key.second, attempt});
  for (const QueuedTrial& t : queue_) faulty_.push_back({t.sweep_id, t.index, t.attempt});
  queue_.clear();
  faulty_error_ = error;
}

std::vector<Lease> LeaseBook::TakeFaulty(std::string* error) {
  *error = faulty_error_;
  std::vector<Lease> out = std::move(faulty_);
  faulty_.clear();
  return out;
}

std::vector<Lease> LeaseBook::Held() const {
  std::vector<Lease> out;
  out.reserve(queue_.size() + running_.size() + unreported_.size() + faulty_.size());
  for (const QueuedTrial& t : queue_) out.push_back({t.sweep_id, t.index, t.attempt});
  for (const auto& [k, r] : running_) out.push_back({k.first, k.second, r.attempt});
  for (const auto& [k, attempt] : unreported_) out.push_back({k.first, k.second, attempt});
  out.insert(out.end(), faulty_.begin(), faulty_.end());
  return out;
}

std::int64_t LeaseBook::DropLost(const std::vector<Lease>& lost) {
  // One pass over the queue, however many were lost (a cancelled sweep:
  // all of its trials queued here).
  std::map<TrialKey, Lease> by_key;
  for (const Lease& l : lost) {
    const TrialKey key{l.sweep_id, l.index};
    by_key.emplace(key, l);
    if (running_.count(key)) {
      spdlog::info("sweep {} trial {}: lease lost while running; its result is reported anyway", key.first,
                   key.second);
    }
  }
  if (by_key.empty()) return 0;
  const std::size_t before = queue_.size();
  std::erase_if(queue_, [&](const QueuedTrial& t) {
    auto it = by_key.find({t.sweep_id, t.index});
    if (it == by_key.end() || !SameLease(it->second, t.attempt)) return false;
    spdlog::info("sweep {} trial {}: lease lost; dropped unrun", t.sweep_id, t.index);
    return true;
  });
  return static_cast<std::int64_t>(before - queue_.size());
}

void LeaseBook::Cancel(const std::vector<Lease>& cancelled) {
  for (const Lease& l : cancelled) {
    if (auto it = running_.find({l.sweep_id, l.index}); it != running_.end()) {
      it->second.cancelled = true;
      it->second.control->stop = true;
    }
  }
}

void LeaseBook::Watch(const std::vector<Lease>& watched) {
  watched_.clear();
  for (const Lease& l : watched) watched_.emplace(l.sweep_id, l.index);
  // A trial already running starts streaming from its next step; one
  // running bare is stopped and runs again with its sink.
  for (auto& [key, r] : running_) {
    if (!watched_.count(key) || r.watched->load(std::memory_order_relaxed)) continue;
    r.watched->store(true, std::memory_order_relaxed);
    if (r.bare) r.control->stop = true;
  }
}

void LeaseBook::StopAll() {
  for (auto& [key, r] : running_) r.control->stop = true;
}

std::vector<TrialProgress> LeaseBook::Progress() const {
  std::vector<TrialProgress> out;
  for (const auto& [key, r] : running_) {
    out.push_back({key.first, key.second, r.control->steps_done.load(std::memory_order_relaxed)});
  }
  return out;
}

}  // namespace vigil::worker
