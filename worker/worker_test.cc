// worker_tests: the Worker against an in-process fake WorkerService on an
// ephemeral port on 127.0.0.1 — the real gRPC stack, no vigild.
//
// Tests name their trials (kSweep, index) with parameters of their own. On
// the wire each is the one trial of a range of a sweep of its own (sweep
// kWireSweep + index, one configuration repeated index + 1 times, so that
// the trial is the sweep's trial `index`), planned by the worker as vigild
// plans it; the fake records everything under the test's names.
#include "worker/worker.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <future>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <functional>
#include <thread>
#include <vector>

#include "catalog/map_catalog.h"
#include "core/map_file_set.h"
#include "core/sweep_spec.h"
#include "core/trial.h"
#include "proto/trial_result_proto.h"
#include "core/world_cache.h"
#include "vigil/v1/vigil.grpc.pb.h"
#include "worker/telemetry_stream.h"

namespace vigil::worker {
namespace {

using namespace std::chrono_literals;
using Key = std::pair<std::int64_t, std::int64_t>;
using Params = std::map<std::string, std::string>;
constexpr std::int64_t kSweep = 7;
constexpr std::int64_t kWireSweep = 1000;  // and up: the sweep of one test trial

// A trial as a test describes it.
struct TestTrial {
  std::int64_t index = 0;
  Params params;
  int attempt = 1;
  bool send_telemetry = false;
};

// The test's name of a trial the worker names on the wire.
Key ToTest(std::int64_t sweep_id, std::int64_t index) {
  return {sweep_id >= kWireSweep ? kSweep : sweep_id, index};
}

std::vector<std::string> MapPath() { return MapCatalog::StandardSearchPath({VIGIL_SHARED_MAPS_DIR}); }

// A parameter's text as a spec's JSON value: a number or a boolean if it
// reads as one, else the text.
nlohmann::json SpecValue(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_discarded() && (j.is_number() || j.is_boolean())) return j;
  return text;
}

// A test trial's sweep as vigild would send its plan, and the trial as
// that plan decodes it.
struct WirePlan {
  v1::SweepPlanSource source;
  SweepTrial trial;
};
// The map's first source, as a trial without one runs on. Looked up once per
// map: the fake server plans every trial it hands out inside ClaimTrials, and
// a map loaded per trial would outlast the claim's deadline under TSan.
std::string FirstSource(const std::string& map) {
  static std::mutex mu;
  static std::map<std::string, std::string> first;
  std::lock_guard lock(mu);
  auto it = first.find(map);
  if (it == first.end()) {
    static const MapCatalog catalog(MapPath());
    auto bundle = catalog.Load(map);
    it = first.emplace(map, bundle.ok() && !bundle.value()->sources().empty() ? bundle.value()->sources().front().name
                                                                               : "open").first;
  }
  return it->second;
}

WirePlan PlanOf(std::int64_t index, const Params& params) {
  std::string map = "office", source;
  int n = 6, k = 0;
  std::uint64_t base_seed = 0;
  nlohmann::json fixed = nlohmann::json::object();
  for (const auto& [key, value] : params) {
    if (key == "map") {
      map = value;
    } else if (key == "n") {
      n = std::stoi(value);
    } else if (key == "k") {
      k = std::stoi(value);
    } else if (key == "source") {
      source = value;
    } else if (key == "seed") {
      base_seed = std::stoull(value);
    } else {
      fixed[key] = SpecValue(value);
    }
  }
  if (source.empty()) source = FirstSource(map);
  const nlohmann::json spec = {{"name", "test trial"},
                               {"base_seed", base_seed},
                               {"repeats", index + 1},
                               {"maps", {{{"map", map}, {"n", {n}}, {"sources", {source}}}}},
                               {"grid", {{"k", {k}}}},
                               {"fixed", fixed}};
  WirePlan w;
  w.source.set_spec_json(spec.dump());
  w.source.set_total(index + 1);
  (*w.source.mutable_map_sources())[map].add_names(source);
  const MapSourcesLookup lookup = [&](const std::string& m) -> std::optional<std::vector<std::string>> {
    if (m != map) return std::nullopt;
    return std::vector<std::string>{source};
  };
  auto parsed = ParseSweepSpec(w.source.spec_json(), lookup);
  EXPECT_TRUE(parsed.ok()) << parsed.status().message() << "\n" << w.source.spec_json();
  if (!parsed.ok()) return w;
  const SweepPlan plan(std::move(parsed).value());
  EXPECT_EQ(plan.size(), static_cast<std::uint64_t>(index + 1));
  w.trial = plan.Trial(static_cast<std::uint64_t>(index));
  return w;
}

// ---------------------------------------------------------------- the fake

// What the fake server knows and saw; it outlives a server "restart".
struct FakeState {
  std::mutex mu;
  std::condition_variable cv;
  // Configuration.
  std::deque<TestTrial> pending;  // handed out in order, each as a range of its own sweep
  std::int64_t heartbeat_ms = 10;
  std::set<Key> lose;   // reported lost whenever a heartbeat holds them
  std::set<Key> watch;  // reported watched whenever a heartbeat holds them
  // State and records.
  std::set<std::int64_t> workers;  // registered ids
  std::int64_t next_worker_id = 100;
  std::map<Key, std::vector<v1::TrialResult>> results;
  std::map<Key, std::vector<std::string>> failures;
  std::vector<Key> released;
  std::vector<std::int64_t> left;  // ReleaseTrials' leaving, by worker id
  std::map<Key, std::vector<v1::TelemetryFrame>> frames;
  std::set<Key> lost_sent, watched_sent;
  std::map<Key, std::set<int>> held_attempts;  // the attempts heartbeats held
  int registrations = 0, claims = 0, heartbeats = 0, reports = 0;
  // Maps: the hashes claims carry, and the fake MapService's copy.
  std::map<std::string, std::string> map_sha256;       // sent with every claim
  std::unique_ptr<MapCatalog> map_files;                // what GetMapBundle serves (null: NOT_FOUND)
  grpc::StatusCode map_error = grpc::StatusCode::OK;    // else GetMapBundle fails with this
  int map_fetches = 0;
  std::vector<std::string> release_errors;              // ReleaseTrials' worker_error, in order
  std::vector<std::chrono::steady_clock::time_point> claim_times, release_times;
  std::int64_t pause_ms = 0;  // > 0: every claim is refused as paused, for this long
  int largest_report = 0;  // results + failures in one ReportResults
  std::vector<int> claim_sizes;  // max_trials of every claim, in order
  // Ranges of sweeps the test plans itself (kSweep): handed out one per
  // claim, before `pending`, with the plan of their sweep unless the claim
  // lists it as planned.
  std::deque<v1::TrialRange> pending_ranges;
  std::map<std::int64_t, v1::SweepPlanSource> plans;
  std::vector<v1::WorkerProtocol> protocols;           // protocol_version of every registration
  std::vector<std::set<std::int64_t>> claim_planned;   // planned_sweeps of every claim
  std::map<std::int64_t, int> plans_sent;              // sweep -> how many times its plan went out

