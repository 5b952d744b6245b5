// The retry loop of every call the worker makes. The first failure of a
// call is logged as a warning, the retries that follow at debug level (an
// outage of minutes retries hundreds of times), and a success after
// failures says how many there were.
#include "worker/rpc_retry.h"

#include <spdlog/spdlog.h>

namespace vigil::worker {

grpc::Status RpcRetry::Call(const char* what, const Hooks& hooks, std::chrono::milliseconds timeout,
                            int* failed) const {
  Backoff backoff(backoff_initial_, backoff_max_);
  bool just_registered = false;
  for (int failures = 0;; ++failures) {
    if (failed) *failed = failures;
    const grpc::Status s = hooks.attempt(std::chrono::system_clock::now() + (timeout.count() > 0 ? timeout : timeout_));
    if (s.ok()) {
      if (failures > 0) spdlog::info("{}: succeeded after {} failed attempt(s)", what, failures);
      return s;
    }
    const bool unknown_worker = hooks.reregister && s.error_code() == grpc::StatusCode::NOT_FOUND;
    // NOT_FOUND right after registering again is about something else.
    if (unknown_worker && just_registered) return s;
    if (!Retryable(s) && !unknown_worker) return s;
    if (unknown_worker) {
      const grpc::Status r = hooks.reregister();
      if (!r.ok()) return r;
      just_registered = true;
      continue;
    }
    just_registered = false;
    const auto delay = backoff.Next();
    if (failures == 0) {
      spdlog::warn("{}: {}; retrying in {} ms", what, Describe(s), delay.count());
    } else {
      spdlog::debug("{}: {}; retrying in {} ms", what, Describe(s), delay.count());
    }
    if (!hooks.wait(delay)) return s;
  }
}

}  // namespace vigil::worker
