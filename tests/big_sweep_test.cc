// Big sweeps against a real vigild: specs
// whose grid is too large to enumerate, specs of a megabyte, and sweeps of
// a million trials being stored while workers claim. A real vigild on
// loopback ports, its SQLite file read through a connection of the test's
// own, gRPC through the generated stubs and REST through cpp-httplib. Each
// test says what would go wrong without its bound. Sizes are asserted in bytes, never
// times; every wait is for a condition, and bounded.
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <sqlite3.h>

#include <atomic>
#include <csignal>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "core/sweep_spec.h"
#include "core/trial_params.h"
#include "tests/process.h"
#include "tests/raw_socket.h"
#include "tests/test_util.h"
#include "tests/vigild_process.h"
#include "vigil/v1/vigil.grpc.pb.h"

namespace vigil {
namespace {

using Json = nlohmann::json;
using test_util::ScratchDir;
using test_util::Vigild;

const std::string kToken = "big-sweep-test-token";

// A spec on cumberland (N = 6, source open) with this grid and repeats.
Json Spec(const std::string& name, const Json& grid, int repeats = 1) {
  return Json{{"name", name},
              {"base_seed", 1},
              {"repeats", repeats},
              {"maps", Json::array({Json{{"map", "cumberland"}, {"n", {6}}, {"sources", {"open"}}}})},
              {"grid", grid}};
}

// One integer from the database, through a read-only connection of the test's own.
// Runs `sql` on the file (no vigild on it): true when it ran.
bool SqlExec(const std::string& db, const std::string& sql) {
  sqlite3* c = nullptr;
  bool ok = sqlite3_open(db.c_str(), &c) == SQLITE_OK &&
            sqlite3_exec(c, sql.c_str(), nullptr, nullptr, nullptr) == SQLITE_OK;
  sqlite3_close(c);
  return ok;
}

long long SqlInt(const std::string& db, const std::string& sql) {
  sqlite3* c = nullptr;
  long long v = -1;
  if (sqlite3_open_v2(db.c_str(), &c, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_busy_timeout(c, 10000);
    sqlite3_stmt* st = nullptr;
    if (sqlite3_prepare_v2(c, sql.c_str(), -1, &st, nullptr) == SQLITE_OK && sqlite3_step(st) == SQLITE_ROW) {
      v = sqlite3_column_int64(st, 0);
    }
    sqlite3_finalize(st);
  }
  sqlite3_close(c);
  return v;
}

class BigSweepTest : public ::testing::Test {
 protected:
  void Start(const std::vector<std::string>& extra = {}) {
    std::vector<std::string> args = {"--token-file", dir_.Write("token", kToken + "\n")};
    args.insert(args.end(), extra.begin(), extra.end());
    server_ = std::make_unique<Vigild>(dir_, args);
    ASSERT_TRUE(server_->Start()) << server_->Log();
    grpc::ChannelArguments ch;
    ch.SetMaxReceiveMessageSize(64 << 20);  // so that an oversized answer is seen and measured, not refused
    ch.SetMaxSendMessageSize(64 << 20);
    channel_ = grpc::CreateCustomChannel(server_->grpc_address(), grpc::InsecureChannelCredentials(), ch);
    sweeps_ = v1::SweepService::NewStub(channel_);
    workers_ = v1::WorkerService::NewStub(channel_);
  }
  std::unique_ptr<grpc::ClientContext> Ctx(std::chrono::milliseconds deadline = std::chrono::seconds(60)) const {
    auto c = std::make_unique<grpc::ClientContext>();
    c->set_deadline(std::chrono::system_clock::now() + deadline);
    c->AddMetadata("authorization", "Bearer " + kToken);
    return c;
  }
  grpc::Status Create(const std::string& spec, std::int64_t* id = nullptr) {
    v1::CreateSweepRequest req;
    req.set_spec_json(spec);
    v1::CreateSweepResponse resp;
    auto ctx = Ctx();
    grpc::Status st = sweeps_->CreateSweep(ctx.get(), req, &resp);
    if (id) *id = resp.sweep().id();
    return st;
  }
  std::int64_t Register() {
    v1::RegisterWorkerRequest req;
    req.set_name("test");
    req.set_host("loopback");
    req.set_threads(1);
    req.set_protocol_version(v1::WORKER_PROTOCOL_RANGES);
    v1::RegisterWorkerResponse resp;
    auto ctx = Ctx();
    EXPECT_TRUE(workers_->RegisterWorker(ctx.get(), req, &resp).ok());
    return resp.worker_id();
  }
  std::string Cli(const std::string& command) {
    return std::string(VIGIL_CLI_PATH) + " " + command + " --server " + server_->grpc_address() + " --token-file " +
           dir_.str() + "/token";
  }
  long long Sweeps() { return SqlInt(server_->db(), "SELECT count(*) FROM sweeps"); }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::SweepService::Stub> sweeps_;
  std::unique_ptr<v1::WorkerService::Stub> workers_;
};

// Every combination of grid axes is checked, without enumerating them, also
// above 10^6 combinations: a 1.2 M-trial spec of which 300 k trials cannot
// run (onset_max >= steps) must be refused naming the field, not accepted
// (201) to have its trials fail one by one.
TEST_F(BigSweepTest, GridOfMoreThanAMillionCombinationsWithInvalidOnesIsRefusedNamingTheField) {
  ASSERT_NO_FATAL_FAILURE(Start());
  // 1,000 steps x 1,200 onset_max: 1.2 M combinations, 1.2 M trials; those
  // with onset_max >= steps (about 300 k) cannot run.
  const Json bad = Spec("combinations", {{"k", {2}},
                                         {"steps", {{"from", 1000}, {"to", 1999}}},
                                         {"onset_max", {{"from", 500}, {"to", 1699}}}});
  httplib::Client cli("127.0.0.1", server_->rest_port());
  cli.set_read_timeout(120, 0);
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  auto r = cli.Post("/api/v1/sweeps", auth, bad.dump(), "application/json");
  ASSERT_TRUE(r);
  EXPECT_EQ(r->status, 400) << r->body.substr(0, 500);
  const Json e = Json::parse(r->body, nullptr, false)["error"];
  EXPECT_EQ(e.value("field", ""), "/grid/onset_max") << r->body;
  EXPECT_NE(e.value("message", "").find("1699 must be before the last step (1000)"), std::string::npos) << r->body;
  // Nothing stored, and the server keeps serving.
  EXPECT_EQ(Sweeps(), 0);
  EXPECT_EQ(SqlInt(server_->db(), "SELECT count(*) FROM trials"), 0);
  auto list = cli.Get("/api/v1/sweeps", auth);
  ASSERT_TRUE(list);
  EXPECT_EQ(list->status, 200);
  // The same grid with every onset before the shortest trial is accepted
  // (checked by /expand, which stores nothing).
  const Json fine = Spec("combinations", {{"k", {2}},
                                          {"steps", {{"from", 1000}, {"to", 1999}}},
                                          {"onset_max", {{"from", 500}, {"to", 999}}}});
  auto ok = cli.Post("/api/v1/sweeps:expand", auth, fine.dump(), "application/json");
  ASSERT_TRUE(ok);
  EXPECT_EQ(ok->status, 200) << ok->body.substr(0, 500);
  EXPECT_EQ(Json::parse(ok->body, nullptr, false).value("total", 0), 500000) << ok->body.substr(0, 500);
}

// Big specs stay out of the small answers: two sweeps with 4 MB
// descriptions in ListSweeps would pass gRPC's 4 MB default and fail
// `vigil list` for everyone, and a 10 MB one would weigh on status, watch,
// export and every claim. Descriptions are bounded (10,000 bytes) and specs too (1 MiB); and the
// spec is only in the answers that ask for it (CreateSweep, GetSweep's
// FULL view), never in a list, a watch, a cancel or a claim.
TEST_F(BigSweepTest, BigSpecsStayOutOfListWatchAndClaimAndDescriptionsAreBounded) {
  ASSERT_NO_FATAL_FAILURE(Start({"--max-request-bytes", "12000000"}));
  // A 4 MB description: refused by its field, nothing stored.
  Json huge = Spec("described", {{"k", {2}}});
  huge["description"] = std::string(4'000'000, 'd');
  grpc::Status st = Create(huge.dump());
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("/description: at most 10000 bytes, got 4000000"), std::string::npos)
      << st.error_message().substr(0, 300);
  // A 10 MB spec, whatever makes it long: refused as a whole.
  Json padded_too_far = Spec("padded", {{"k", {2}}});
  st = Create(padded_too_far.dump() + std::string(10'000'000, ' '));
  EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  EXPECT_NE(st.error_message().find("over the limit of 1048576"), std::string::npos)
      << st.error_message().substr(0, 300);
  EXPECT_EQ(Sweeps(), 0);

  // Two legal sweeps of almost 1 MiB each (a full description, and
  // whitespace: legal JSON the store keeps byte for byte).
  std::vector<std::string> specs;
  for (const char* name : {"first", "second"}) {
    Json j = Spec(name, {{"k", {2}}});
    j["description"] = std::string(10'000, 'd');
    std::string text = j.dump();
    text.insert(text.size() - 1, std::string((1 << 20) - 64 - text.size(), ' '));
    specs.push_back(text);
    std::int64_t id = 0;
    st = Create(text, &id);
    ASSERT_TRUE(st.ok()) << st.error_message().substr(0, 300);
  }
  ASSERT_EQ(Sweeps(), 2);

  // ListSweeps: both sweeps, a few hundred bytes.
  {
    v1::ListSweepsRequest req;
    v1::ListSweepsResponse resp;
    auto ctx = Ctx();
    ASSERT_TRUE(sweeps_->ListSweeps(ctx.get(), req, &resp).ok());
    ASSERT_EQ(resp.sweeps_size(), 2);
    EXPECT_LT(resp.ByteSizeLong(), 1024u);
  }
  // GetSweep: the spec, exactly as sent, by default; not in the BASIC view.
  {
    v1::GetSweepRequest req;
    req.set_id(1);
    v1::GetSweepResponse full;
    auto ctx = Ctx();
    ASSERT_TRUE(sweeps_->GetSweep(ctx.get(), req, &full).ok());
    EXPECT_EQ(full.sweep().spec_json(), specs[0]);
    req.set_view(v1::SWEEP_VIEW_BASIC);
    v1::GetSweepResponse basic;
    auto ctx2 = Ctx();
    ASSERT_TRUE(sweeps_->GetSweep(ctx2.get(), req, &basic).ok());
    EXPECT_EQ(basic.sweep().spec_json(), "");
    EXPECT_EQ(basic.sweep().total(), 1);
    EXPECT_LT(basic.ByteSizeLong(), 4096u);  // the CSV header and the counts
    req.set_view(static_cast<v1::SweepView>(7));
    auto ctx3 = Ctx();
    v1::GetSweepResponse none;
    const grpc::Status bad_view = sweeps_->GetSweep(ctx3.get(), req, &none);
    EXPECT_EQ(bad_view.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_EQ(bad_view.error_message().rfind("view: ", 0), 0u) << bad_view.error_message();
  }
  // WatchSweep's first message.
  {
    v1::WatchSweepRequest req;
    req.set_id(2);
    auto ctx = Ctx();
    auto reader = sweeps_->WatchSweep(ctx.get(), req);
    v1::SweepProgress p;
    ASSERT_TRUE(reader->Read(&p));
    EXPECT_EQ(p.sweep().id(), 2);
    EXPECT_LT(p.ByteSizeLong(), 1024u);
    ctx->TryCancel();
  }
  // A claim: one trial of the first sweep and a map hash, with the sweep's
  // plan (its spec, exactly as sent) once per worker; a claim of a worker
  // that has the plan is a few hundred bytes.
  {
    const std::int64_t worker = Register();
    v1::ClaimTrialsRequest req;
    req.set_worker_id(worker);
    req.set_max_trials(1);
    v1::ClaimTrialsResponse first;
    auto ctx = Ctx();
    ASSERT_TRUE(workers_->ClaimTrials(ctx.get(), req, &first).ok());
    ASSERT_EQ(first.ranges_size(), 1);
    EXPECT_EQ(first.ranges(0).sweep_id(), 1);
    EXPECT_EQ(first.ranges(0).count(), 1);
    ASSERT_EQ(first.plans().count(1), 1u);
    EXPECT_EQ(first.plans().at(1).spec_json(), specs[0]);
    req.add_planned_sweeps(1);
    req.add_planned_sweeps(2);
    req.set_worker_id(Register());
    v1::ClaimTrialsResponse planned;
    auto ctx2 = Ctx();
    ASSERT_TRUE(workers_->ClaimTrials(ctx2.get(), req, &planned).ok());
    ASSERT_EQ(planned.ranges_size(), 1);
    EXPECT_EQ(planned.ranges(0).sweep_id(), 2);
    EXPECT_EQ(planned.plans_size(), 0);
    EXPECT_LT(planned.ByteSizeLong(), 4096u);
  }
  // And the CLI, with gRPC's default 4 MB limit on what it receives.
  for (const std::string& command : {std::string("list"), std::string("status 2")}) {
    const auto out = test_util::RunCommand(Cli(command));
    EXPECT_EQ(out.exit_code, 0) << command << ": " << out.out.substr(0, 500);
    EXPECT_NE(out.out.find("second"), std::string::npos) << command << ": " << out.out.substr(0, 500);
  }
  // The REST view of one sweep still carries the spec, for the page.
  httplib::Client cli("127.0.0.1", server_->rest_port());
  auto one = cli.Get("/api/v1/sweeps/1", {{"Authorization", "Bearer " + kToken}});
  ASSERT_TRUE(one);
  EXPECT_EQ(one->status, 200);
  EXPECT_EQ(Json::parse(one->body, nullptr, false)["sweep"]["spec"].value("name", ""), "first");
}

// A big CreateSweep must not hold the store for long, and a claim whose
// caller gave up must lease nothing: a claim that commits after its
// deadline orphans its leases (held for nobody until they expire). The
// test claims one trial at a time, with a 1 s deadline, from
// a small sweep while a 1 M-trial sweep is being stored, and checks that
// every trial leased was leased to a claim that got its answer.
TEST_F(BigSweepTest, ClaimsDuringABigCreateSweepLeaseOnlyWhatTheirCallersReceive) {
  ASSERT_NO_FATAL_FAILURE(Start());
  std::int64_t small = 0;
  ASSERT_TRUE(Create(Spec("small", {{"k", {2}}}, 500).dump(), &small).ok());
  const std::int64_t worker = Register();

  std::atomic<bool> created{false};
  grpc::Status create_status;
  std::int64_t big = 0;
  std::thread creator([&] {
    create_status = Create(Spec("big", {{"k", {2}}}, 1'000'000).dump(), &big);
    created = true;
  });
  int received = 0, gave_up = 0, claims_while_storing = 0, ok_while_storing = 0;
  double slowest_ms = 0;
  for (int i = 0; i < 400 && !created; ++i) {
    const bool storing = SqlInt(server_->db(), "SELECT count(*) FROM sweeps") == 2;  // begun, not yet answered
    v1::ClaimTrialsRequest req;
    req.set_worker_id(worker);
    req.set_max_trials(1);
    v1::ClaimTrialsResponse resp;
    auto ctx = Ctx(std::chrono::milliseconds(1000));
    const auto t0 = std::chrono::steady_clock::now();
    const grpc::Status st = workers_->ClaimTrials(ctx.get(), req, &resp);
    slowest_ms = std::max(slowest_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    if (st.ok()) {
      for (const v1::TrialRange& r : resp.ranges()) {
        received += r.count();
        EXPECT_EQ(r.sweep_id(), small);
      }
    } else {
      EXPECT_EQ(st.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << st.error_message();
      ++gave_up;
    }
    if (storing && !created) {
      ++claims_while_storing;
      ok_while_storing += st.ok();
    }
  }
  creator.join();
  ASSERT_TRUE(create_status.ok()) << create_status.error_message();
  // Reported, not asserted: how claims fared while the sweep was stored.
  std::printf("[ info ] claims while storing: %d (%d answered), gave up: %d, slowest: %.0f ms\n",
              claims_while_storing, ok_while_storing, gave_up, slowest_ms);

  // What the store holds: exactly the leases the claims' callers received.
  // (A claim that committed after its caller gave up would show here as a
  // leased trial nobody got.) Asked after the create, through the store.
  v1::GetSweepRequest get;
  get.set_id(small);
  get.set_view(v1::SWEEP_VIEW_BASIC);
  v1::GetSweepResponse s;
  auto ctx = Ctx();
  ASSERT_TRUE(sweeps_->GetSweep(ctx.get(), get, &s).ok());
  EXPECT_EQ(s.sweep().leased(), received) << gave_up << " claims gave up";
  // Leased in ranges (one per claim) or as rows: as many as were received.
  EXPECT_EQ(SqlInt(server_->db(), "SELECT count(*) FROM trials WHERE state = 'leased'") +
                SqlInt(server_->db(), "SELECT coalesce(sum(end_idx - first_idx), 0) FROM lease_ranges"),
            received);
  EXPECT_EQ(SqlInt(server_->db(), "SELECT next_idx FROM sweeps WHERE id = " + std::to_string(small)), received);
  // The big sweep is whole: all queued, none leased, and no row per trial.
  EXPECT_EQ(SqlInt(server_->db(), "SELECT count(*) FROM trials WHERE sweep_id = " + std::to_string(big)), 0);
  EXPECT_EQ(SqlInt(server_->db(), "SELECT next_idx FROM sweeps WHERE id = " + std::to_string(big)), 0);
  EXPECT_EQ(SqlInt(server_->db(), "SELECT queued FROM sweep_counts WHERE sweep_id = " + std::to_string(big)),
            1'000'000);
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// A database written by a vigild of schema 4 or earlier, killed while a big
// sweep was being stored in chunks of trial rows, holds a sweep without its
// counts, some of its trials and its spec. The next vigild on the file
// removes them before serving, since the caller never learnt the sweep's
// id. (At schema 5 a sweep is one transaction of three rows: no kill
// leaves half.)
TEST_F(BigSweepTest, SweepAnOlderVigildLeftHalfStoredIsRemovedAtTheNextStart) {
  ASSERT_NO_FATAL_FAILURE(Start());
  const std::string db = server_->db();
  server_->Kill(SIGTERM);
  ASSERT_EQ(server_->Wait(10), 0);
  ASSERT_TRUE(SqlExec(db, "INSERT INTO sweeps (id, name, state, total, created_ms, next_idx) "
                          "VALUES (9, 'half', 'queued', 1000000, 5, 1000000); "
                          "INSERT INTO sweep_specs (sweep_id, spec_json) VALUES (9, '{}'); "
                          "INSERT INTO trials (sweep_id, idx) VALUES (9, 0), (9, 1), (9, 2)"));
  ASSERT_EQ(SqlInt(db, "SELECT count(*) FROM trials"), 3);

  std::filesystem::remove(dir_.str() + "/vigild.log");  // so that Start() reads the new vigild's addresses
  ASSERT_NO_FATAL_FAILURE(Start());
  EXPECT_EQ(SqlInt(db, "SELECT count(*) FROM sweeps"), 0);
  EXPECT_EQ(SqlInt(db, "SELECT count(*) FROM sweep_specs"), 0);
  EXPECT_EQ(SqlInt(db, "SELECT count(*) FROM trials"), 0);
  v1::ListSweepsRequest req;
  v1::ListSweepsResponse resp;
  auto ctx = Ctx();
  ASSERT_TRUE(sweeps_->ListSweeps(ctx.get(), req, &resp).ok());
  EXPECT_EQ(resp.sweeps_size(), 0);
  // And it takes new sweeps.
  std::int64_t id = 0;
  EXPECT_TRUE(Create(Spec("after", {{"k", {2}}}, 3).dump(), &id).ok());
  EXPECT_GE(id, 1);
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// Trial-table pages of a 9,000,000-trial sweep, none of which may build
// every trial's row (2.2 GB for this sweep). A page is made from the plan
// and a store read of its window, and sorts and
// filters over the never-leased tail are served from what every tail row
// has in common; what cannot be is a 400 naming the parameter. The pages
// hold done, leased and queued trials, each checked against the plan.
TEST_F(BigSweepTest, TrialTablePagesOfANineMillionTrialSweepCostWhatThePageShows) {
  ASSERT_NO_FATAL_FAILURE(Start());
  // 3 k x 3 algorithms x 1,000,000 repeats (the most a spec may ask).
  const Json spec = Spec("huge", {{"k", {0, 1, 2}}, {"algorithm", {"pso", "hcpso", "ecoli"}}}, 1'000'000);
  std::int64_t id = 0;
  ASSERT_TRUE(Create(spec.dump(), &id).ok());
  // The plan, decoded by the test's own copy of the expansion.
  auto parsed = ParseSweepSpec(spec.dump(), [](const std::string&) {
    return std::optional<std::vector<std::string>>(std::vector<std::string>{"open"});
  });
  ASSERT_TRUE(parsed.ok()) << parsed.status().message();
  const SweepPlan plan(parsed.value());
  ASSERT_EQ(plan.size(), 9'000'000u);

  // A real worker runs the first 30 trials and exits; a claim of the
  // test's own then leases the next 5 (a range): done, leased and queued.
  test_util::Process worker({VIGIL_WORKER_PATH, "--server", server_->grpc_address(), "--threads", "2",
                             "--token-file", dir_.str() + "/token", "--map-path", VIGIL_SHARED_MAPS_DIR, "--name",
                             "table-worker", "--max-trials", "30"},
                            dir_.str() + "/worker.log");
  ASSERT_EQ(worker.Wait(180), 0) << worker.Log();
  const std::string done_sql = "SELECT count(*) FROM trials WHERE state = 'done' AND sweep_id = " + std::to_string(id);
  const long long done = SqlInt(server_->db(), done_sql);
  ASSERT_EQ(done, 30) << worker.Log();
  {
    v1::ClaimTrialsRequest req;
    req.set_worker_id(Register());
    req.set_max_trials(5);
    v1::ClaimTrialsResponse resp;
    auto ctx = Ctx();
    ASSERT_TRUE(workers_->ClaimTrials(ctx.get(), req, &resp).ok());
    int leased = 0;
    for (const v1::TrialRange& r : resp.ranges()) leased += r.count();
    ASSERT_EQ(leased, 5);
  }
  httplib::Client cli("127.0.0.1", server_->rest_port());
  cli.set_read_timeout(60, 0);
  const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
  auto get = [&](const std::string& query) {
    auto r = cli.Get("/api/v1/sweeps/" + std::to_string(id) + "/trials?" + query, auth);
    EXPECT_TRUE(r) << query;
    return r ? std::make_pair(r->status, Json::parse(r->body, nullptr, false)) : std::make_pair(0, Json());
  };
  const std::int64_t idle = test_util::Rss(server_->pid());  // before any page

  // Each row's parameters and seed are trial i's as planned, and its state
  // the store's (30..34 leased to "test").
  auto check_row = [&](const Json& row) {
    const std::int64_t i = row.value("index", std::int64_t{-1});
    ASSERT_GE(i, 0);
    const SweepTrial t = plan.Trial(static_cast<std::uint64_t>(i));
    EXPECT_EQ(row.value("map", ""), t.params.map) << i;
    EXPECT_EQ(row.value("n", 0), t.params.n) << i;
    EXPECT_EQ(row.value("k", 0), t.params.k) << i;
    EXPECT_EQ(row.value("algorithm", ""), t.params.algorithm) << i;
    EXPECT_EQ(row.value("comm_range", ""), FormatTrialParam(t.params, "comm_range")) << i;
    EXPECT_EQ(row.value("source", ""), t.params.source) << i;
    EXPECT_EQ(row.value("repeat", -1), t.repeat) << i;
    EXPECT_EQ(row.value("seed_text", ""), std::to_string(t.params.seed)) << i;
    const std::string state = row.value("state", "");
    const std::string where = " WHERE sweep_id = " + std::to_string(id) + " AND idx = " + std::to_string(i);
    if (state == "done") {
      EXPECT_EQ(SqlInt(server_->db(), "SELECT count(*) FROM trials" + where + " AND state = 'done'"), 1) << i;
      EXPECT_EQ(row["ttf"].get<double>(), SqlInt(server_->db(), "SELECT ttf FROM trials" + where)) << i;
    } else {
      EXPECT_EQ(state, i >= 30 && i < 35 ? "leased" : "queued") << i;
      EXPECT_TRUE(row["ttf"].is_null()) << i;
      EXPECT_EQ(SqlInt(server_->db(), "SELECT count(*) FROM trials" + where + " AND state = 'done'"), 0) << i;
    }
  };

  // The first page: trials 0..99, some done, in index order.
  auto [status, first] = get("page_size=100");
  ASSERT_EQ(status, 200) << first.dump().substr(0, 300);
  EXPECT_EQ(first.value("total_size", 0), 9'000'000);
  ASSERT_EQ(first["trials"].size(), 100u);
  for (std::size_t i = 0; i < 100; ++i) {
    EXPECT_EQ(first["trials"][i].value("index", -1), static_cast<int>(i));
    check_row(first["trials"][i]);
  }
  // The last page, backwards.
  auto [status_last, last] = get("page_size=50&order_by=index%20desc");
  ASSERT_EQ(status_last, 200);
  ASSERT_EQ(last["trials"].size(), 50u);
  for (std::size_t i = 0; i < 50; ++i) {
    EXPECT_EQ(last["trials"][i].value("index", -1), 8'999'999 - static_cast<int>(i));
    EXPECT_EQ(last["trials"][i].value("state", ""), "queued");
    check_row(last["trials"][i]);
  }
  // Sorted by an outcome: the done trials first, by ttf descending (ties
  // by index), as the store orders them; then the others in index order.
  auto [status_sorted, sorted] = get("page_size=1000&order_by=ttf%20desc");
  ASSERT_EQ(status_sorted, 200) << sorted.dump().substr(0, 300);
  EXPECT_EQ(sorted.value("total_size", 0), 9'000'000);
  ASSERT_EQ(sorted["trials"].size(), 1000u);
  for (long long i = 0; i < 1000; ++i) {
    const Json& row = sorted["trials"][static_cast<std::size_t>(i)];
    check_row(row);
    if (i < done) {
      EXPECT_EQ(row.value("index", std::int64_t{-1}),
                SqlInt(server_->db(), "SELECT idx FROM trials WHERE state = 'done' AND sweep_id = " +
                                          std::to_string(id) + " ORDER BY ttf DESC, idx LIMIT 1 OFFSET " +
                                          std::to_string(i)));
    } else {
      EXPECT_TRUE(row["ttf"].is_null());
      if (i > done) {
        EXPECT_GT(row.value("index", 0), sorted["trials"][static_cast<std::size_t>(i - 1)].value("index", 0));
      }
    }
  }
  // Filtered: the done trials (counted exactly), and a window by index.
  auto [status_done, only_done] = get("page_size=1000&filter=state%3Ddone");
  ASSERT_EQ(status_done, 200) << only_done.dump().substr(0, 300);
  EXPECT_EQ(only_done.value("total_size", 0), done);
  for (const Json& row : only_done["trials"]) {
    EXPECT_EQ(row.value("state", ""), "done");
    check_row(row);
  }
  auto [status_window, window] = get("filter=index%3E%3D8999990%3Bindex!%3D8999995%3Bstate%3Dqueued");
  ASSERT_EQ(status_window, 200) << window.dump().substr(0, 300);
  EXPECT_EQ(window.value("total_size", 0), 9);
  ASSERT_EQ(window["trials"].size(), 9u);
  for (const Json& row : window["trials"]) {
    EXPECT_NE(row.value("index", 0), 8'999'995);
    EXPECT_GE(row.value("index", 0), 8'999'990);
    check_row(row);
  }
  // A parameter column over the 9 M never-leased trials: refused, naming it.
  for (const std::string& query : {std::string("filter=n%3D6"), std::string("order_by=seed")}) {
    auto [code, e] = get(query);
    EXPECT_EQ(code, 400) << query;
    const std::string field = query.substr(0, query.find('='));
    const Json error = e.is_object() ? e.value("error", Json::object()) : Json::object();
    EXPECT_EQ(error.value("field", ""), field) << e.dump().substr(0, 300);
    EXPECT_NE(error.value("message", "").find("9000000 trials"), std::string::npos) << e.dump().substr(0, 300);
  }
  const std::int64_t grown = test_util::Rss(server_->pid()) - idle;
  std::printf("[ info ] vigild RSS idle %.1f MB, after the pages +%.1f MB\n", idle / 1048576.0, grown / 1048576.0);
  if (test_util::kRssBudgetsHold) {
    EXPECT_LT(grown, 40 << 20);
  }
  EXPECT_TRUE(server_->running());
}

}  // namespace
}  // namespace vigil