  std::size_t Finished() const {  // trials with a result or a failure
    std::set<Key> keys;
    for (const auto& [k, v] : results) keys.insert(k);
    for (const auto& [k, v] : failures) keys.insert(k);
    return keys.size();
  }
  template <typename Pred>
  bool WaitFor(Pred pred, std::chrono::milliseconds timeout = 30s) {
    std::unique_lock lock(mu);
    return cv.wait_for(lock, timeout, pred);
  }
};

// Polls `pred` (state of the worker itself, which has no condition variable
// for tests) until it holds; false after `timeout`.
template <typename Pred>
bool Eventually(Pred pred, std::chrono::milliseconds timeout = 30s) {
  for (auto end = std::chrono::steady_clock::now() + timeout; !pred();) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

class FakeWorkerService final : public v1::WorkerService::Service {
 public:
  explicit FakeWorkerService(std::shared_ptr<FakeState> s) : s_(std::move(s)) {}

  grpc::Status RegisterWorker(grpc::ServerContext*, const v1::RegisterWorkerRequest* req,
                              v1::RegisterWorkerResponse* resp) override {
    std::lock_guard lock(s_->mu);
    const std::int64_t id = s_->next_worker_id++;
    s_->workers.insert(id);
    ++s_->registrations;
    s_->protocols.push_back(req->protocol_version());
    resp->set_worker_id(id);
    resp->set_lease_ms(30'000);
    resp->set_heartbeat_ms(s_->heartbeat_ms);
    s_->cv.notify_all();
    return grpc::Status::OK;
  }

  grpc::Status ClaimTrials(grpc::ServerContext*, const v1::ClaimTrialsRequest* req,
                           v1::ClaimTrialsResponse* resp) override {
    std::lock_guard lock(s_->mu);
    if (!s_->workers.count(req->worker_id())) return Unknown(req->worker_id());
    ++s_->claims;
    s_->claim_sizes.push_back(req->max_trials());
    s_->claim_times.push_back(std::chrono::steady_clock::now());
    for (const auto& [map, sha] : s_->map_sha256) (*resp->mutable_map_sha256())[map] = sha;
    if (s_->pause_ms > 0) {
      resp->set_paused_reason("worker paused by the test");
      resp->set_retry_after_ms(s_->pause_ms);
      s_->cv.notify_all();
      return grpc::Status::OK;
    }
    s_->claim_planned.emplace_back(req->planned_sweeps().begin(), req->planned_sweeps().end());
    if (!s_->pending_ranges.empty()) {
      const v1::TrialRange r = s_->pending_ranges.front();
      s_->pending_ranges.pop_front();
      *resp->add_ranges() = r;
      if (!s_->claim_planned.back().count(r.sweep_id()) && s_->plans.count(r.sweep_id())) {
        (*resp->mutable_plans())[r.sweep_id()] = s_->plans[r.sweep_id()];
        ++s_->plans_sent[r.sweep_id()];
      }
      s_->cv.notify_all();
      return grpc::Status::OK;
    }
    for (int i = 0; i < req->max_trials() && !s_->pending.empty(); ++i) {
      const TestTrial t = s_->pending.front();
      s_->pending.pop_front();
      const std::int64_t sweep = kWireSweep + t.index;
      const WirePlan plan = PlanOf(t.index, t.params);
      v1::TrialRange* r = resp->add_ranges();
      r->set_sweep_id(sweep);
      r->set_first(t.index);
      r->set_count(1);
      r->set_attempt(t.attempt);
      r->set_first_seed(plan.trial.params.seed);
      r->set_send_telemetry(t.send_telemetry);
      if (!s_->claim_planned.back().count(sweep) && !resp->plans().count(sweep)) {
        (*resp->mutable_plans())[sweep] = plan.source;
        ++s_->plans_sent[sweep];
      }
    }
    s_->cv.notify_all();
    return grpc::Status::OK;
  }

  grpc::Status Heartbeat(grpc::ServerContext*, const v1::HeartbeatRequest* req, v1::HeartbeatResponse* resp) override {
    std::lock_guard lock(s_->mu);
    if (!s_->workers.count(req->worker_id())) return Unknown(req->worker_id());
    ++s_->heartbeats;
    for (const v1::TrialRef& r : req->held()) {
      const Key k = ToTest(r.sweep_id(), r.index());
      s_->held_attempts[k].insert(r.attempt());
      if (s_->lose.count(k)) {
        *resp->add_lost() = r;
        s_->lost_sent.insert(k);
      }
      if (s_->watch.count(k)) {
        *resp->add_watched() = r;
        s_->watched_sent.insert(k);
      }
    }
    s_->cv.notify_all();
    return grpc::Status::OK;
  }

  grpc::Status ReportResults(grpc::ServerContext*, const v1::ReportResultsRequest* req,
                             v1::ReportResultsResponse* resp) override {
    std::lock_guard lock(s_->mu);
    if (!s_->workers.count(req->worker_id())) return Unknown(req->worker_id());
    ++s_->reports;
    s_->largest_report = std::max(s_->largest_report, req->results_size() + req->failures_size());
    int stored = 0, duplicates = 0;
    for (const v1::TrialResult& r : req->results()) {
      const Key k = ToTest(r.sweep_id(), r.index());
      auto& v = s_->results[k];
      (v.empty() ? stored : duplicates)++;
      v.push_back(r);
      v.back().set_sweep_id(k.first);
    }
    for (const v1::TrialFailure& f : req->failures()) {
      s_->failures[ToTest(f.sweep_id(), f.index())].push_back(f.error());
    }
    resp->set_stored(stored);
    resp->set_duplicates(duplicates);
    s_->cv.notify_all();
    return grpc::Status::OK;
  }

  grpc::Status ReleaseTrials(grpc::ServerContext*, const v1::ReleaseTrialsRequest* req,
                             v1::ReleaseTrialsResponse*) override {
    std::lock_guard lock(s_->mu);
    if (!s_->workers.count(req->worker_id())) return Unknown(req->worker_id());
    for (const v1::TrialRef& r : req->trials()) s_->released.push_back(ToTest(r.sweep_id(), r.index()));
    if (req->leaving()) s_->left.push_back(req->worker_id());
    if (!req->worker_error().empty()) {
      s_->release_errors.push_back(req->worker_error());
      s_->release_times.push_back(std::chrono::steady_clock::now());
    }
    s_->cv.notify_all();
    return grpc::Status::OK;
  }

  grpc::Status SendTelemetry(grpc::ServerContext*, grpc::ServerReader<v1::TelemetryFrame>* in,
                             v1::SendTelemetryResponse*) override {
    v1::TelemetryFrame f;
    while (in->Read(&f)) {
      std::lock_guard lock(s_->mu);
      const Key k = ToTest(f.sweep_id(), f.index());
      f.set_sweep_id(k.first);
      s_->frames[k].push_back(f);
      s_->cv.notify_all();
    }
    return grpc::Status::OK;
  }

 private:
  static grpc::Status Unknown(std::int64_t id) {
    return grpc::Status(grpc::StatusCode::NOT_FOUND, "no worker " + std::to_string(id));
  }
  std::shared_ptr<FakeState> s_;
};

// GetMapBundle from state->map_files, as vigild serves its maps.
class FakeMapService final : public v1::MapService::Service {
 public:
  explicit FakeMapService(std::shared_ptr<FakeState> s) : s_(std::move(s)) {}
  grpc::Status GetMapBundle(grpc::ServerContext*, const v1::GetMapBundleRequest* req,
                            v1::GetMapBundleResponse* resp) override {
    std::lock_guard lock(s_->mu);
    ++s_->map_fetches;
    s_->cv.notify_all();
    if (s_->map_error != grpc::StatusCode::OK) return grpc::Status(s_->map_error, "injected");
    if (!s_->map_files) return grpc::Status(grpc::StatusCode::NOT_FOUND, "name: no map " + req->name());
    auto files = s_->map_files->ReadFiles(req->name());
    if (!files.ok()) return grpc::Status(grpc::StatusCode::NOT_FOUND, "name: " + files.status().message());
    resp->set_name(req->name());
    resp->set_sha256(MapContentSha256(files.value()));
    auto add = [resp](const char* role, const MapFile& f) {
      v1::MapFile* out = resp->add_files();
      out->set_role(role);
      out->set_name(f.name);
      out->set_content(f.bytes);
    };
    if (files->scenario) add("scenario", *files->scenario);
    add("yaml", files->yaml);
    add("image", files->image);
    add("graph", files->graph);
    return grpc::Status::OK;
  }

 private:
  std::shared_ptr<FakeState> s_;
};

class FakeServer {
 public:
  explicit FakeServer(std::shared_ptr<FakeState> state, int port = 0)
      : state_(std::move(state)), service_(state_), maps_(state_) {
    grpc::ServerBuilder b;
    b.AddListeningPort("127.0.0.1:" + std::to_string(port), grpc::InsecureServerCredentials(), &port_);
    b.RegisterService(&service_);
    b.RegisterService(&maps_);
    server_ = b.BuildAndStart();
  }
  ~FakeServer() {
    server_->Shutdown(std::chrono::system_clock::now() + 200ms);  // then cancel what is still in flight
    server_->Wait();
  }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }

 private:
  std::shared_ptr<FakeState> state_;
  FakeWorkerService service_;
  FakeMapService maps_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
};

// ---------------------------------------------------------------- helpers

// A short trial: 600 steps, the anomaly between steps 100 and 200.
Params Short(const std::string& map, std::int64_t index) {
  static const char* const kAlgorithms[] = {"pso", "ecoli", "hcpso"};
  return {{"map", map},
          {"n", "6"},
          {"k", std::to_string(index % 4)},
          {"algorithm", kAlgorithms[index % 3]},
          {"comm_range", index % 2 ? "global" : "4"},
          {"seed", std::to_string(1000 + index)},
          {"steps", "600"},
          {"onset_min", "100"},
          {"onset_max", "200"}};
}
// About a second of work on one core.
Params Long() {
  return {{"map", "office"},    {"n", "12"},          {"k", "6"},          {"seed", "3"},
          {"steps", "1000000"}, {"onset_min", "100"}, {"onset_max", "200"}};
}

TestTrial MakeTrial(std::int64_t index, const Params& params, bool telemetry = false) {
  return TestTrial{index, params, 1, telemetry};
}

WorkerOptions TestOptions(const std::string& address) {
  WorkerOptions o;
  o.server = address;
  o.name = "test-worker";
  o.host = "localhost";
  o.threads = 2;
  o.batch = 8;
  o.once = true;
  o.map_path = MapPath();
  o.report_interval = 50ms;
  o.rpc_timeout = 5s;
  o.backoff_initial = 20ms;
  o.backoff_max = 200ms;
  o.idle_poll = 20ms;
  o.error_backoff_initial = 200ms;
  o.error_backoff_max = 400ms;
  return o;
}

// The content hash of a map on the test's map path.
std::string ShaOf(const std::string& map) {
  auto files = MapCatalog(MapPath()).ReadFiles(map);
  EXPECT_TRUE(files.ok()) << files.status().message();
  return files.ok() ? MapContentSha256(files.value()) : "";
}

// Run() on its own thread, so a hang fails the test instead of blocking it.
class Running {
 public:
  explicit Running(Worker& w) : w_(w), done_(std::async(std::launch::async, [&w] { return w.Run(); })) {}
  Status Wait(std::chrono::seconds timeout = 60s) {
    if (done_.wait_for(timeout) != std::future_status::ready) {
      ADD_FAILURE() << "Worker::Run() did not return within " << timeout.count() << " s";
      w_.Stop(/*now=*/true);
    }
    return done_.get();
  }

 private:
  Worker& w_;
  std::future<Status> done_;
};

struct Expected {
  v1::TrialResult result;  // as the worker reports it: the outcome and the map's hash
  std::vector<v1::TelemetryFrame> frames;
};

class Recorder : public TelemetrySink {
 public:
  // Only the frames `keep` says (all by default).
  explicit Recorder(std::function<bool(int step)> keep = {}) : keep_(std::move(keep)) {}
  void OnStep(const StepFrame& f) override {
    if (keep_ && !keep_(f.step)) return;
    frames.emplace_back();
    ToProto(f, frames.back());
  }
  std::vector<v1::TelemetryFrame> frames;

 private:
  std::function<bool(int)> keep_;
};

// The same trial run here, with the core alone.
Expected RunParams(std::int64_t index, const TrialParams& p, bool telemetry = false,
                   std::function<bool(int step)> keep = {}) {
  static const MapCatalog catalog(MapPath());
  static WorldCache worlds([](const std::string& m) { return catalog.Load(m); });
  EXPECT_TRUE(p.Validate().ok());
  auto world = worlds.Get(p);
  EXPECT_TRUE(world.ok()) << world.status().message();
  Recorder rec(std::move(keep));
  auto r = RunTrial(*world.value(), p, telemetry ? &rec : nullptr);
  EXPECT_TRUE(r.ok()) << r.status().message();
  Expected e;
  FillTrialOutcome(kSweep, index, r.value(), world.value()->bundle().sha256(), &e.result);
  e.frames = std::move(rec.frames);
  return e;
}
// A test trial, as its sweep's plan decodes it.
Expected RunInProcess(std::int64_t index, const Params& params, bool telemetry = false,
                      std::function<bool(int step)> keep = {}) {
  return RunParams(index, PlanOf(index, params).trial.params, telemetry, std::move(keep));
}

class WorkerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(std::getenv("VIGIL_TEST_DEBUG") ? spdlog::level::debug : spdlog::level::warn);
  }
  std::shared_ptr<FakeState> state_ = std::make_shared<FakeState>();
};

