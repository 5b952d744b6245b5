// Metrics: the counters behind vigild's /metrics page (Prometheus text
// format), kept in atomics so that counting a call costs no lock.
//
// Calls are counted per API (gRPC, REST) and status code as they finish:
// gRPC calls by a server interceptor (every method, health and reflection
// included), REST calls by the HTTP layer. "Rejected" are the calls that
// failed through the caller's fault — bad input, no or a wrong token,
// unknown ids, requests over a limit — as opposed to the server's own.
// Gauges (trials by state, connected workers) are read from the store when
// the page is rendered.
#pragma once

#include <grpcpp/grpcpp.h>
#include <grpcpp/support/server_interceptor.h>

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "db/experiment_store.h"

namespace vigil::server {

enum class Api { kGrpc = 0, kRest = 1 };

class Metrics {
 public:
  static constexpr int kCodes = 17;  // gRPC status codes 0..16

  void CountCall(Api api, grpc::StatusCode code);
  // Results newly stored (not duplicates), at time now_ms.
  void CountStored(std::int64_t n, std::int64_t now_ms);

  // Gauges kept by their owners as they change: open live streams per
  // API, telemetry watchers, the report cache's bytes.
  void AddOpenStreams(Api api, int delta) { open_streams_[static_cast<int>(api)] += delta; }
  void AddWatchers(int delta) { watchers_ += delta; }
  void SetReportCacheBytes(std::int64_t bytes) { report_cache_bytes_ = bytes; }
  void SetReplayWorlds(std::int64_t n) { replay_worlds_ = n; }
  // Replays computing now, and those stopped because their client went.
  void AddReplays(int delta) { replays_ += delta; }
  void CountAbandonedReplay() { abandoned_replays_.fetch_add(1, std::memory_order_relaxed); }
  std::int64_t replays() const { return replays_.load(); }
  void SetTableCacheBytes(std::int64_t bytes) { table_cache_bytes_ = bytes; }
  std::int64_t open_streams(Api api) const { return open_streams_[static_cast<int>(api)]; }

  // Stored results per second over the 10 whole seconds before now_ms.
  double TrialsPerSecond(std::int64_t now_ms) const;
  std::int64_t calls(Api api, grpc::StatusCode code) const;
  std::int64_t rejected(Api api) const;

  // The whole page. `totals` comes from ExperimentStore::CountTotals.
  std::string Render(const ExperimentStore::Totals& totals, const StoreStats& store, std::int64_t now_ms) const;

  // Whether a call that ended with `code` counts as rejected.
  static bool IsRejection(grpc::StatusCode code);

 private:
  std::array<std::array<std::atomic<std::int64_t>, kCodes>, 2> calls_{};
  std::atomic<std::int64_t> stored_{0};
  std::array<std::atomic<std::int64_t>, 2> open_streams_{};
  std::atomic<std::int64_t> watchers_{0};
  std::atomic<std::int64_t> report_cache_bytes_{0};
  std::atomic<std::int64_t> replay_worlds_{0};
  std::atomic<std::int64_t> replays_{0};
  std::atomic<std::int64_t> abandoned_replays_{0};
  std::atomic<std::int64_t> table_cache_bytes_{0};
  // Stored results per second, a ring of 16 one-second buckets; each bucket
  // remembers which second it holds so a stale one reads as zero.
  struct Bucket {
    std::atomic<std::int64_t> second{-1};
    std::atomic<std::int64_t> count{0};
  };
  std::array<Bucket, 16> buckets_{};
};

// A gRPC server interceptor factory that counts every finished call.
std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> CallCounterFactory(Metrics& metrics);

}  // namespace vigil::server
