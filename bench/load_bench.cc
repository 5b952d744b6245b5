// Load on vigild's read path (the load requirement: "64 concurrent clients polling status
// and results, gRPC and REST mixed, while 4 workers run a sweep: zero failed
// calls"). A load generator, not a Google Benchmark: N client threads, the
// first half over gRPC and the rest over REST, each with its own channel or
// keep-alive connection, loop for a fixed time:
//   every iteration      the sweep's status   (GetSweep, GET /api/v1/sweeps/ID)
//   every --results-every the aggregated analysis
//                         (GetSweepResults, GET /api/v1/sweeps/ID/results)
//   every --list-every   the list of sweeps   (ListSweeps, GET /api/v1/sweeps)
// Every call's latency and outcome is kept; at the end it prints, per API
// and call kind, the count, failures (any non-OK status, non-2xx answer,
// transport error or malformed body; the first few with their messages),
// p50/p90/p99/max latency (client side, failed calls included), calls per
// second and calls per client (a starved client shows as a low minimum).
// Exit status 1 when any call failed, 2 when it could not start.
// Run by bench/load_bench.sh, which starts vigild, submits a sweep and starts
// the workers first.
//   load_bench --server HOST:PORT --http HOST:PORT --sweep ID
//              [--clients 64] [--grpc-clients N] [--duration 30] [--think-ms 0]
// A token, when vigild wants one, comes from --token-file, $VIGIL_TOKEN_FILE
// or $VIGIL_TOKEN (as for every vigil program) and travels as
// `authorization: Bearer TOKEN` in gRPC metadata and the HTTP header.
#include <grpcpp/grpcpp.h>
#include <httplib.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <latch>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "proto/rpc_credentials.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace {

using Clock = std::chrono::steady_clock;

enum Api { kGrpc, kRest, kApis };
enum Kind { kStatus, kResults, kList, kKinds };
const char* const kApiName[] = {"grpc", "rest"};
const char* const kKindName[] = {"status", "results", "list"};

struct Call {
  std::uint32_t us;  // latency
  std::uint8_t kind;
  bool ok;
};

struct Options {
  std::string server = "127.0.0.1:50051";
  std::string http = "127.0.0.1:8080";
  std::int64_t sweep = 1;
  int clients = 64;
  int grpc_clients = -1;  // -1: half
  double duration_s = 30;
  int think_ms = 0;
  int results_every = 10;
  int list_every = 20;
  int deadline_s = 60;
  int max_failures_shown = 10;
  std::string token;
  std::string tls_ca;
};

// What every client thread shares: the first failures' messages, and a
// flag that ends the run.
class Shared {
 public:
  explicit Shared(int keep) : keep_(keep) {}
  void Fail(Api api, Kind kind, double at_s, const std::string& what) {
    std::lock_guard l(mu_);
    if (static_cast<int>(shown_.size()) < keep_) {
      char head[96];
      std::snprintf(head, sizeof head, "t=%.2fs %s %s: ", at_s, kApiName[api], kKindName[kind]);
      shown_.push_back(head + what.substr(0, 300));
    }
  }
  std::vector<std::string> shown() {
    std::lock_guard l(mu_);
    return shown_;
  }
  std::atomic<bool> stop{false};
  Clock::time_point t0;

 private:
  std::mutex mu_;
  int keep_;
  std::vector<std::string> shown_;
};

// One client. Its calls, kept in order, are merged by main at the end.
class Client {
 public:
  virtual ~Client() = default;
  virtual bool Connect(std::string& error) = 0;
  // One call; on failure `error` says why.
  virtual bool Do(Kind kind, std::string& error) = 0;
  virtual Api api() const = 0;
  std::vector<Call> calls;
};

class GrpcClient : public Client {
 public:
  GrpcClient(const Options& o, std::shared_ptr<grpc::ChannelCredentials> creds) : o_(o) {
    grpc::ChannelArguments args;
    // Its own connection, not one shared with the other clients' channels.
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    args.SetMaxReceiveMessageSize(64 << 20);
    channel_ = grpc::CreateCustomChannel(o.server, creds, args);
    stub_ = vigil::v1::SweepService::NewStub(channel_);
  }
  Api api() const override { return kGrpc; }