// ---------------------------------------------------------------- tests

TEST_F(WorkerTest, ReportsEveryTrialOnceAsTheCoreComputesIt) {
  std::map<std::int64_t, Params> trials;
  for (std::int64_t i = 0; i < 20; ++i) {
    trials[i] = Short(i % 2 ? "cumberland" : "office", i);
    state_->pending.push_back(MakeTrial(i, trials[i]));
  }
  FakeServer server(state_);
  Worker w(TestOptions(server.address()));
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  // The worker speaks ranges and outcomes, and says so when it registers.
  EXPECT_EQ(state_->protocols, (std::vector<v1::WorkerProtocol>{v1::WORKER_PROTOCOL_RANGES}));
  EXPECT_TRUE(state_->pending.empty());
  EXPECT_TRUE(state_->failures.empty());
  EXPECT_TRUE(state_->frames.empty());  // nobody watched: no telemetry
  ASSERT_EQ(state_->results.size(), trials.size());
  for (const auto& [i, params] : trials) {
    const auto& got = state_->results[{kSweep, i}];
    ASSERT_EQ(got.size(), 1u) << "trial " << i;
    const v1::TrialResult& r = got[0];
    const Expected e = RunInProcess(i, params);
    // The outcome, its numbers exact, and the map's hash: nothing else.
    ASSERT_TRUE(r.has_outcome()) << "trial " << i;
    EXPECT_EQ(r.ShortDebugString(), e.result.ShortDebugString()) << "trial " << i;
  }
  const WorkerStats st = w.stats();
  EXPECT_EQ(st.claimed, 20);
  EXPECT_EQ(st.run, 20);
  EXPECT_EQ(st.reported, 20);
  EXPECT_EQ(st.telemetry_streams, 0);
}

