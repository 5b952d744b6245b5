// RpcRetry alone: the call is a script of statuses, so the policy (what is
// retried, the backoff, registering again, giving up) is checked without a
// server.
#include "worker/rpc_retry.h"

#include <gtest/gtest.h>

#include <deque>
#include <vector>

namespace vigil::worker {
namespace {

using namespace std::chrono_literals;
using grpc::Status;
using grpc::StatusCode;

// A call whose attempts answer `script` in order, recording what it saw.
struct Script {
  std::deque<Status> script;
  std::vector<std::chrono::milliseconds> waits;
  std::vector<RpcRetry::Deadline> deadlines;
  int attempts = 0, registrations = 0;
  bool give_up_at_wait = false;

  RpcRetry::Hooks Hooks(bool reregister = true) {
    RpcRetry::Hooks h;
    h.attempt = [this](RpcRetry::Deadline d) {
      ++attempts;
      deadlines.push_back(d);
      Status s = script.empty() ? Status::OK : script.front();
      if (!script.empty()) script.pop_front();
      return s;
    };
    if (reregister) {
      h.reregister = [this] {
        ++registrations;
        return Status::OK;
      };
    }
    h.wait = [this](std::chrono::milliseconds d) {
      waits.push_back(d);
      return !give_up_at_wait;
    };
    return h;
  }
};

const Status kUnavailable(StatusCode::UNAVAILABLE, "down");

TEST(RpcRetryTest, RetriesWhileUnreachableWithJitteredDoublingCappedBackoff) {
  const RpcRetry retry(5s, 100ms, 300ms);
  Script c;
  c.script = {kUnavailable, Status(StatusCode::DEADLINE_EXCEEDED, ""), Status(StatusCode::CANCELLED, ""), kUnavailable};
  int failed = -1;
  EXPECT_TRUE(retry.Call("Test", c.Hooks(), 0ms, &failed).ok());
  EXPECT_EQ(c.attempts, 5);
  EXPECT_EQ(failed, 4);
  ASSERT_EQ(c.waits.size(), 4u);
  // 100, 200, 300, 300 ms, each jittered to between half and all of it.
  const std::chrono::milliseconds nominal[] = {100ms, 200ms, 300ms, 300ms};
  for (std::size_t i = 0; i < c.waits.size(); ++i) {
    EXPECT_GE(c.waits[i], nominal[i] / 2) << "wait " << i;
    EXPECT_LE(c.waits[i], nominal[i]) << "wait " << i;
  }
}

TEST(RpcRetryTest, EveryAttemptHasAFreshDeadlineOfTheCallsTimeout) {
  const RpcRetry retry(5s, 1ms, 1ms);
  Script c;
  c.script = {kUnavailable};
  const auto before = std::chrono::system_clock::now();
  ASSERT_TRUE(retry.Call("Test", c.Hooks()).ok());
  ASSERT_EQ(c.deadlines.size(), 2u);
  EXPECT_GE(c.deadlines[0], before + 5s);
  EXPECT_GE(c.deadlines[1], c.deadlines[0]);
  Script once;
  ASSERT_TRUE(retry.Call("Test", once.Hooks(), 2s).ok());
  const auto after = std::chrono::system_clock::now();
  EXPECT_LE(once.deadlines[0], after + 2s) << "the call's own timeout replaces the default";
}

TEST(RpcRetryTest, AnErrorNotWorthRetryingIsReturnedAtOnce) {
  const RpcRetry retry(5s, 1ms, 1ms);
  Script c;
  c.script = {Status(StatusCode::INVALID_ARGUMENT, "bad request")};
  const Status s = retry.Call("Test", c.Hooks());
  EXPECT_EQ(s.error_code(), StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(c.attempts, 1);
  EXPECT_TRUE(c.waits.empty());
}

TEST(RpcRetryTest, AForgottenWorkerRegistersAgainOnceAndRetriesAtOnce) {
  const RpcRetry retry(5s, 1ms, 1ms);
  const Status not_found(StatusCode::NOT_FOUND, "no worker 7");
  Script c;
  c.script = {not_found};
  EXPECT_TRUE(retry.Call("Test", c.Hooks()).ok());
  EXPECT_EQ(c.registrations, 1);
  EXPECT_EQ(c.attempts, 2);
  EXPECT_TRUE(c.waits.empty());
  // NOT_FOUND again right after registering is about something else.
  Script twice;
  twice.script = {not_found, not_found};
  EXPECT_EQ(retry.Call("Test", twice.Hooks()).error_code(), StatusCode::NOT_FOUND);
  EXPECT_EQ(twice.registrations, 1);
  // Without reregister(), NOT_FOUND is an answer like any other.
  Script plain;
  plain.script = {not_found};
  EXPECT_EQ(retry.Call("Test", plain.Hooks(/*reregister=*/false)).error_code(), StatusCode::NOT_FOUND);
  EXPECT_EQ(plain.attempts, 1);
}

TEST(RpcRetryTest, GivingUpReturnsTheLastFailure) {
  const RpcRetry retry(5s, 1ms, 1ms);
  Script c;
  c.script = {kUnavailable, kUnavailable};
  c.give_up_at_wait = true;
  const Status s = retry.Call("Test", c.Hooks());
  EXPECT_EQ(s.error_code(), StatusCode::UNAVAILABLE);
  EXPECT_EQ(s.error_message(), "down");
  EXPECT_EQ(c.attempts, 1);
}

TEST(RpcRetryTest, ErrorBackoffDoublesFromItsStartUpToItsCap) {
  for (int n = 1; n <= 6; ++n) {
    const auto d = ErrorBackoff(n, 100ms, 1000ms);
    const auto nominal = std::min(100ms * (1 << (n - 1)), std::chrono::milliseconds(1000ms));
    EXPECT_GE(d, nominal / 2) << "n = " << n;
    EXPECT_LE(d, nominal) << "n = " << n;
  }
}

}  // namespace
}  // namespace vigil::worker
