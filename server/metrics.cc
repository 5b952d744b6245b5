#include "server/metrics.h"

#include <cstdio>

#include "proto/api_json.h"

namespace vigil::server {
namespace {

const char* const kApiNames[2] = {"grpc", "rest"};

int CodeIndex(grpc::StatusCode code) {
  const int c = static_cast<int>(code);
  return c >= 0 && c < Metrics::kCodes ? c : static_cast<int>(grpc::StatusCode::UNKNOWN);
}

class CallCounter final : public grpc::experimental::Interceptor {
 public:
  explicit CallCounter(Metrics& m) : m_(m) {}
  void Intercept(grpc::experimental::InterceptorBatchMethods* methods) override {
    if (methods->QueryInterceptionHookPoint(grpc::experimental::InterceptionHookPoints::PRE_SEND_STATUS)) {
      m_.CountCall(Api::kGrpc, methods->GetSendStatus().error_code());
    }
    methods->Proceed();
  }

 private:
  Metrics& m_;
};

class CallCounterFactoryImpl final : public grpc::experimental::ServerInterceptorFactoryInterface {
 public:
  explicit CallCounterFactoryImpl(Metrics& m) : m_(m) {}
  grpc::experimental::Interceptor* CreateServerInterceptor(grpc::experimental::ServerRpcInfo*) override {
    return new CallCounter(m_);
  }

 private:
  Metrics& m_;
};

}  // namespace

bool Metrics::IsRejection(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::NOT_FOUND:
    case grpc::StatusCode::ALREADY_EXISTS:
    case grpc::StatusCode::PERMISSION_DENIED:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::OUT_OF_RANGE:
    case grpc::StatusCode::UNIMPLEMENTED:
    case grpc::StatusCode::UNAUTHENTICATED:
      return true;
    default:
      return false;
  }
}

void Metrics::CountCall(Api api, grpc::StatusCode code) {
  calls_[static_cast<int>(api)][CodeIndex(code)].fetch_add(1, std::memory_order_relaxed);
}

void Metrics::CountStored(std::int64_t n, std::int64_t now_ms) {
  if (n <= 0) return;
  stored_.fetch_add(n, std::memory_order_relaxed);
  const std::int64_t sec = now_ms / 1000;
  Bucket& b = buckets_[static_cast<std::size_t>(sec % 16)];
  std::int64_t held = b.second.load();
  // The first writer of a new second resets the bucket; a racing writer of
  // the same second may lose its count to the reset, which a rate shown to
  // people can bear.
  if (held != sec && b.second.compare_exchange_strong(held, sec)) b.count.store(0);
  b.count.fetch_add(n, std::memory_order_relaxed);
}

double Metrics::TrialsPerSecond(std::int64_t now_ms) const {
  const std::int64_t now_sec = now_ms / 1000;
  std::int64_t sum = 0;
  for (std::int64_t sec = now_sec - 10; sec < now_sec; ++sec) {
    const Bucket& b = buckets_[static_cast<std::size_t>(sec % 16)];
    if (b.second.load() == sec) sum += b.count.load();
  }
  return static_cast<double>(sum) / 10.0;
}

std::int64_t Metrics::calls(Api api, grpc::StatusCode code) const {
  return calls_[static_cast<int>(api)][CodeIndex(code)].load();
}

std::int64_t Metrics::rejected(Api api) const {
  std::int64_t n = 0;
  for (int c = 0; c < kCodes; ++c) {
    if (IsRejection(static_cast<grpc::StatusCode>(c))) n += calls_[static_cast<int>(api)][c].load();
  }
  return n;
}