// A sweep of 12 short trials on both maps, as vigild would send its plan.
constexpr const char* kRangeSpec = R"({"name": "ranges", "base_seed": 5, "repeats": 2,
  "maps": [{"map": "office", "n": [6], "sources": "all"}, {"map": "cumberland", "n": [6], "sources": ["open"]}],
  "grid": {"k": [1, 2]}, "fixed": {"steps": 600, "onset_min": 100, "onset_max": 200}})";

v1::SweepPlanSource RangeSpecSource() {
  v1::SweepPlanSource source;
  source.set_spec_json(kRangeSpec);
  MapCatalog catalog(MapPath());
  std::uint64_t total = 0;
  auto spec = ParseSweepSpec(kRangeSpec, [&](const std::string& map) -> std::optional<std::vector<std::string>> {
    auto b = catalog.Load(map);
    if (!b.ok()) return std::nullopt;
    std::vector<std::string> names;
    for (const SignalSource& src : b.value()->sources()) names.push_back(src.name);
    auto& out = (*source.mutable_map_sources())[map];
    out.mutable_names()->Assign(names.begin(), names.end());
    return names;
  });
  EXPECT_TRUE(spec.ok()) << spec.status().message();
  if (spec.ok()) total = SweepPlan(spec.value()).size();
  source.set_total(static_cast<std::int64_t>(total));
  return source;
}

v1::TrialRange MakeRange(std::int64_t first, int count, std::uint64_t first_seed) {
  v1::TrialRange r;
  r.set_sweep_id(kSweep);
  r.set_first(first);
  r.set_count(count);
  r.set_attempt(1);
  r.set_first_seed(first_seed);
  return r;
}

TEST_F(WorkerTest, RangesRunTheTrialsTheirSweepsPlanSaysAndEachPlanComesOnce) {
  const v1::SweepPlanSource source = RangeSpecSource();
  auto plan = PlanSweep(kSweep, source);
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  const SweepPlan& p = *plan.value();
  ASSERT_GE(p.size(), 12u);
  state_->plans[kSweep] = source;
  // Three claims: trials 0-4, 5-5, 6-end; each range is one claim.
  state_->pending_ranges = {MakeRange(0, 5, p.Trial(0).params.seed), MakeRange(5, 1, p.Trial(5).params.seed),
                            MakeRange(6, static_cast<int>(p.size()) - 6, p.Trial(6).params.seed)};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;  // a claim after each range has started
  o.batch = 1;
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_TRUE(state_->failures.empty());
  EXPECT_TRUE(state_->pending_ranges.empty());
  EXPECT_EQ(state_->plans_sent[kSweep], 1) << "the worker asked for a plan it had";
  ASSERT_GE(state_->claim_planned.size(), 2u);
  EXPECT_EQ(state_->claim_planned[0].count(kSweep), 0u);
  EXPECT_EQ(state_->claim_planned[1].count(kSweep), 1u) << "the second claim does not say the sweep is planned";
  ASSERT_EQ(state_->results.size(), p.size());
  for (std::uint64_t i = 0; i < p.size(); ++i) {
    const auto& got = state_->results[{kSweep, static_cast<std::int64_t>(i)}];
    ASSERT_EQ(got.size(), 1u) << "trial " << i;
    // The outcome of the trial the plan says, run here.
    EXPECT_EQ(got[0].ShortDebugString(),
              RunParams(static_cast<std::int64_t>(i), p.Trial(i).params).result.ShortDebugString())
        << "trial " << i;
  }
  EXPECT_EQ(w.stats().claimed, static_cast<std::int64_t>(p.size()));
}

