// Stream slots are counted with a compare-and-swap loop, not a semaphore:
// a semaphore's maximum is fixed when compiled, while the stream limit is a
// flag (and differs by door). Neither kind of slot ever blocks, so a full
// door answers at once instead of queueing a thread behind it.
#include "server/call_slots.h"

#include <algorithm>

namespace vigil::server {

StreamSlots::StreamSlots(int max_streams, int http_threads, Metrics& metrics)
    : max_streams_(max_streams), http_threads_(http_threads), metrics_(metrics) {}

int StreamSlots::Limit(Api api) const {
  if (api == Api::kGrpc) return max_streams_;
  return std::max(1, std::min(max_streams_, http_threads_ / 2));
}

StreamSlots::Slot::Slot(StreamSlots& slots, Api api) : slots_(slots), api_(api) {
  std::atomic<int>& open = slots_.open_[static_cast<int>(api)];
  const int limit = slots_.Limit(api);
  int now = open.load();
  held_ = false;
  while (now < limit) {
    if (open.compare_exchange_weak(now, now + 1)) {
      held_ = true;
      slots_.metrics_.AddOpenStreams(api, 1);
      break;
    }
  }
}

StreamSlots::Slot::~Slot() {
  if (!held_) return;
  --slots_.open_[static_cast<int>(api_)];
  slots_.metrics_.AddOpenStreams(api_, -1);
}

std::string StreamSlots::Slot::Refusal() const {
  const int limit = slots_.Limit(api_);
  return api_ == Api::kGrpc
             ? "streams: " + std::to_string(limit) + " live streams are open on gRPC, the most vigild serves at once "
               "(--max-streams); retry when one has closed"
             : "streams: " + std::to_string(limit) + " live streams are open on REST, the most vigild serves at "
               "once (--max-streams, at most half of --http-threads); retry when one has closed";
}

}  // namespace vigil::server