  bool Connect(std::string& error) override {
    if (!channel_->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10))) {
      error = "gRPC channel to " + o_.server + " did not connect within 10 s";
      return false;
    }
    return true;
  }

  bool Do(Kind kind, std::string& error) override {
    grpc::ClientContext ctx;
    ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(o_.deadline_s));
    if (!o_.token.empty()) ctx.AddMetadata("authorization", vigil::BearerValue(o_.token));
    grpc::Status st;
    switch (kind) {
      case kStatus: {
        vigil::v1::GetSweepRequest req;
        req.set_id(o_.sweep);
        vigil::v1::GetSweepResponse resp;
        st = stub_->GetSweep(&ctx, req, &resp);
        if (st.ok() && resp.sweep().id() != o_.sweep) {
          error = "GetSweep answered sweep " + std::to_string(resp.sweep().id());
          return false;
        }
        break;
      }
      case kResults: {
        vigil::v1::GetSweepResultsRequest req;
        req.set_id(o_.sweep);
        vigil::v1::GetSweepResultsResponse resp;
        st = stub_->GetSweepResults(&ctx, req, &resp);
        break;
      }
      case kList: {
        vigil::v1::ListSweepsRequest req;
        vigil::v1::ListSweepsResponse resp;
        st = stub_->ListSweeps(&ctx, req, &resp);
        if (st.ok() && resp.sweeps_size() == 0) {
          error = "ListSweeps answered no sweeps";
          return false;
        }
        break;
      }
      default: break;
    }
    if (!st.ok()) {
      error = "status " + std::to_string(st.error_code()) + ": " + st.error_message();
      return false;
    }
    return true;
  }

 private:
  const Options& o_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<vigil::v1::SweepService::Stub> stub_;
};

class RestClient : public Client {
 public:
  explicit RestClient(const Options& o) : o_(o) {
    const auto colon = o.http.rfind(':');
    host_ = o.http.substr(0, colon);
    port_ = std::stoi(o.http.substr(colon + 1));
    http_ = std::make_unique<httplib::Client>(host_, port_);
    http_->set_keep_alive(true);
    http_->set_tcp_nodelay(true);  // as curl and Python's clients do: the request goes out at once
    http_->set_connection_timeout(10, 0);
    http_->set_read_timeout(o.deadline_s, 0);
    http_->set_write_timeout(o.deadline_s, 0);
    if (!o.token.empty()) http_->set_default_headers({{"Authorization", vigil::BearerValue(o.token)}});
    const std::string id = std::to_string(o.sweep);
    status_path_ = "/api/v1/sweeps/" + id;
    results_path_ = "/api/v1/sweeps/" + id + "/results";
  }
  Api api() const override { return kRest; }

  bool Connect(std::string& error) override {
    // /healthz opens the keep-alive connection the calls then reuse.
    auto r = http_->Get("/healthz");
    if (!r || r->status != 200) {
      error = "REST " + o_.http + "/healthz: " + (r ? "HTTP " + std::to_string(r->status) : httplib::to_string(r.error()));
      return false;
    }
    return true;
  }

  bool Do(Kind kind, std::string& error) override {
    const std::string& path = kind == kStatus ? status_path_ : kind == kResults ? results_path_ : list_path_;
    auto r = http_->Get(path);
    if (!r) {
      error = "GET " + path + ": transport error: " + httplib::to_string(r.error());
      return false;
    }
    if (r->status < 200 || r->status > 299) {
      error = "GET " + path + ": HTTP " + std::to_string(r->status) + ": " + r->body.substr(0, 200);
      return false;
    }
    // The body is what the route promises (cheaply checked for the big
    // results report).
    if (kind == kResults) {
      if (r->body.rfind("{\"", 0) != 0 || r->body.find("\"trials\"") == std::string::npos) {
        error = "GET " + path + ": body is not a results report: " + r->body.substr(0, 200);
        return false;
      }
      return true;
    }
    const auto j = nlohmann::json::parse(r->body, nullptr, false);
    const bool good = kind == kStatus ? j.is_object() && j.contains("sweep") && j["sweep"].value("id", -1) == o_.sweep
                                      : j.is_object() && j.contains("sweeps") && !j["sweeps"].empty();
    if (!good) {
      error = "GET " + path + ": unexpected body: " + r->body.substr(0, 200);
      return false;
    }
    return true;
  }

 private:
  const Options& o_;
  std::string host_;
  int port_ = 0;
  std::unique_ptr<httplib::Client> http_;
  std::string status_path_, results_path_, list_path_ = "/api/v1/sweeps";
};

void Run(Client& c, int index, const Options& o, Shared& shared, std::latch& start) {
  start.arrive_and_wait();
  // Threads start at different points of the cycle so that the dear
  // results calls do not all arrive together.
  for (long long i = index; !shared.stop.load(std::memory_order_relaxed); ++i) {
    Kind kinds[3];
    int n = 0;
    kinds[n++] = kStatus;
    if (o.results_every > 0 && i % o.results_every == 0) kinds[n++] = kResults;
    if (o.list_every > 0 && i % o.list_every == 0) kinds[n++] = kList;
    for (int k = 0; k < n && !shared.stop.load(std::memory_order_relaxed); ++k) {
      std::string error;
      const auto t = Clock::now();
      const bool ok = c.Do(kinds[k], error);
      const auto t1 = Clock::now();
      const auto us = std::chrono::duration_cast<std::chrono::microseconds>(t1 - t).count();
      c.calls.push_back({static_cast<std::uint32_t>(std::min<long long>(us, UINT32_MAX)),
                         static_cast<std::uint8_t>(kinds[k]), ok});
      if (!ok) shared.Fail(c.api(), kinds[k], std::chrono::duration<double>(t - shared.t0).count(), error);
    }
    if (o.think_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(o.think_ms));
  }
}