TEST_F(WorkerTest, ARangeItsPlanDisagreesWithIsGivenBackAsAnErrorOfTheWorkersOwn) {
  const v1::SweepPlanSource source = RangeSpecSource();
  auto plan = PlanSweep(kSweep, source);
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  state_->plans[kSweep] = source;
  // vigild's seed for trial 0 is not ours: another vigil's expansion.
  state_->pending_ranges = {MakeRange(0, 4, plan.value()->Trial(0).params.seed + 1)};
  FakeServer server(state_);
  Worker w(TestOptions(server.address()));
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->released, (std::vector<Key>{{kSweep, 0}, {kSweep, 1}, {kSweep, 2}, {kSweep, 3}}));
  // Given back as the worker's error (not charged to the trials), naming
  // the sweep and why.
  ASSERT_EQ(state_->release_errors.size(), 1u);
  EXPECT_NE(state_->release_errors[0].find("sweep 7"), std::string::npos) << state_->release_errors[0];
  EXPECT_NE(state_->release_errors[0].find("disagrees with vigild's"), std::string::npos) << state_->release_errors[0];
  EXPECT_NE(state_->release_errors[0].find("another version"), std::string::npos) << state_->release_errors[0];
  EXPECT_TRUE(state_->results.empty());
  EXPECT_TRUE(state_->failures.empty()) << "a plan that disagrees was charged to a trial";
  EXPECT_EQ(w.stats().run, 0);
  EXPECT_EQ(w.stats().worker_errors, 4);
}

TEST(PlanSweepTest, PlansAsTheSourceSaysOrNamesTheSweepAndWhy) {
  v1::SweepPlanSource source = RangeSpecSource();
  auto plan = PlanSweep(3, source);
  ASSERT_TRUE(plan.ok()) << plan.status().message();
  EXPECT_EQ(plan.value()->size(), static_cast<std::uint64_t>(source.total()));

  v1::SweepPlanSource more = source;
  more.set_total(source.total() + 1);
  auto wrong = PlanSweep(3, more);
  ASSERT_FALSE(wrong.ok());
  EXPECT_NE(wrong.status().message().find("sweep 3"), std::string::npos) << wrong.status().message();
  EXPECT_NE(wrong.status().message().find(std::to_string(source.total() + 1)), std::string::npos);

  v1::SweepPlanSource no_map = source;
  no_map.mutable_map_sources()->erase("cumberland");
  auto missing = PlanSweep(3, no_map);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("cumberland"), std::string::npos) << missing.status().message();
}

TEST_F(WorkerTest, ReportsInBatchesOfAtMostReportEvery) {
  for (std::int64_t i = 0; i < 22; ++i) {
    // Trial 5's map is nowhere: a failure, reported in its batch.
    state_->pending.push_back(MakeTrial(i, Short(i == 5 ? "atlantis" : "office", i)));
  }
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.report_every = 4;
  o.report_interval = 3600s;  // only the count (and the end) sends
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->Finished(), 22u);
  EXPECT_EQ(state_->largest_report, 4);
  EXPECT_EQ(state_->reports, 6);  // 5 x 4, then the last 2 when the worker finishes
}

TEST_F(WorkerTest, ClaimsSizedBySpeedAskForTheQueueAheadsWorthOnceTheSpeedIsKnown) {
  for (std::int64_t i = 0; i < 60; ++i) state_->pending.push_back(MakeTrial(i, Short("office", i)));
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  o.batch = 1;
  o.queue_ahead = 600s;  // far more than the 60 trials take, on any machine
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());
  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->Finished(), 60u);
  ASSERT_GE(state_->claim_sizes.size(), 2u);
  // Before any trial has run the speed is unknown: the batch.
  EXPECT_EQ(state_->claim_sizes[0], 1);
  // Once a trial has run, the speed says 600 s of work is more than all
  // that is left: the rest comes in one claim. (Before that, a claim made
  // while the first trial runs is the batch too; last comes the claim that
  // finds nothing.)
  EXPECT_GT(*std::max_element(state_->claim_sizes.begin(), state_->claim_sizes.end()), 50);
  EXPECT_LE(state_->claims, 5);
}

TEST_F(WorkerTest, WithoutQueueAheadEveryClaimIsTheBatch) {
  for (std::int64_t i = 0; i < 12; ++i) state_->pending.push_back(MakeTrial(i, Short("office", i)));
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  o.batch = 2;
  o.queue_ahead = 0ms;
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());
  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->Finished(), 12u);
  for (int size : state_->claim_sizes) EXPECT_EQ(size, 2);
  EXPECT_GE(state_->claims, 6);
}

TEST_F(WorkerTest, BadTrialsAreReportedAsFailuresAndTheWorkerCarriesOn) {
  Params no_such_source = Short("office", 1);
  no_such_source["source"] = "nowhere";
  state_->pending = {MakeTrial(0, Short("office", 0)), MakeTrial(1, no_such_source), MakeTrial(3, Short("atlantis", 3)),
                     MakeTrial(5, Short("cumberland", 5))};
  FakeServer server(state_);
  Worker w(TestOptions(server.address()));
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->results.size(), 2u);
  EXPECT_EQ(state_->results.count({kSweep, 0}), 1u);
  EXPECT_EQ(state_->results.count({kSweep, 5}), 1u);
  ASSERT_EQ(state_->failures.size(), 2u);
  const auto error = [&](std::int64_t i) {
    const auto& v = state_->failures[{kSweep, i}];
    EXPECT_EQ(v.size(), 1u) << "trial " << i;
    return v.empty() ? std::string() : v[0];
  };
  EXPECT_NE(error(1).find("no source 'nowhere'"), std::string::npos) << error(1);
  EXPECT_NE(error(3).find("atlantis"), std::string::npos) << error(3);
  EXPECT_TRUE(state_->release_errors.empty());
  EXPECT_EQ(w.stats().failed, 2);
}

