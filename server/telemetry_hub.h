// TelemetryHub: the frames of watched trials, from the workers'
// SendTelemetry streams to the WatchTrial and /telemetry watchers. It
// stores nothing beyond what a watcher has not read yet.
//
// Each watcher's queue is held to a budget of bytes (--watch-buffer-bytes):
// a watcher that falls further behind (a client that does not read) loses
// its queue and is told so (`overflowed`); its stream then ends with
// RESOURCE_EXHAUSTED (over REST, a "lagged" event: watch again to go on
// from the live step) rather than going on with a silent gap. Frames are
// counted by their encoded size. Every method is thread-safe.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "server/metrics.h"
#include "vigil/v1/vigil.pb.h"

namespace vigil::server {

class TelemetryHub {
 public:
  // One watcher's queue; the watcher waits on `cv` under `mu`.
  struct Subscription {
    std::mutex mu;
    std::condition_variable cv;
    std::deque<v1::TelemetryFrame> frames;
    std::size_t bytes = 0;     // of `frames`
    bool closed = false;       // the trial's last frame is in
    bool overflowed = false;   // fell more than the budget behind; frames were lost
    bool cancelled = false;    // its sweep was cancelled
  };
  using Key = std::pair<std::int64_t, std::int64_t>;  // (sweep, index)

  // `metrics` counts the watchers; it must outlive the hub.
  TelemetryHub(std::size_t budget_bytes, Metrics& metrics) : budget_(budget_bytes), metrics_(metrics) {}

  std::shared_ptr<Subscription> Subscribe(Key key);
  void Unsubscribe(Key key, const std::shared_ptr<Subscription>& s);
  // Hands the frame to every watcher of its trial; none: dropped.
  void Publish(const v1::TelemetryFrame& frame);
  // Whether anyone watches the trial (what heartbeats tell workers).
  bool Watched(Key key) const;
  // Wakes every watcher of the sweep's trials with `cancelled` set.
  void CancelSweep(std::int64_t sweep_id);
  std::size_t budget() const { return budget_; }

 private:
  void Erase(Key key, const std::shared_ptr<Subscription>& s);  // mu_ held

  const std::size_t budget_;
  Metrics& metrics_;
  mutable std::mutex mu_;
  std::map<Key, std::vector<std::shared_ptr<Subscription>>> subs_;
};

}  // namespace vigil::server