double Pct(const std::vector<std::uint32_t>& sorted, double p) {
  if (sorted.empty()) return 0;
  // Nearest rank.
  std::size_t r = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(sorted.size())));
  r = std::clamp<std::size_t>(r, 1, sorted.size());
  return sorted[r - 1] / 1000.0;
}

// The sweep's done count and state, through gRPC, outside the measurement.
bool Progress(const Options& o, std::shared_ptr<grpc::ChannelCredentials> creds, vigil::v1::Sweep& out) {
  auto stub = vigil::v1::SweepService::NewStub(grpc::CreateChannel(o.server, creds));
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(o.deadline_s));
  if (!o.token.empty()) ctx.AddMetadata("authorization", vigil::BearerValue(o.token));
  vigil::v1::GetSweepRequest req;
  req.set_id(o.sweep);
  vigil::v1::GetSweepResponse resp;
  grpc::Status st = stub->GetSweep(&ctx, req, &resp);
  if (!st.ok()) {
    std::fprintf(stderr, "load_bench: GetSweep %lld: %s\n", static_cast<long long>(o.sweep), st.error_message().c_str());
    return false;
  }
  out = resp.sweep();
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  std::string token_file;
  CLI::App app{"load_bench — many clients polling vigild's status and results over gRPC and REST"};
  app.option_defaults()->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);  // a later flag wins
  app.add_option("--server", o.server, "vigild gRPC address HOST:PORT")->capture_default_str();
  app.add_option("--http", o.http, "vigild REST address HOST:PORT")->capture_default_str();
  app.add_option("--sweep", o.sweep, "Sweep to poll")->capture_default_str();
  app.add_option("--clients", o.clients, "Client threads, each with its own connection")
      ->check(CLI::Range(1, 4096))
      ->capture_default_str();
  app.add_option("--grpc-clients", o.grpc_clients, "How many of them use gRPC (default: half; the rest REST)")
      ->check(CLI::Range(0, 4096));
  app.add_option("--duration", o.duration_s, "Seconds to run")->check(CLI::Range(0.1, 86400.0))->capture_default_str();
  app.add_option("--think-ms", o.think_ms, "Pause after each iteration")->check(CLI::Range(0, 60000))->capture_default_str();
  app.add_option("--results-every", o.results_every, "A results call every N iterations (0: none)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--list-every", o.list_every, "A ListSweeps call every N iterations (0: none)")
      ->check(CLI::Range(0, 1000000))
      ->capture_default_str();
  app.add_option("--deadline", o.deadline_s, "Per-call deadline / HTTP read timeout, seconds")
      ->check(CLI::Range(1, 3600))
      ->capture_default_str();
  app.add_option("--show-failures", o.max_failures_shown, "Failures printed with their messages")->capture_default_str();
  app.add_option("--token-file", token_file, "File holding vigild's token (else $VIGIL_TOKEN_FILE, $VIGIL_TOKEN)");
  app.add_option("--tls-ca", o.tls_ca, "PEM CA certificate: gRPC over TLS (else $VIGIL_TLS_CA); REST stays plain HTTP");
  CLI11_PARSE(app, argc, argv);
  if (o.grpc_clients < 0) o.grpc_clients = o.clients / 2;
  if (o.grpc_clients > o.clients) {
    std::fprintf(stderr, "load_bench: --grpc-clients %d exceeds --clients %d\n", o.grpc_clients, o.clients);
    return 2;
  }
  auto token = vigil::LoadToken(token_file);
  if (!token.ok()) {
    std::fprintf(stderr, "load_bench: %s\n", token.status().message().c_str());
    return 2;
  }
  o.token = token.value();
  auto creds = vigil::ClientChannelCredentials(o.tls_ca);
  if (!creds.ok()) {
    std::fprintf(stderr, "load_bench: %s\n", creds.status().message().c_str());
    return 2;
  }

  std::vector<std::unique_ptr<Client>> clients;
  for (int i = 0; i < o.clients; ++i) {
    if (i < o.grpc_clients) {
      clients.push_back(std::make_unique<GrpcClient>(o, creds.value()));
    } else {
      clients.push_back(std::make_unique<RestClient>(o));
    }
  }
  for (auto& c : clients) {
    std::string error;
    if (!c->Connect(error)) {
      std::fprintf(stderr, "load_bench: %s\n", error.c_str());
      return 2;
    }
  }
  vigil::v1::Sweep before, after;
  if (!Progress(o, creds.value(), before)) return 2;

  Shared shared(o.max_failures_shown);
  std::latch start(o.clients + 1);
  std::vector<std::thread> threads;
  for (int i = 0; i < o.clients; ++i) {
    threads.emplace_back(Run, std::ref(*clients[i]), i, std::cref(o), std::ref(shared), std::ref(start));
  }
  shared.t0 = Clock::now();
  start.arrive_and_wait();
  std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
  shared.stop = true;
  const auto t_stop = Clock::now();
  for (auto& t : threads) t.join();
  const double wall = std::chrono::duration<double>(Clock::now() - shared.t0).count();
  const double window = std::chrono::duration<double>(t_stop - shared.t0).count();
  const bool have_after = Progress(o, creds.value(), after);

  std::printf("load_bench: %d clients (%d gRPC, %d REST) on sweep %lld for %.1f s (%.1f s with the last calls), "
              "think %d ms, results every %d, list every %d iterations\n",
              o.clients, o.grpc_clients, o.clients - o.grpc_clients, static_cast<long long>(o.sweep), window, wall,
              o.think_ms, o.results_every, o.list_every);
  std::printf("%-5s %-8s %9s %7s %9s %9s %9s %9s %9s %9s\n", "api", "call", "calls", "failed", "calls/s", "p50 ms",
              "p90 ms", "p99 ms", "max ms", "mean ms");
  long long failed_all = 0, calls_all = 0;
  auto row = [&](const char* api, const char* kind, std::vector<std::uint32_t> v, long long failed) {
    std::sort(v.begin(), v.end());
    double sum = 0;
    for (auto x : v) sum += x;
    std::printf("%-5s %-8s %9zu %7lld %9.1f %9.2f %9.2f %9.2f %9.2f %9.2f\n", api, kind, v.size(), failed,
                v.size() / wall, Pct(v, 50), Pct(v, 90), Pct(v, 99), v.empty() ? 0.0 : v.back() / 1000.0,
                v.empty() ? 0.0 : sum / v.size() / 1000.0);
  };
  std::vector<std::uint32_t> status_both;
  long long status_both_failed = 0;
  for (int a = 0; a < kApis; ++a) {
    for (int k = 0; k < kKinds; ++k) {
      std::vector<std::uint32_t> v;
      long long failed = 0;
      for (auto& c : clients) {
        if (c->api() != a) continue;
        for (const Call& call : c->calls) {
          if (call.kind != k) continue;
          v.push_back(call.us);
          failed += !call.ok;
        }
      }
      if (v.empty() && (a == kGrpc ? o.grpc_clients : o.clients - o.grpc_clients) == 0) continue;
      calls_all += static_cast<long long>(v.size());
      failed_all += failed;
      if (k == kStatus) {
        status_both.insert(status_both.end(), v.begin(), v.end());
        status_both_failed += failed;
      }
      row(kApiName[a], kKindName[k], std::move(v), failed);
    }
  }
  row("both", "status", std::move(status_both), status_both_failed);
  std::printf("all calls: %lld, failed: %lld, %.0f calls/s\n", calls_all, failed_all, calls_all / wall);
  // Fairness: a client that got (almost) nothing done was starved.
  for (int a = 0; a < kApis; ++a) {
    std::size_t lo = SIZE_MAX, hi = 0;
    for (auto& c : clients) {
      if (c->api() != a) continue;
      lo = std::min(lo, c->calls.size());
      hi = std::max(hi, c->calls.size());
    }
    if (hi > 0 || lo != SIZE_MAX) std::printf("calls per %s client: min %zu, max %zu\n", kApiName[a], lo, hi);
  }
  if (have_after) {
    const long long done = after.done() + after.failed() - before.done() - before.failed();
    std::printf("sweep %lld meanwhile: %lld trials finished (%.1f/s), %lld of %lld done, %lld failed, state %s\n",
                static_cast<long long>(o.sweep), done, done / window, static_cast<long long>(after.done()),
                static_cast<long long>(after.total()), static_cast<long long>(after.failed()),
                vigil::v1::SweepState_Name(after.state()).c_str());
    if (after.state() != vigil::v1::SWEEP_STATE_RUNNING && after.state() != vigil::v1::SWEEP_STATE_QUEUED) {
      std::printf("warning: the sweep was no longer running at the end; the workers were idle for part of the run\n");
    }
    if (done == 0) std::printf("warning: no trial finished during the run; were the workers running?\n");
  }
  if (failed_all > 0) {
    std::printf("failures (first %d):\n", o.max_failures_shown);
    for (const std::string& f : shared.shown()) std::printf("  %s\n", f.c_str());
  }
  return failed_all > 0 ? 1 : 0;
}