TEST_F(WorkerTest, LostLeaseIsNotRunIfNotStarted) {
  // One thread: trial 1 waits behind a long trial 0 while heartbeats (every
  // 10 ms) tell the worker its lease on trial 1 is lost.
  state_->pending = {MakeTrial(0, Long()), MakeTrial(1, Short("office", 1)), MakeTrial(2, Short("office", 2))};
  state_->lose = {{kSweep, 1}};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->lost_sent.count({kSweep, 1}), 1u);
  EXPECT_EQ(state_->results.count({kSweep, 1}), 0u) << "a lost trial was run";
  EXPECT_EQ(state_->results.count({kSweep, 0}), 1u);
  EXPECT_EQ(state_->results.count({kSweep, 2}), 1u);
  EXPECT_TRUE(state_->released.empty());
  EXPECT_EQ(w.stats().dropped, 1);
}

TEST_F(WorkerTest, TrialLeasedAgainWhileRunningHereHeartbeatsTheNewLease) {
  // Trial 0's first lease ran out (the server was away, say) and the server
  // leased it again, to this worker, while it still runs it: the heartbeats
  // must hold the new lease (attempt 2), or it runs out as well.
  TestTrial again = MakeTrial(0, Long());
  again.attempt = 2;
  state_->pending = {MakeTrial(0, Long()), again};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  o.batch = 1;
  Worker w(o);
  Running run(w);
  ASSERT_TRUE(state_->WaitFor([&] { return state_->held_attempts[Key{kSweep, 0}].count(2) > 0; }, 10s))
      << "the heartbeats never held the new lease";
  ASSERT_TRUE(run.Wait().ok());
  std::lock_guard lock(state_->mu);
  EXPECT_EQ((state_->results[Key{kSweep, 0}].size()), 1u) << "run once, reported once";
  EXPECT_EQ(w.stats().claimed, 1);
}

TEST_F(WorkerTest, TrialWithSendTelemetryStreamsEveryStepEndingWithLast) {
  const Params watched = Short("cumberland", 0);
  state_->pending = {MakeTrial(0, watched, /*telemetry=*/true), MakeTrial(1, Short("office", 1))};
  FakeServer server(state_);
  Worker w(TestOptions(server.address()));
  ASSERT_TRUE(Running(w).Wait().ok());

  const Expected e = RunInProcess(0, watched, /*telemetry=*/true);
  ASSERT_EQ(e.frames.size(), 600u);
  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->frames.count({kSweep, 1}), 0u);  // not watched: no stream
  const auto& got = state_->frames[{kSweep, 0}];
  ASSERT_EQ(got.size(), e.frames.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_EQ(got[i].sweep_id(), kSweep);
    EXPECT_EQ(got[i].index(), 0);
    EXPECT_EQ(got[i].last(), i + 1 == got.size()) << "frame " << i;
    v1::TelemetryFrame g = got[i];
    g.clear_sweep_id();
    g.clear_index();
    g.clear_last();
    // Bit for bit what the core produces here (doubles compared exactly).
    ASSERT_EQ(g.SerializeAsString(), e.frames[i].SerializeAsString()) << "frame " << i;
  }
  EXPECT_EQ(state_->results.count({kSweep, 0}), 1u);
  EXPECT_EQ(w.stats().telemetry_streams, 1);
}

TEST_F(WorkerTest, WatchedTrialFromHeartbeatStreamsTelemetry) {
  // Trial 1 is queued behind a long trial 0 when heartbeats say it is watched.
  state_->pending = {MakeTrial(0, Long()), MakeTrial(1, Short("office", 1)), MakeTrial(2, Short("office", 2))};
  state_->watch = {{kSweep, 1}};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->frames.count({kSweep, 0}), 0u);
  EXPECT_EQ(state_->frames.count({kSweep, 2}), 0u);
  const auto& got = state_->frames[{kSweep, 1}];
  ASSERT_EQ(got.size(), 600u);
  EXPECT_EQ(got.front().step(), 1);
  EXPECT_EQ(got.back().step(), 600);
  EXPECT_TRUE(got.back().last());
  EXPECT_EQ(got.back().robots_size(), 6);
  EXPECT_EQ(state_->results.size(), 3u);
}

TEST_F(WorkerTest, TrialWatchedAfterItStartedStreamsItsRemainingSteps) {
  // Trial 1 is long enough for the test to see it past its first steps
  // before anyone watches it, short enough that the frames it then streams
  // stay few.
  // 60,000 steps run in under 100 ms, which a 10 ms heartbeat could miss on
  // a busy machine: twice the steps, and heartbeats every 2 ms, keep the
  // trial running well past the watch.
  Params medium = Long();
  medium["steps"] = "120000";
  state_->heartbeat_ms = 2;
  state_->pending = {MakeTrial(0, Short("office", 0)), MakeTrial(1, medium)};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  Worker w(o);
  Running run(w);
  int seen_at = 0;  // trial 1's steps done when the watch begins
  ASSERT_TRUE(Eventually([&] {
    for (const TrialProgress& t : w.running()) {
      if (t.index == 1) seen_at = t.steps_done;
    }
    return seen_at >= 10;
  })) << "trial 1 never got going";
  {
    std::lock_guard lock(state_->mu);
    state_->watch = {{kSweep, 1}};  // someone starts watching the running trial
  }
  ASSERT_TRUE(run.Wait().ok());

  std::lock_guard lock(state_->mu);
  ASSERT_EQ(state_->watched_sent.count({kSweep, 1}), 1u);
  EXPECT_EQ(state_->frames.count({kSweep, 0}), 0u);
  const auto& got = state_->frames[{kSweep, 1}];
  ASSERT_FALSE(got.empty());
  EXPECT_GT(got.front().step(), seen_at);  // it joined mid-trial
  for (std::size_t i = 1; i < got.size(); ++i) {
    ASSERT_EQ(got[i].step(), got[i - 1].step() + 1) << "frame " << i;  // then every step
  }
  EXPECT_EQ(got.back().step(), 120000);
  EXPECT_TRUE(got.back().last());
  EXPECT_EQ(state_->results.count({kSweep, 1}), 1u);
  EXPECT_EQ(w.stats().telemetry_streams, 1);
  // The trial ran without telemetry until the watch began, then again with
  // it: the frames are those of a run watched from the start, bit for bit
  // (checked at the first, every 997th and the last step).
  const int first = got.front().step();
  auto sampled = [first](int step) { return step >= first && (step == first || step % 997 == 0 || step == 120000); };
  const Expected e = RunInProcess(1, medium, /*telemetry=*/true, sampled);
  std::vector<const v1::TelemetryFrame*> mine;
  for (const v1::TelemetryFrame& f : got) {
    if (sampled(f.step())) mine.push_back(&f);
  }
  ASSERT_EQ(mine.size(), e.frames.size());
  for (std::size_t i = 0; i < mine.size(); ++i) {
    v1::TelemetryFrame a = *mine[i], b = e.frames[i];
    a.clear_sweep_id(), a.clear_index(), a.clear_last();
    b.clear_sweep_id(), b.clear_index(), b.clear_last();
    ASSERT_EQ(a.SerializeAsString(), b.SerializeAsString()) << "the frame of step " << mine[i]->step();
  }
  EXPECT_EQ(got[0].robots_size(), 12);
}

