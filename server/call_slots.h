// Slots for the long calls vigild bounds by count: live streams per front
// door (StreamSlots) and replays (ReplaySlots). A call takes a slot for as
// long as it runs and is refused at once when none is free; nothing waits
// for a slot. Both are thread-safe.
//
// StreamSlots: a live stream (a progress or telemetry watch, a following
// results stream) holds a slot of its front door while it is open. At most
// --max-streams are open on gRPC, and on REST at most that or half of
// --http-threads, whichever is fewer, so that streams never hold every
// REST thread; a stream beyond it is refused (RESOURCE_EXHAUSTED, 503).
//
// ReplaySlots: at most kSlots replays (a trial re-run inside vigild) at
// once, since each takes a core for as long as the trial runs.
#pragma once

#include <array>
#include <atomic>
#include <semaphore>
#include <string>

#include "server/metrics.h"

namespace vigil::server {

class StreamSlots {
 public:
  // `metrics` counts the open streams; it must outlive the slots.
  StreamSlots(int max_streams, int http_threads, Metrics& metrics);
  StreamSlots(const StreamSlots&) = delete;
  StreamSlots& operator=(const StreamSlots&) = delete;

  // The most streams `api`'s door keeps open at once.
  int Limit(Api api) const;

  // One slot of a door, held while this lives if one was free.
  class Slot {
   public:
    Slot(StreamSlots& slots, Api api);
    ~Slot();
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    bool held() const { return held_; }
    // What a refused stream is told.
    std::string Refusal() const;

   private:
    StreamSlots& slots_;
    Api api_;
    bool held_;
  };

 private:
  const int max_streams_, http_threads_;
  Metrics& metrics_;
  std::array<std::atomic<int>, 2> open_{};  // by Api
};

class ReplaySlots {
 public:
  static constexpr int kSlots = 2;

  // One replay slot, held while this lives if one was free.
  class Slot {
   public:
    explicit Slot(ReplaySlots& slots) : slots_(slots), held_(slots.free_.try_acquire()) {}
    ~Slot() {
      if (held_) slots_.free_.release();
    }
    Slot(const Slot&) = delete;
    Slot& operator=(const Slot&) = delete;
    bool held() const { return held_; }

   private:
    ReplaySlots& slots_;
    bool held_;
  };

 private:
  std::counting_semaphore<kSlots> free_{kSlots};
};

}  // namespace vigil::server