std::string Metrics::Render(const ExperimentStore::Totals& t, const StoreStats& store, std::int64_t now_ms) const {
  std::string out;
  char line[256];
  auto put = [&](const char* fmt, auto... args) {
    std::snprintf(line, sizeof line, fmt, args...);
    out += line;
  };
  out += "# HELP vigil_trials Trials of every sweep by state.\n# TYPE vigil_trials gauge\n";
  put("vigil_trials{state=\"queued\"} %lld\n", static_cast<long long>(t.queued));
  put("vigil_trials{state=\"leased\"} %lld\n", static_cast<long long>(t.leased));
  put("vigil_trials{state=\"done\"} %lld\n", static_cast<long long>(t.done));
  put("vigil_trials{state=\"failed\"} %lld\n", static_cast<long long>(t.failed));
  out += "# HELP vigil_trials_per_second Results stored per second over the last 10 s.\n"
         "# TYPE vigil_trials_per_second gauge\n";
  put("vigil_trials_per_second %.1f\n", TrialsPerSecond(now_ms));
  out += "# HELP vigil_results_stored_total Results stored since vigild started.\n"
         "# TYPE vigil_results_stored_total counter\n";
  put("vigil_results_stored_total %lld\n", static_cast<long long>(stored_.load()));
  out += "# HELP vigil_workers_connected Workers heard from within the last lease period.\n"
         "# TYPE vigil_workers_connected gauge\n";
  put("vigil_workers_connected %lld\n", static_cast<long long>(t.workers_seen));
  out += "# HELP vigil_workers_unhealthy Of those, workers with an environment error since their last stored result.\n"
         "# TYPE vigil_workers_unhealthy gauge\n";
  put("vigil_workers_unhealthy %lld\n", static_cast<long long>(t.workers_unhealthy));
  out += "# HELP vigil_worker_errors_total Environment errors workers reported (a map they cannot get, no memory, "
         "...) and results refused for their map hash; never charged to the trials.\n"
         "# TYPE vigil_worker_errors_total counter\n";
  put("vigil_worker_errors_total %lld\n", static_cast<long long>(store.worker_errors));
  out += "# HELP vigil_expired_leases_total Leases that ran out and went back to the queue (or failed their trial).\n"
         "# TYPE vigil_expired_leases_total counter\n";
  put("vigil_expired_leases_total %lld\n", static_cast<long long>(store.expired_leases));
  out += "# HELP vigil_duplicate_reports_total Results reported for trials already done, ignored.\n"
         "# TYPE vigil_duplicate_reports_total counter\n";
  put("vigil_duplicate_reports_total %lld\n", static_cast<long long>(store.duplicate_reports));
  out += "# HELP vigil_rejected_requests_total Calls refused for the caller's fault (bad input, token, unknown id, "
         "limits).\n# TYPE vigil_rejected_requests_total counter\n";
  for (int a = 0; a < 2; ++a) {
    put("vigil_rejected_requests_total{api=\"%s\"} %lld\n", kApiNames[a],
        static_cast<long long>(rejected(static_cast<Api>(a))));
  }
  out += "# HELP vigil_requests_total Finished calls by API and status code.\n# TYPE vigil_requests_total counter\n";
  for (int a = 0; a < 2; ++a) {
    for (int c = 0; c < kCodes; ++c) {
      const std::int64_t n = calls_[a][c].load();
      if (n > 0) put("vigil_requests_total{api=\"%s\",code=\"%s\"} %lld\n", kApiNames[a],
                     StatusCodeName(static_cast<grpc::StatusCode>(c)),
                     static_cast<long long>(n));
    }
  }
  out += "# HELP vigil_open_streams Live streams open now (progress and telemetry watches, following results).\n"
         "# TYPE vigil_open_streams gauge\n";
  for (int a = 0; a < 2; ++a) {
    put("vigil_open_streams{api=\"%s\"} %lld\n", kApiNames[a], static_cast<long long>(open_streams_[a].load()));
  }
  out += "# HELP vigil_telemetry_watchers Telemetry watchers subscribed now.\n# TYPE vigil_telemetry_watchers gauge\n";
  put("vigil_telemetry_watchers %lld\n", static_cast<long long>(watchers_.load()));
  out += "# HELP vigil_report_cache_bytes Bytes of computed analyses kept (--report-cache-bytes).\n"
         "# TYPE vigil_report_cache_bytes gauge\n";
  put("vigil_report_cache_bytes %lld\n", static_cast<long long>(report_cache_bytes_.load()));
  out += "# HELP vigil_replay_worlds Worlds (map, source, signal model) built for replays and kept.\n"
         "# TYPE vigil_replay_worlds gauge\n";
  put("vigil_replay_worlds %lld\n", static_cast<long long>(replay_worlds_.load()));
  out += "# HELP vigil_replays_running Replays (a done trial re-run inside vigild) computing now.\n"
         "# TYPE vigil_replays_running gauge\n";
  put("vigil_replays_running %lld\n", static_cast<long long>(replays_.load()));
  out += "# HELP vigil_replays_abandoned_total Replays stopped midway because their client went away.\n"
         "# TYPE vigil_replays_abandoned_total counter\n";
  put("vigil_replays_abandoned_total %lld\n", static_cast<long long>(abandoned_replays_.load()));
  out += "# HELP vigil_table_cache_bytes Bytes of built trial tables kept (--table-cache-bytes).\n"
         "# TYPE vigil_table_cache_bytes gauge\n";
  put("vigil_table_cache_bytes %lld\n", static_cast<long long>(table_cache_bytes_.load()));
  return out;
}

std::unique_ptr<grpc::experimental::ServerInterceptorFactoryInterface> CallCounterFactory(Metrics& metrics) {
  return std::make_unique<CallCounterFactoryImpl>(metrics);
}

}  // namespace vigil::server