TEST_F(WorkerTest, StopFinishesRunningTrialsAndReleasesUnstartedLeases) {
  state_->pending.push_back(MakeTrial(0, Long()));
  for (int i = 1; i < 10; ++i) state_->pending.push_back(MakeTrial(i, Short("office", i)));
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  o.batch = 10;
  o.once = false;
  Worker w(o);
  Running run(w);
  // busy(): trial 0 has started; with one thread, nothing else can have.
  for (auto t0 = std::chrono::steady_clock::now(); !w.busy() && std::chrono::steady_clock::now() - t0 < 30s;) {
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_TRUE(w.busy());
  w.Stop();
  ASSERT_TRUE(run.Wait().ok());
  EXPECT_FALSE(w.busy());

  std::lock_guard lock(state_->mu);
  ASSERT_EQ(state_->results.size(), 1u);
  EXPECT_EQ(state_->results.count({kSweep, 0}), 1u);  // the running trial finished and was reported
  std::set<Key> released(state_->released.begin(), state_->released.end());
  EXPECT_EQ(released.size(), state_->released.size()) << "a lease released twice";
  EXPECT_EQ(released.size(), 9u);
  for (int i = 1; i < 10; ++i) EXPECT_EQ(released.count({kSweep, i}), 1u) << "trial " << i;
  EXPECT_EQ(w.stats().released, 9);
}

// A worker that exits says so in its last call (ReleaseTrials' leaving),
// once its trials are reported and released, so that vigild lists it as
// left at once rather than as connected until it falls silent.
TEST_F(WorkerTest, AStoppedWorkerSaysItLeavesInItsLastCall) {
  for (int i = 0; i < 4; ++i) state_->pending.push_back(MakeTrial(i, Short("office", i)));
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.once = false;
  Worker w(o);
  Running run(w);
  ASSERT_TRUE(state_->WaitFor([&] { return state_->results.size() == 4; }));
  {
    std::lock_guard lock(state_->mu);
    EXPECT_TRUE(state_->left.empty()) << "it said it leaves while still running";
  }
  w.Stop();
  ASSERT_TRUE(run.Wait().ok());
  std::lock_guard lock(state_->mu);
  ASSERT_EQ(state_->left.size(), 1u);
  EXPECT_EQ(state_->workers.count(state_->left[0]), 1u);  // under the id it registered with
  EXPECT_EQ(state_->results.size(), 4u);
}

TEST_F(WorkerTest, SecondStopReturnsAtOnceAndReleasesTheRunningTrialToo) {
  state_->pending = {MakeTrial(0, Long()), MakeTrial(1, Short("office", 1))};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  o.once = false;
  Worker w(o);
  Running run(w);
  for (auto t0 = std::chrono::steady_clock::now(); !w.busy() && std::chrono::steady_clock::now() - t0 < 30s;) {
    std::this_thread::sleep_for(1ms);
  }
  ASSERT_TRUE(w.busy());
  w.Stop();
  w.Stop();
  ASSERT_TRUE(run.Wait().ok());
  // Trial 0 (a million steps) was abandoned and stopped at its next step.
  EXPECT_TRUE(Eventually([&] { return !w.busy(); }));
  EXPECT_EQ(w.stats().stopped, 1);
  EXPECT_EQ(w.stats().run, 0);

  std::lock_guard lock(state_->mu);
  std::set<Key> released(state_->released.begin(), state_->released.end());
  EXPECT_EQ(released, (std::set<Key>{{kSweep, 0}, {kSweep, 1}}));
  EXPECT_TRUE(state_->results.empty());
}

TEST_F(WorkerTest, KeepsResultsWhileTheServerIsDownAndRegistersAgain) {
  std::map<std::int64_t, Params> trials;
  for (std::int64_t i = 0; i < 16; ++i) {
    trials[i] = Short("office", i);
    trials[i]["steps"] = "300000";  // tens of ms each (2-3 ms at 30,000 steps: all 16 were reported before the outage)
    state_->pending.push_back(MakeTrial(i, trials[i]));
  }
  auto server = std::make_unique<FakeServer>(state_);
  const int port = server->port();
  WorkerOptions o = TestOptions(server->address());
  o.once = false;
  o.max_trials = 16;
  o.batch = 16;
  Worker w(o);
  Running run(w);
  ASSERT_TRUE(state_->WaitFor([&] { return state_->reports > 0; }));
  server.reset();  // down; the worker keeps running trials meanwhile
  std::size_t before = 0;
  {
    std::lock_guard lock(state_->mu);
    before = state_->Finished();
    state_->workers.clear();  // the new server has forgotten every worker
  }
  // Down until the worker has met the outage (a call failed and is retried).
  const std::int64_t retried = w.stats().retried;
  ASSERT_TRUE(Eventually([&] { return w.stats().retried > retried; })) << "the worker never noticed the outage";
  server = std::make_unique<FakeServer>(state_, port);
  ASSERT_EQ(server->port(), port);
  ASSERT_TRUE(run.Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_LT(before, trials.size()) << "everything was reported before the server went down";
  EXPECT_GE(state_->registrations, 2);
  ASSERT_EQ(state_->results.size(), trials.size());
  for (const auto& [i, params] : trials) {
    const auto& got = state_->results[{kSweep, i}];
    ASSERT_FALSE(got.empty()) << "trial " << i;
    EXPECT_EQ(got[0].ShortDebugString(), RunInProcess(i, params).result.ShortDebugString()) << "trial " << i;
  }
  EXPECT_EQ(w.stats().abandoned, 0);
}

TEST_F(WorkerTest, WaitsForAServerThatIsNotUpYet) {
  int port = 0;
  {
    FakeServer probe(state_);  // find a free port, then free it
    port = probe.port();
  }
  state_->pending = {MakeTrial(0, Short("office", 0))};
  Worker w(TestOptions("127.0.0.1:" + std::to_string(port)));
  Running run(w);
  // Up only once the worker has tried and been refused at least once.
  ASSERT_TRUE(Eventually([&] { return w.stats().retried > 0; }));
  FakeServer server(state_, port);
  ASSERT_EQ(server.port(), port);
  ASSERT_TRUE(run.Wait().ok());
  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->results.size(), 1u);
}

TEST_F(WorkerTest, RefusedRegistrationIsFatal) {
  // A server without WorkerService: UNIMPLEMENTED is not worth retrying.
  grpc::ServerBuilder b;
  int port = 0;
  b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
  v1::MapService::Service maps;  // any other service
  b.RegisterService(&maps);
  auto server = b.BuildAndStart();
  Worker w(TestOptions("127.0.0.1:" + std::to_string(port)));
  const Status s = Running(w).Wait();
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("UNIMPLEMENTED"), std::string::npos) << s.message();
  server->Shutdown(std::chrono::system_clock::now());
}


