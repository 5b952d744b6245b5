// WorkerService and MapService called in-process (no sockets; a null
// context inside an InProcessAdmission, as the REST API calls them) on a real store in a temporary folder and
// the real Cumberland files: only a worker of this vigild's protocol
// registers, claims carry ranges and map hashes, GetMapBundle serves the
// bytes behind them, results on another copy of a map or without an
// outcome are refused, and a worker's own errors are charged to it, not to
// its trials.
#include <gtest/gtest.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <future>
#include <thread>

#include "core/map_file_set.h"
#include "core/params_json.h"
#include "core/sweep_spec.h"
#include "core/trial_table.h"
#include "server/services.h"
#include "server/trial_replay.h"
#include "proto/trial_result_proto.h"
#include "worker/worker.h"

namespace vigil::server {
namespace {

namespace fs = std::filesystem;

constexpr const char* kSpec = R"({"name": "t", "base_seed": 1, "repeats": 1,
  "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [1, 2, 3]}})";

class WorkerServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    spdlog::set_level(spdlog::level::off);
    dir_ = fs::temp_directory_path() / ("vigil_worker_service_" + std::to_string(getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    ServerOptions o;
    o.db_path = (dir_ / "vigil.db").string();
    o.map_dirs = {VIGIL_SHARED_MAPS_DIR};
    o.worker_errors = {/*pause_after=*/2, /*pause_ms=*/60000, /*max_pause_ms=*/60000};
    auto store = ExperimentStore::Open(o.db_path);
    ASSERT_TRUE(store.ok()) << store.status().message();
    state_ = std::make_unique<ServerState>(o, std::move(store).value());
    workers_ = std::make_unique<WorkerServiceImpl>(*state_);
    maps_ = std::make_unique<MapServiceImpl>(*state_);
    auto id = state_->store().CreateSweep("t", kSpec, 3, false, ServerState::NowMs());
    ASSERT_TRUE(id.ok()) << id.status().message();
    sweep_ = id.value();
    worker_ = Register("w");
  }
  void TearDown() override {
    maps_.reset();
    workers_.reset();
    state_.reset();
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::int64_t Register(const std::string& name) {
    v1::RegisterWorkerRequest req;
    req.set_name(name);
    req.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
    v1::RegisterWorkerResponse resp;
    EXPECT_TRUE(workers_->RegisterWorker(nullptr, &req, &resp).ok());
    return resp.worker_id();
  }
  v1::ClaimTrialsResponse Claim(std::int64_t worker, int n) {
    v1::ClaimTrialsRequest req;
    req.set_worker_id(worker);
    req.set_max_trials(n);
    v1::ClaimTrialsResponse resp;
    const grpc::Status s = workers_->ClaimTrials(nullptr, &req, &resp);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return resp;
  }
  // How many trials a claim leased: its ranges' counts.
  static int Trials(const v1::ClaimTrialsResponse& c) {
    int n = 0;
    for (const v1::TrialRange& r : c.ranges()) n += r.count();
    return n;
  }
  // Every trial a claim leased, as a worker names it to give it back.
  static std::vector<v1::TrialRef> Refs(const v1::ClaimTrialsResponse& c) {
    std::vector<v1::TrialRef> refs;
    for (const v1::TrialRange& r : c.ranges()) {
      for (std::int64_t i = r.first(); i < r.first() + r.count(); ++i) {
        v1::TrialRef& ref = refs.emplace_back();
        ref.set_sweep_id(r.sweep_id());
        ref.set_index(i);
        ref.set_attempt(r.attempt());
      }
    }
    return refs;
  }
  // An outcome trial `index` can have (vigild checks that, not the
  // numbers' truth): the source not found.
  TrialResult Censored(std::int64_t index) {
    auto plan = state_->Plan(sweep_);
    EXPECT_TRUE(plan.ok());
    const SweepTrial t = plan.value()->Trial(static_cast<std::uint64_t>(index));
    TrialResult outcome;
    outcome.idleness = 12.5;
    outcome.max_idleness = 40;
    outcome.node_idleness.assign(Nodes(), 12.5);
    outcome.onset = 450;
    outcome.ttf = t.params.steps - outcome.onset;
    return outcome;
  }
  // A result for trial `index`, as if run on the map whose hash is `sha`.
  v1::ReportResultsResponse Report(std::int64_t index, const std::string& sha) {
    v1::ReportResultsRequest req;
    req.set_worker_id(worker_);
    FillTrialOutcome(sweep_, index, Censored(index), sha, req.add_results());
    v1::ReportResultsResponse resp;
    const grpc::Status s = workers_->ReportResults(nullptr, &req, &resp);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return resp;
  }
  // The node count of vigild's Cumberland: a result has one idleness each.
  int Nodes() {
    auto map = state_->Map("cumberland");
    EXPECT_TRUE(map.ok());
    return map.ok() ? map.value()->graph().size() : 0;
  }
  v1::WorkerInfo Info(std::int64_t worker) {
    v1::ListWorkersRequest req;
    v1::ListWorkersResponse resp;
    EXPECT_TRUE(workers_->ListWorkers(nullptr, &req, &resp).ok());
    for (const v1::WorkerInfo& w : resp.workers()) {
      if (w.id() == worker) return w;
    }
    ADD_FAILURE() << "no worker " << worker;
    return {};
  }

  ServerState::InProcessAdmission admitted_;  // every call here is in-process
  fs::path dir_;
  std::unique_ptr<ServerState> state_;
  std::unique_ptr<WorkerServiceImpl> workers_;
  std::unique_ptr<MapServiceImpl> maps_;
  std::int64_t sweep_ = 0, worker_ = 0;
};

// What a worker reports is what vigild reads back: every field of the
// outcome, the role policy's per robot counts included, so the line vigild
// writes is the worker's own.
TEST(TrialOutcomeProtoTest, EveryOutcomeFieldRoundTrips) {
  TrialParams p;
  p.map = "cumberland";
  p.n = 4;
  p.k = 4;
  p.roles = "give-up";
  p.give_up_after = 20;
  TrialResult r;
  r.idleness = 12.5;
  r.max_idleness = 40;
  r.node_idleness = {1, 2.5, 40};
  r.onset = 450;
  r.found = true;
  r.found_step = 900;
  r.ttf = 450;
  r.found_by = "patroller";
  r.search_steps = 1234;
  r.visit_idleness = 10;
  r.visit_idleness_worst = 20;
  r.visit_idleness_sd = 3.25;
  r.visit_idleness_max = 30;
  r.interference = -1;
  r.role_switches = 7;
  r.robot_role_switches = {3, 0, 4, 0};
  r.robot_search_steps = {100, 1000, 34, 100};
  v1::TrialResult wire;
  FillTrialOutcome(1, 2, r, std::string(64, 'c'), &wire);
  v1::TrialResult parsed;
  ASSERT_TRUE(parsed.ParseFromString(wire.SerializeAsString()));
  const TrialResult back = OutcomeOf(parsed.outcome());
  EXPECT_EQ(back.role_switches, 7);
  EXPECT_EQ(back.robot_role_switches, r.robot_role_switches);
  EXPECT_EQ(back.robot_search_steps, r.robot_search_steps);
  EXPECT_EQ(back.search_steps, 1234);
  EXPECT_FALSE(FindOutcomeFault(back, p, 3).has_value());
  EXPECT_EQ(TrialCsvLine(2, p, 0, back, "x"), TrialCsvLine(2, p, 0, r, "x"));
}

TEST_F(WorkerServiceTest, ClaimsCarryTheMapHashAndGetMapBundleServesTheBytesBehindIt) {
  const v1::ClaimTrialsResponse c = Claim(worker_, 2);
  ASSERT_EQ(Trials(c), 2);
  ASSERT_EQ(c.map_sha256().count("cumberland"), 1u);
  const std::string sha = c.map_sha256().at("cumberland");
  EXPECT_TRUE(IsSha256Hex(sha)) << sha;
  EXPECT_EQ(sha, state_->MapSha256("cumberland"));

  v1::GetMapBundleRequest req;
  req.set_name("cumberland");
  v1::GetMapBundleResponse resp;
  ASSERT_TRUE(maps_->GetMapBundle(nullptr, &req, &resp).ok());
  EXPECT_EQ(resp.sha256(), sha);
  ASSERT_EQ(resp.files_size(), 4);
  MapFileSet set;
  set.map = resp.name();
  set.scenario = MapFile{resp.files(0).name(), resp.files(0).content()};
  set.yaml = {resp.files(1).name(), resp.files(1).content()};
  set.image = {resp.files(2).name(), resp.files(2).content()};
  set.graph = {resp.files(3).name(), resp.files(3).content()};
  EXPECT_EQ(resp.files(0).role(), "scenario");
  EXPECT_EQ(resp.files(2).role(), "image");
  EXPECT_EQ(resp.files(2).name(), "cumberland.pgm");
  EXPECT_EQ(MapContentSha256(set), sha) << "the bytes sent are not the bytes hashed";
  auto rebuilt = BuildMapBundle(set);
  ASSERT_TRUE(rebuilt.ok()) << rebuilt.status().message();
  EXPECT_EQ(rebuilt.value()->sources().size(), 3u);

  req.set_name("atlantis");
  EXPECT_EQ(maps_->GetMapBundle(nullptr, &req, &resp).error_code(), grpc::StatusCode::NOT_FOUND);
  req.set_name("../cumberland");
  const grpc::Status bad = maps_->GetMapBundle(nullptr, &req, &resp);
  EXPECT_EQ(bad.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_EQ(bad.error_message().rfind("name: ", 0), 0u) << bad.error_message();
}

TEST_F(WorkerServiceTest, AResultRunOnAnotherCopyOfTheMapIsNotStoredAndCountsAgainstTheWorker) {
  const v1::ClaimTrialsResponse c = Claim(worker_, 3);
  ASSERT_EQ(Trials(c), 3);
  const std::string sha = c.map_sha256().at("cumberland");
  EXPECT_EQ(Report(0, std::string(64, 'b')).stored(), 0);  // another copy
  EXPECT_EQ(Report(1, "").stored(), 0);                    // none named
  auto t = state_->store().GetTrial(sweep_, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased);
  v1::WorkerInfo w = Info(worker_);
  EXPECT_FALSE(w.healthy());
  EXPECT_EQ(w.errors(), 2);
  EXPECT_NE(w.last_error().find("vigild's copy is " + sha), std::string::npos) << w.last_error();
  EXPECT_EQ(state_->store().Stats().worker_errors, 2);

  // On vigild's copy: stored, with its hash, and the worker is healthy again.
  EXPECT_EQ(Report(2, sha).stored(), 1);
  t = state_->store().GetTrial(sweep_, 2);
  ASSERT_TRUE(t.ok());
  ASSERT_TRUE(t->row.has_value());
  EXPECT_EQ(t->row->map_sha256, sha);
  w = Info(worker_);
  EXPECT_TRUE(w.healthy());
  EXPECT_EQ(w.recent_errors(), 0);
  EXPECT_EQ(w.errors(), 2);
}

TEST_F(WorkerServiceTest, AWorkersOwnErrorsReleaseItsTrialsUnchargedThenItsClaimsArePausedWithAReason) {
  for (int round = 1; round <= 2; ++round) {
    const v1::ClaimTrialsResponse c = Claim(worker_, 3);
    ASSERT_EQ(Trials(c), 3) << "round " << round;
    v1::ReleaseTrialsRequest req;
    req.set_worker_id(worker_);
    for (const v1::TrialRef& r : Refs(c)) {
      *req.add_trials() = r;
      EXPECT_EQ(r.attempt(), 1) << "a release with an error counted as an attempt";
    }
    req.set_worker_error("map cumberland: out of memory on this worker");
    v1::ReleaseTrialsResponse resp;
    ASSERT_TRUE(workers_->ReleaseTrials(nullptr, &req, &resp).ok());
  }
  auto info = state_->store().GetSweep(sweep_);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->queued, 3);
  EXPECT_EQ(info->failed, 0);
  const v1::WorkerInfo w = Info(worker_);
  EXPECT_FALSE(w.healthy());
  EXPECT_EQ(w.recent_errors(), 2);
  EXPECT_EQ(w.last_error(), "map cumberland: out of memory on this worker");
  EXPECT_GT(w.paused_until_unix_ms(), ServerState::NowMs());

  // Two in a row: paused. Nothing for it, and it is told why; others are served.
  const v1::ClaimTrialsResponse paused = Claim(worker_, 3);
  EXPECT_EQ(Trials(paused), 0);
  EXPECT_NE(paused.paused_reason().find("gets no trials for"), std::string::npos) << paused.paused_reason();
  EXPECT_NE(paused.paused_reason().find("out of memory"), std::string::npos) << paused.paused_reason();
  EXPECT_GT(paused.retry_after_ms(), 0);
  EXPECT_EQ(Trials(Claim(Register("other"), 3)), 3);
}

// Claims in ranges: runs of consecutive trials at one attempt, each with
// the seed vigild plans for its first trial, and each sweep's plan once,
// from which the worker decodes every trial exactly as vigild plans it.
TEST_F(WorkerServiceTest, RangeClaimsSplitAtAttemptsAndCarryEachSweepsPlanOnceDecodingAsVigildPlans) {
  auto claim = [&](std::int64_t worker, int n, std::vector<std::int64_t> planned) {
    v1::ClaimTrialsRequest req;
    req.set_worker_id(worker);
    req.set_max_trials(n);
    for (std::int64_t id : planned) req.add_planned_sweeps(id);
    v1::ClaimTrialsResponse resp;
    const grpc::Status s = workers_->ClaimTrials(nullptr, &req, &resp);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return resp;
  };
  auto plan = state_->Plan(sweep_);
  ASSERT_TRUE(plan.ok());
  const v1::ClaimTrialsResponse first = claim(worker_, 3, {});
  ASSERT_EQ(first.ranges_size(), 1);
  const v1::TrialRange& r = first.ranges(0);
  EXPECT_EQ(r.sweep_id(), sweep_);
  EXPECT_EQ(r.first(), 0);
  EXPECT_EQ(r.count(), 3);
  EXPECT_EQ(r.attempt(), 1);
  EXPECT_EQ(r.first_seed(), plan.value()->Trial(0).params.seed);
  EXPECT_FALSE(r.send_telemetry());
  EXPECT_EQ(first.map_sha256().at("cumberland"), state_->MapSha256("cumberland"));
  ASSERT_EQ(first.plans().count(sweep_), 1u);
  const v1::SweepPlanSource& source = first.plans().at(sweep_);
  EXPECT_EQ(source.spec_json(), kSpec);
  EXPECT_EQ(source.total(), 3);
  ASSERT_EQ(source.map_sources().count("cumberland"), 1u);
  const auto& names = source.map_sources().at("cumberland").names();
  EXPECT_EQ(std::vector<std::string>(names.begin(), names.end()), state_->SourcesOf("cumberland").value());

  // Decoded by the worker's PlanSweep: the parameters vigild plans.
  auto decoded = worker::PlanSweep(sweep_, source);
  ASSERT_TRUE(decoded.ok()) << decoded.status().message();
  for (std::uint64_t i = 0; i < 3; ++i) {
    const SweepTrial mine = decoded.value()->Trial(i), theirs = plan.value()->Trial(i);
    EXPECT_EQ(TrialParamsJson(mine.params, mine.repeat), ParamsJson(theirs.params, theirs.repeat)) << "trial " << i;
  }

  // Trial 1 failed once by its own fault (attempt 1 spent), 0 and 2 given
  // back uncharged: the next claim is three runs, 1 at attempt 2, and no
  // plan for a worker that says it has it.
  ASSERT_TRUE(state_->store().Fail(worker_, sweep_, 1, "bad", 5, ServerState::NowMs()).ok());
  ASSERT_TRUE(state_->store().Release(worker_, {{sweep_, 0, 1}, {sweep_, 2, 1}}).ok());
  const std::int64_t other = Register("other");
  const v1::ClaimTrialsResponse again = claim(other, 3, {sweep_});
  ASSERT_EQ(again.ranges_size(), 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(again.ranges(i).first(), i);
    EXPECT_EQ(again.ranges(i).count(), 1);
    EXPECT_EQ(again.ranges(i).attempt(), i == 1 ? 2 : 1) << "range " << i;
    EXPECT_EQ(again.ranges(i).first_seed(), plan.value()->Trial(static_cast<std::uint64_t>(i)).params.seed);
  }
  EXPECT_EQ(again.plans_size(), 0) << "a plan sent to a worker that has it";
}

// Guided self-scheduling: a claim gets at most its worker's share, by
// threads, of what is queued among itself and the workers holding leases;
// a worker alone gets what it asks for.
TEST_F(WorkerServiceTest, ClaimsGetTheirWorkersShareOfWhatIsQueuedAmongTheWorkersHoldingLeases) {
  constexpr const char* kBig = R"({"name": "big", "base_seed": 1, "repeats": 334,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [1, 2, 3]}})";
  auto id = state_->store().CreateSweep("big", kBig, 1002, false, ServerState::NowMs());
  ASSERT_TRUE(id.ok());
  // The fixture's 3 trials and these 1,002: worker_ alone gets what it asks.
  EXPECT_EQ(Trials(Claim(worker_, 600)), 600);
  // A worker of 3 threads, worker_ (1 thread) holding leases: 3/4 of the 405 left.
  v1::RegisterWorkerRequest reg;
  reg.set_name("three");
  reg.set_threads(3);
  reg.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
  v1::RegisterWorkerResponse three;
  ASSERT_TRUE(workers_->RegisterWorker(nullptr, &reg, &three).ok());
  EXPECT_EQ(Trials(Claim(three.worker_id(), 1000)), 304);  // ceil(405 * 3 / 4)
  EXPECT_EQ(Trials(Claim(worker_, 1000)), 26);             // ceil(101 * 1 / 4)
  EXPECT_EQ(Trials(Claim(three.worker_id(), 1000)), 57);   // ceil(75 * 3 / 4)
  // Then ever smaller claims, at least one trial each, to the last.
  for (int left = 18; left > 0;) {
    const int got = Trials(Claim(worker_, 1000));
    ASSERT_GE(got, 1) << left << " left";
    ASSERT_LE(got, (left + 3) / 4) << left << " left";
    left -= got;
  }
  EXPECT_EQ(Trials(Claim(worker_, 1000)), 0);
}

// Results reported as numbers (TrialResult.outcome): vigild writes the line
// and the row from the trial as planned, exactly what `vigil sweep run`
// writes, and refuses numbers no trial of those parameters can have.
TEST_F(WorkerServiceTest, ResultsReportedAsNumbersAreStoredAsThePlannedTrialsLineOrRefusedByField) {
  const std::string sha = state_->MapSha256("cumberland");
  auto plan = state_->Plan(sweep_);
  ASSERT_TRUE(plan.ok());
  auto found = [&](std::int64_t index) {
    const SweepTrial t = plan.value()->Trial(static_cast<std::uint64_t>(index));
    TrialResult r;
    r.idleness = 12.345678901234;
    r.max_idleness = 40.5;
    r.node_idleness.assign(Nodes(), 1.5);
    r.node_idleness[1] = 0;
    r.node_idleness[2] = 33.25;
    r.onset = 450;
    r.found = true;
    r.found_step = 1050;
    r.ttf = 600;
    r.found_by = "searcher";
    r.search_steps = 4242;
    r.robot_role_switches.assign(t.params.n, 0);
    r.robot_search_steps.assign(t.params.n, 0);
    r.robot_search_steps[0] = 4242;
    EXPECT_LE(r.found_step, t.params.steps);
    return r;
  };
  auto report = [&](std::int64_t index, const TrialResult& r, const std::string& map_sha) {
    v1::ReportResultsRequest req;
    req.set_worker_id(worker_);
    FillTrialOutcome(sweep_, index, r, map_sha, req.add_results());
    EXPECT_FALSE(req.results(0).has_outcome() && !req.results(0).csv_line().empty());
    v1::ReportResultsResponse resp;
    const grpc::Status s = workers_->ReportResults(nullptr, &req, &resp);
    EXPECT_TRUE(s.ok()) << s.error_message();
    return resp.stored();
  };

  // Results are stored for trials that were leased (to anyone).
  ASSERT_EQ(Trials(Claim(worker_, 3)), 3);
  // Stored: the line is byte for byte TrialCsvLine's of the planned trial.
  ASSERT_EQ(report(0, found(0), sha), 1);
  auto trial = state_->store().GetTrial(sweep_, 0);
  ASSERT_TRUE(trial.ok());
  ASSERT_EQ(trial->state, TrialPhase::kDone);
  const SweepTrial t0 = plan.value()->Trial(0);
  EXPECT_EQ(trial->csv_line, TrialCsvLine(0, t0.params, t0.repeat, found(0), sha));
  ASSERT_TRUE(trial->row.has_value());
  EXPECT_EQ(trial->row->k, t0.params.k);
  EXPECT_EQ(trial->row->seed, t0.params.seed);
  EXPECT_EQ(trial->row->ttf, 600);
  EXPECT_TRUE(trial->row->found);
  EXPECT_EQ(trial->row->map_sha256, sha);

  // Refused, each naming its field; nothing stored, the worker is charged.
  struct Bad {
    const char* field;
    std::function<void(TrialResult&)> spoil;
  };
  const std::vector<Bad> bad = {
      {"outcome.idleness", [](TrialResult& r) { r.idleness = std::nan(""); }},
      {"outcome.max_idleness", [](TrialResult& r) { r.max_idleness = 1; }},
      {"outcome.onset", [](TrialResult& r) { r.onset = -1; }},
      {"outcome.ttf", [](TrialResult& r) { r.ttf = 601; }},
      {"outcome.found_step", [](TrialResult& r) { r.found = false; }},
      {"outcome.found_by", [](TrialResult& r) { r.found_by = "x\ny"; }},
      {"outcome.search_steps", [](TrialResult& r) { r.search_steps = -5; }},
      {"outcome.role_switches", [](TrialResult& r) { r.role_switches = 1; r.robot_role_switches[0] = 1; }},
      {"outcome.robot_search_steps", [](TrialResult& r) { r.robot_search_steps.pop_back(); }},
      {"outcome.robot_role_switches", [](TrialResult& r) { r.robot_role_switches.clear(); }},
      {"outcome.node_idleness", [](TrialResult& r) { r.node_idleness.back() = INFINITY; }},
      // Within what the trial's parameters allow: no idleness above its
      // 2,000 steps, the onset in its window, at most n × steps
      // robot-steps of search, one idleness per node of the map.
      {"outcome.idleness", [](TrialResult& r) { r.idleness = r.max_idleness = 1e308; }},
      {"outcome.max_idleness", [](TrialResult& r) { r.max_idleness = 2001; }},
      {"outcome.onset", [](TrialResult& r) {
         r.onset = 399;
         r.ttf = r.found_step - r.onset;
       }},
      {"outcome.search_steps", [](TrialResult& r) { r.search_steps = 2147483647; }},
      {"outcome.node_idleness", [](TrialResult& r) { r.node_idleness.resize(400000, 1.0); }},
      {"outcome.node_idleness", [](TrialResult& r) { r.node_idleness.pop_back(); }},
      {"outcome.node_idleness", [](TrialResult& r) { r.node_idleness[0] = 2000.5; }},
  };
  for (const Bad& b : bad) {
    TrialResult r = found(1);
    b.spoil(r);
    EXPECT_EQ(report(1, r, sha), 0) << b.field;
    const v1::WorkerInfo w = Info(worker_);
    EXPECT_NE(w.last_error().find(std::string("trial 1: ") + b.field + ":"), std::string::npos)
        << b.field << " / " << w.last_error();
  }
  // Another copy of the map: refused too.
  EXPECT_EQ(report(1, found(1), std::string(64, 'a')), 0);
  EXPECT_NE(Info(worker_).last_error().find("but vigild's copy is " + sha), std::string::npos);
  auto still = state_->store().GetTrial(sweep_, 1);
  ASSERT_TRUE(still.ok());
  EXPECT_NE(still->state, TrialPhase::kDone);

  // Not found, censored: stored with empty found_step and found_by columns.
  TrialResult censored = found(2);
  censored.found = false;
  censored.found_step = -1;
  censored.found_by = "";
  censored.ttf = plan.value()->Trial(2).params.steps - censored.onset;
  ASSERT_EQ(report(2, censored, sha), 1);
  auto t2 = state_->store().GetTrial(sweep_, 2);
  ASSERT_TRUE(t2.ok());
  const std::vector<std::string> fields = SplitCsvRecord(t2->csv_line);
  const std::vector<std::string> names = SplitCsvRecord(TrialCsvHeader());
  ASSERT_EQ(fields.size(), names.size());
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "found_step" || names[i] == "found_by") {
      EXPECT_EQ(fields[i], "") << names[i];
    }
    if (names[i] == "found") {
      EXPECT_EQ(fields[i], "false");
    }
  }
  // A trial the sweep does not have: ignored, not stored, not charged.
  const std::int64_t errors = Info(worker_).errors();
  EXPECT_EQ(report(99, found(0), sha), 0);
  EXPECT_EQ(Info(worker_).errors(), errors);
}

// A claim that finds nothing queued waits (wait_ms) for trials: trials given
// back, or a new sweep, are leased to it at once rather than at the
// worker's next poll; vigild's shutdown ends the wait.
class ClaimWaitTest : public WorkerServiceTest {
 protected:
  // ClaimTrials on a thread of its own, asked to wait up to 20 s.
  std::future<v1::ClaimTrialsResponse> WaitingClaim(std::int64_t worker) {
    return std::async(std::launch::async, [this, worker] {
      ServerState::InProcessAdmission admitted;  // per thread
      v1::ClaimTrialsRequest req;
      req.set_worker_id(worker);
      req.set_max_trials(10);
      req.set_wait_ms(20000);
      v1::ClaimTrialsResponse resp;
      const grpc::Status s = workers_->ClaimTrials(nullptr, &req, &resp);
      EXPECT_TRUE(s.ok()) << s.error_message();
      return resp;
    });
  }
  // True once `n` claims are waiting (polled; false after 10 s).
  bool Waiting(int n) {
    for (int i = 0; i < 2000; ++i) {
      if (state_->claim_waits().waiting() == n) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
  }
};

TEST_F(ClaimWaitTest, AWaitingClaimTakesTrialsGivenBackAndANewSweepsTrialsAtOnce) {
  const v1::ClaimTrialsResponse all = Claim(worker_, 3);
  ASSERT_EQ(Trials(all), 3);
  const v1::TrialRef given_back = Refs(all)[1];
  const std::int64_t idle = Register("idle");

  // Trials given back: the waiting claim gets them.
  auto first = WaitingClaim(idle);
  ASSERT_TRUE(Waiting(1)) << "the claim did not wait for trials";
  v1::ReleaseTrialsRequest release;
  release.set_worker_id(worker_);
  *release.add_trials() = given_back;
  v1::ReleaseTrialsResponse released;
  ASSERT_TRUE(workers_->ReleaseTrials(nullptr, &release, &released).ok());
  ASSERT_EQ(first.wait_for(std::chrono::seconds(10)), std::future_status::ready) << "the wait did not end";
  const v1::ClaimTrialsResponse got = first.get();
  ASSERT_EQ(Trials(got), 1);
  EXPECT_EQ(got.ranges(0).first(), given_back.index());
  EXPECT_EQ(state_->claim_waits().waiting(), 0);

  // A new sweep: the waiting claim leases its trials.
  auto second = WaitingClaim(idle);
  ASSERT_TRUE(Waiting(1));
  SweepServiceImpl sweeps(*state_);
  v1::CreateSweepRequest create;
  create.set_spec_json(kSpec);
  v1::CreateSweepResponse created;
  const grpc::Status s = sweeps.CreateSweep(nullptr, &create, &created);
  ASSERT_TRUE(s.ok()) << s.error_message();
  ASSERT_EQ(second.wait_for(std::chrono::seconds(10)), std::future_status::ready) << "the wait did not end";
  const v1::ClaimTrialsResponse fresh = second.get();
  // Its fair share of the 3: worker_ still holds leases (FairShare).
  ASSERT_EQ(Trials(fresh), 2);
  EXPECT_EQ(fresh.ranges(0).sweep_id(), created.sweep().id());
}

TEST_F(ClaimWaitTest, ShutdownEndsEveryWaitAndLaterClaimsAnswerAtOnce) {
  ASSERT_EQ(Trials(Claim(worker_, 3)), 3);
  auto waiting = WaitingClaim(Register("idle"));
  ASSERT_TRUE(Waiting(1));
  state_->claim_waits().Stop();
  ASSERT_EQ(waiting.wait_for(std::chrono::seconds(10)), std::future_status::ready) << "Stop() did not end the wait";
  EXPECT_EQ(Trials(waiting.get()), 0);
  // After Stop() a claim asked to wait answers at once: it never waits.
  auto after = WaitingClaim(Register("late"));
  ASSERT_EQ(after.wait_for(std::chrono::seconds(10)), std::future_status::ready);
  EXPECT_EQ(Trials(after.get()), 0);
  EXPECT_EQ(state_->claim_waits().waiting(), 0);
}


// A result is taken only from a worker its trial was leased to. Another
// worker's is refused, said so in the response, and charged to no one:
// the trial keeps its lease and its holder's result is stored after.
TEST_F(WorkerServiceTest, ResultForATrialLeasedToAnotherWorkerIsRefusedAndChargesNoOne) {
  ASSERT_EQ(Trials(Claim(worker_, 3)), 3);
  const std::int64_t holder = worker_;
  worker_ = Register("other");
  v1::ReportResultsResponse r = Report(0, state_->MapSha256("cumberland"));
  EXPECT_EQ(r.stored(), 0);
  EXPECT_EQ(r.refused(), 1);
  const v1::WorkerInfo other = Info(worker_);
  EXPECT_TRUE(other.healthy());
  EXPECT_EQ(other.errors(), 0);
  auto t = state_->store().GetTrial(sweep_, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased);
  EXPECT_EQ(t->worker_id, holder);
  EXPECT_EQ(t->attempts, 1);
  worker_ = holder;
  r = Report(0, state_->MapSha256("cumberland"));
  EXPECT_EQ(r.stored(), 1);
  EXPECT_EQ(r.refused(), 0);
}

// One protocol: a worker that sends no protocol_version (0, as one built
// without the field does) or another than WORKER_PROTOCOL_RANGES is refused
// with FAILED_PRECONDITION naming the version vigild speaks and the one it
// sent, and nothing is registered.
TEST_F(WorkerServiceTest, RegisterWorkerOfAnotherProtocolVersionIsRefusedNamingTheVersionAndRegistersNothing) {
  ServerOptions o = state_->options();
  o.db_path = (dir_ / "versions.db").string();
  auto store = ExperimentStore::Open(o.db_path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  ServerState fresh(o, std::move(store).value());
  WorkerServiceImpl service(fresh);
  auto listed = [&] {
    v1::ListWorkersRequest req;
    v1::ListWorkersResponse resp;
    EXPECT_TRUE(service.ListWorkers(nullptr, &req, &resp).ok());
    return resp.workers_size();
  };
  for (int version : {0, 1, 3, 7}) {
    v1::RegisterWorkerRequest req;
    req.set_name("old");
    req.set_host("h");
    req.set_threads(2);
    if (version != 0) req.set_protocol_version(static_cast<v1::WorkerProtocol>(version));
    v1::RegisterWorkerResponse resp;
    const grpc::Status s = service.RegisterWorker(nullptr, &req, &resp);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::FAILED_PRECONDITION) << version;
    EXPECT_NE(s.error_message().find("worker protocol 2 "), std::string::npos) << s.error_message();
    EXPECT_NE(s.error_message().find("the worker sent " + std::to_string(version) + ":"), std::string::npos)
        << s.error_message();
    EXPECT_EQ(s.error_message().rfind("protocol_version: ", 0), 0u) << s.error_message();
    EXPECT_EQ(resp.worker_id(), 0) << version;
    EXPECT_EQ(listed(), 0) << "version " << version << " registered a worker";
  }
  v1::RegisterWorkerRequest req;
  req.set_name("new");
  req.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
  v1::RegisterWorkerResponse resp;
  ASSERT_TRUE(service.RegisterWorker(nullptr, &req, &resp).ok());
  EXPECT_GT(resp.worker_id(), 0);
  EXPECT_EQ(listed(), 1);
}

// A result without an outcome (a CSV line and columns, say, even the very
// line vigild would write) is refused, counted as refused and charged to
// the worker, naming the missing field; the batch's other results are
// stored.
TEST_F(WorkerServiceTest, AResultWithoutAnOutcomeIsRefusedAndTheBatchsOtherResultsAreStored) {
  ASSERT_EQ(Trials(Claim(worker_, 3)), 3);
  const std::string sha = state_->MapSha256("cumberland");
  auto plan = state_->Plan(sweep_);
  ASSERT_TRUE(plan.ok());
  const SweepTrial t0 = plan.value()->Trial(0);
  TrialRow row = MakeTrialRow(t0.params, t0.repeat, Censored(0));
  row.map_sha256 = sha;
  v1::ReportResultsRequest req;
  req.set_worker_id(worker_);
  FillTrialResult(sweep_, 0, row, TrialCsvLine(t0.index, t0.params, t0.repeat, Censored(0), sha), req.add_results());
  ASSERT_FALSE(req.results(0).has_outcome());
  FillTrialOutcome(sweep_, 1, Censored(1), sha, req.add_results());
  FillTrialOutcome(sweep_, 2, Censored(2), sha, req.add_results());
  v1::ReportResultsResponse resp;
  const grpc::Status s = workers_->ReportResults(nullptr, &req, &resp);
  ASSERT_TRUE(s.ok()) << s.error_message();
  EXPECT_EQ(resp.stored(), 2);
  EXPECT_EQ(resp.refused(), 1);
  EXPECT_EQ(resp.duplicates(), 0);
  auto t = state_->store().GetTrial(sweep_, 0);
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->state, TrialPhase::kLeased) << "a result without an outcome was stored";
  for (std::int64_t i : {1, 2}) {
    t = state_->store().GetTrial(sweep_, i);
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t->state, TrialPhase::kDone) << "trial " << i;
  }
  const v1::WorkerInfo w = Info(worker_);
  EXPECT_EQ(w.errors(), 1);
  EXPECT_NE(w.last_error().find("sweep " + std::to_string(sweep_) + " trial 0: outcome: missing"), std::string::npos)
      << w.last_error();
}

