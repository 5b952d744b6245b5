// RpcRetry: how vigil-worker talks to an unreliable vigild — which failures
// are worth another try (Retryable), how long to wait before it (Backoff,
// jittered, and ErrorBackoff after errors of the worker's own), how a
// failure is named in the log (Describe), and the retry loop every call of
// the worker goes through (RpcRetry). The call itself is a callback, so the
// policy is tested without a server.
#pragma once

#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <functional>
#include <random>
#include <string>

#include "proto/api_json.h"

namespace vigil::worker {

// The server is unreachable, slow or going away. The worker never cancels
// its own unary calls, so CANCELLED means the server cancelled the call
// (a server shutting down does that to the calls in flight).
inline bool Retryable(const grpc::Status& s) {
  switch (s.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
    case grpc::StatusCode::CANCELLED:
      return true;
    default:
      return false;
  }
}

inline std::string Describe(const grpc::Status& s) {
  const std::string name = StatusCodeName(s.error_code());
  return s.error_message().empty() ? name : name + ": " + s.error_message();
}

// d/2 plus a random part of d/2 (d/2 .. d), so that workers that lost the
// server together do not return in lockstep. The jitter needs no exact
// distribution, and std::*_distribution differs between standard
// libraries, which vigil avoids everywhere.
inline std::chrono::milliseconds Jitter(std::chrono::milliseconds d) {
  thread_local std::mt19937_64 rng{std::random_device{}()};
  const std::uint64_t half = static_cast<std::uint64_t>(std::max<std::int64_t>(d.count(), 0)) / 2;
  return std::chrono::milliseconds(static_cast<std::int64_t>(half + rng() % (half + 1)));
}

// 100 ms, 200 ms, ... up to the cap, each jittered.
class Backoff {
 public:
  Backoff(std::chrono::milliseconds initial, std::chrono::milliseconds max) : next_(initial), max_(max) {}
  std::chrono::milliseconds Next() {
    const auto d = next_;
    next_ = std::min(next_ * 2, max_);
    return Jitter(d);
  }

 private:
  std::chrono::milliseconds next_, max_;
};

// The n-th wait (n >= 1) after errors of the worker's own: initial, twice
// that, ... up to max, jittered.
inline std::chrono::milliseconds ErrorBackoff(int n, std::chrono::milliseconds initial, std::chrono::milliseconds max) {
  std::chrono::milliseconds d = initial;
  for (int i = 1; i < n && d < max; ++i) d *= 2;
  return Jitter(std::min(d, max));
}

// An RpcRetry makes one call until it succeeds, fails with a status not
// worth retrying, or the caller gives up. Every attempt gets a fresh
// deadline (the call's own timeout, else the default). A retryable failure
// waits a Backoff delay first — through the caller's wait(), which may end
// it early (the server is back) or give up (false: the last status is
// returned). NOT_FOUND means the server forgot this worker: with a
// reregister() the worker registers again and the call is retried at once;
// NOT_FOUND right after that is about something else, and is returned.
//
// Thread-safe: it keeps no state between calls.
class RpcRetry {
 public:
  using Deadline = std::chrono::system_clock::time_point;
  struct Hooks {
    std::function<grpc::Status(Deadline deadline)> attempt;  // one try of the call
    std::function<grpc::Status()> reregister;  // null: NOT_FOUND is an answer like any other
    std::function<bool(std::chrono::milliseconds delay)> wait;  // before a retry; false: give up
  };

  RpcRetry(std::chrono::milliseconds timeout, std::chrono::milliseconds backoff_initial,
           std::chrono::milliseconds backoff_max)
      : timeout_(timeout), backoff_initial_(backoff_initial), backoff_max_(backoff_max) {}

  // `what` names the call in the log; `timeout` > 0 replaces the default
  // deadline. *failed (if given) is how many attempts failed before the
  // last.
  grpc::Status Call(const char* what, const Hooks& hooks,
                    std::chrono::milliseconds timeout = std::chrono::milliseconds(0), int* failed = nullptr) const;

 private:
  const std::chrono::milliseconds timeout_, backoff_initial_, backoff_max_;
};

}  // namespace vigil::worker