TEST_F(WorkerTest, WithoutLocalMapsFetchesEachMapOnceAndReportsItsHash) {
  std::map<std::int64_t, Params> trials;
  for (std::int64_t i = 0; i < 8; ++i) {
    trials[i] = Short(i % 2 ? "cumberland" : "office", i);
    state_->pending.push_back(MakeTrial(i, trials[i]));
  }
  state_->map_sha256 = {{"office", ShaOf("office")}, {"cumberland", ShaOf("cumberland")}};
  state_->map_files = std::make_unique<MapCatalog>(MapPath());
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.map_path.clear();  // nothing of its own: every map from the server
  Worker w(o);
  ASSERT_TRUE(Running(w).Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_EQ(state_->map_fetches, 2);  // once per map per process
  EXPECT_TRUE(state_->failures.empty());
  EXPECT_TRUE(state_->release_errors.empty());
  ASSERT_EQ(state_->results.size(), trials.size());
  for (const auto& [i, params] : trials) {
    const v1::TrialResult& r = state_->results[{kSweep, i}].at(0);
    EXPECT_EQ(r.map_sha256(), state_->map_sha256.at(params.at("map"))) << "trial " << i;
    EXPECT_EQ(r.ShortDebugString(), RunInProcess(i, params).result.ShortDebugString()) << "trial " << i;
  }
}

TEST_F(WorkerTest, ErrorOfItsOwnGivesTheTrialsBackWithTheReasonAndBacksOff) {
  // The claim names a hash the local copy does not have, and the server's
  // copy cannot be had: this worker's problem, not the trials'.
  for (std::int64_t i = 0; i < 3; ++i) state_->pending.push_back(MakeTrial(i, Short("office", i)));
  state_->map_sha256 = {{"office", std::string(64, 'a')}};
  state_->map_error = grpc::StatusCode::RESOURCE_EXHAUSTED;
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.threads = 1;
  o.batch = 3;
  o.once = false;
  Worker w(o);
  Running run(w);
  // Given back, then (after the back-off) claimed again: the fake hands the
  // released trials out no more, so the second claim finds nothing.
  ASSERT_TRUE(state_->WaitFor([&] { return state_->release_errors.size() >= 1 && state_->claims >= 2; }, 30s));
  w.Stop();
  ASSERT_TRUE(run.Wait().ok());

  std::lock_guard lock(state_->mu);
  EXPECT_TRUE(state_->failures.empty()) << "an error of the worker was charged to a trial";
  EXPECT_TRUE(state_->results.empty());
  ASSERT_EQ(state_->release_errors.size(), 1u);
  EXPECT_NE(state_->release_errors[0].find("map office"), std::string::npos) << state_->release_errors[0];
  EXPECT_NE(state_->release_errors[0].find("RESOURCE_EXHAUSTED"), std::string::npos) << state_->release_errors[0];
  // The running trial and the two queued behind it, in one release.
  std::set<Key> released(state_->released.begin(), state_->released.end());
  EXPECT_EQ(released, (std::set<Key>{{kSweep, 0}, {kSweep, 1}, {kSweep, 2}}));
  // It waited at least half the first back-off (200 ms, jittered) before it claimed again.
  ASSERT_GE(state_->claim_times.size(), 2u);
  EXPECT_GE(state_->claim_times[1] - state_->release_times[0], 100ms);
  EXPECT_EQ(w.stats().worker_errors, 1);
  EXPECT_EQ(w.stats().failed, 0);
}

TEST_F(WorkerTest, AMapTheServerDoesNotHaveIsTheTrialsFault) {
  state_->pending = {MakeTrial(0, Short("atlantis", 0)), MakeTrial(1, Short("office", 1))};
  FakeServer server(state_);  // no map_files: GetMapBundle says NOT_FOUND
  Worker w(TestOptions(server.address()));
  ASSERT_TRUE(Running(w).Wait().ok());
  std::lock_guard lock(state_->mu);
  const Key atlantis{kSweep, 0};
  ASSERT_EQ(state_->failures.count(atlantis), 1u);
  EXPECT_NE(state_->failures[atlantis][0].find("no map atlantis"), std::string::npos) << state_->failures[atlantis][0];
  EXPECT_TRUE(state_->release_errors.empty());
  EXPECT_EQ(state_->results.count({kSweep, 1}), 1u);
}

TEST_F(WorkerTest, WaitsOutAPauseTheServerGivesIt) {
  state_->pause_ms = 300;  // every claim: nothing, and "ask again in 300 ms"
  state_->pending = {MakeTrial(0, Short("office", 0))};
  FakeServer server(state_);
  WorkerOptions o = TestOptions(server.address());
  o.once = false;
  o.idle_poll = 1ms;  // without the pause it would ask every millisecond
  Worker w(o);
  Running run(w);
  ASSERT_TRUE(state_->WaitFor([&] { return state_->claims >= 3; }, 10s));
  w.Stop();
  ASSERT_TRUE(run.Wait().ok());
  std::lock_guard lock(state_->mu);
  for (std::size_t i = 1; i < state_->claim_times.size(); ++i) {
    EXPECT_GE(state_->claim_times[i] - state_->claim_times[i - 1], 300ms) << "claim " << i;
  }
  EXPECT_TRUE(state_->results.empty());
}

}  // namespace
}  // namespace vigil::worker