// Registration is bounded: beyond --max-workers workers heard from within
// --forget-workers-ms, RESOURCE_EXHAUSTED, naming the flag, and nothing is
// stored; one that leaves makes room.
TEST_F(WorkerServiceTest, RegistrationBeyondMaxWorkersIsResourceExhausted) {
  ServerOptions o = state_->options();
  o.db_path = (dir_ / "capped.db").string();
  o.workers.max_workers = 2;
  auto store = ExperimentStore::Open(o.db_path);
  ASSERT_TRUE(store.ok()) << store.status().message();
  ServerState capped(o, std::move(store).value());
  WorkerServiceImpl service(capped);
  auto reg = [&](const std::string& name, v1::RegisterWorkerResponse* resp) {
    v1::RegisterWorkerRequest req;
    req.set_name(name);
    req.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
    return service.RegisterWorker(nullptr, &req, resp);
  };
  v1::RegisterWorkerResponse a, b, c;
  ASSERT_TRUE(reg("a", &a).ok());
  ASSERT_TRUE(reg("b", &b).ok());
  const grpc::Status refused = reg("c", &c);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_NE(refused.error_message().find("--max-workers"), std::string::npos) << refused.error_message();
  v1::ListWorkersRequest list;
  v1::ListWorkersResponse listed;
  ASSERT_TRUE(service.ListWorkers(nullptr, &list, &listed).ok());
  EXPECT_EQ(listed.workers_size(), 2);
  v1::ReleaseTrialsRequest leave;
  leave.set_worker_id(a.worker_id());
  leave.set_leaving(true);
  v1::ReleaseTrialsResponse left;
  ASSERT_TRUE(service.ReleaseTrials(nullptr, &leave, &left).ok());
  EXPECT_TRUE(reg("c", &c).ok());
}

// `vigil workers` and the page: a worker not heard from within three
// heartbeat intervals is not connected (silent), nor is one that said it
// leaves, until it calls again.
TEST_F(WorkerServiceTest, SilentOrLeftWorkersAreNotConnected) {
  const std::int64_t heartbeat = state_->options().heartbeat_ms;
  ASSERT_LT(4 * heartbeat, state_->options().lease_ms);  // silent well before its lease would run out
  auto silent = state_->store().RegisterWorker("silent", "h", 1, ServerState::NowMs() - 4 * heartbeat);
  ASSERT_TRUE(silent.ok());
  EXPECT_FALSE(Info(silent.value()).connected());
  EXPECT_FALSE(Info(silent.value()).left());
  EXPECT_TRUE(Info(worker_).connected());

  v1::ReleaseTrialsRequest leave;
  leave.set_worker_id(worker_);
  leave.set_leaving(true);
  v1::ReleaseTrialsResponse left;
  ASSERT_TRUE(workers_->ReleaseTrials(nullptr, &leave, &left).ok());
  // It never held a lease: forgotten at once (not listed), so a later call
  // is NOT_FOUND (a worker registers again on that).
  v1::ListWorkersRequest list;
  v1::ListWorkersResponse listed;
  ASSERT_TRUE(workers_->ListWorkers(nullptr, &list, &listed).ok());
  for (const v1::WorkerInfo& w : listed.workers()) EXPECT_NE(w.id(), worker_);
  v1::HeartbeatRequest hb;
  hb.set_worker_id(worker_);
  v1::HeartbeatResponse hb_resp;
  EXPECT_EQ(workers_->Heartbeat(nullptr, &hb, &hb_resp).error_code(), grpc::StatusCode::NOT_FOUND);

  const std::int64_t busy = Register("busy");
  ASSERT_EQ(Trials(Claim(busy, 1)), 1);
  leave.set_worker_id(busy);
  ASSERT_TRUE(workers_->ReleaseTrials(nullptr, &leave, &left).ok());
  EXPECT_TRUE(Info(busy).left());
  EXPECT_FALSE(Info(busy).connected());
  hb.set_worker_id(busy);
  ASSERT_TRUE(workers_->Heartbeat(nullptr, &hb, &hb_resp).ok());
  EXPECT_TRUE(Info(busy).connected());
  EXPECT_FALSE(Info(busy).left());
}

}  // namespace
}  // namespace vigil::server
