// vigild's memory under sustained use, for real: a real vigild and two real
// vigil-workers on loopback, and round after round of what the web page
// and the CLI ask of it: a new sweep followed to its end by a watch, its
// results in both units, trial-table pages sorted and filtered, its
// configurations, a replay of one of its trials, and the results of every
// sweep so far. vigild's memory must level off at what its caches are
// configured to hold, whatever it has served: the RSS after round 2N is
// held to the RSS after round N. Small sweeps, so the whole runs in well
// under a minute; bench/soak_bench.sh runs the same with paper sweeps and
// prints the curve. Every wait is for a condition, and bounded.
#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "tests/process.h"
#include "tests/raw_socket.h"
#include "tests/test_util.h"
#include "tests/vigild_process.h"

namespace vigil {
namespace {

using Json = nlohmann::json;
using test_util::Process;
using test_util::Rss;
using test_util::ScratchDir;
using test_util::Vigild;

const std::string kToken = "soak-test-token";

// 7 k x 3 algorithms x 2 PM x 2 repeats = 84 short trials, a new base seed
// each round (so that no two sweeps share a report).
std::string RoundSpec(int round) {
  Json spec = Json::parse(R"({"repeats": 2, "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]},
    "fixed": {"steps": 700, "comm_range": 4}})");
  spec["name"] = std::string("soak ").append(std::to_string(round));
  spec["base_seed"] = round;
  return spec.dump();
}

class SoakTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string token = dir_.Write("token", kToken + "\n");
    // Caches small enough to be full after the first rounds: what they
    // hold then is fixed, and any later growth is something else.
    server_ = std::make_unique<Vigild>(dir_, std::vector<std::string>{"--token-file", token, "--report-cache-bytes",
                                                                       "262144", "--table-cache-bytes", "262144"});
    ASSERT_TRUE(server_->Start()) << server_->Log();
    for (int w = 0; w < 2; ++w) {
      workers_.push_back(std::make_unique<Process>(
          std::vector<std::string>{VIGIL_WORKER_PATH, "--server", server_->grpc_address(), "--threads", "1",
                                   "--token-file", token, "--map-path", VIGIL_SHARED_MAPS_DIR, "--name",
                                   std::string("soak-").append(std::to_string(w))},
          dir_.str() + "/worker" + std::to_string(w) + ".log"));
    }
  }
  void TearDown() override {
    for (auto& w : workers_) w->Kill(SIGTERM);
    for (auto& w : workers_) w->Wait(30);
  }
  httplib::Result Get(const std::string& path) const {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    cli.set_read_timeout(120, 0);
    return cli.Get(path, {{"Authorization", "Bearer " + kToken}});
  }
  // GET `path`: 200, and the body if it is not an event stream.
  void Ok(const std::string& path) const {
    auto r = Get(path);
    ASSERT_TRUE(r) << path;
    ASSERT_EQ(r->status, 200) << path << ": " << r->body.substr(0, 300);
  }
  // One round; the new sweep's id goes to ids_.
  void Round(int round) {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    cli.set_read_timeout(120, 0);
    const httplib::Headers auth = {{"Authorization", "Bearer " + kToken}};
    auto created = cli.Post("/api/v1/sweeps", auth, RoundSpec(round), "application/json");
    ASSERT_TRUE(created);
    ASSERT_EQ(created->status, 201) << created->body;
    const std::int64_t id = Json::parse(created->body, nullptr, false)["sweep"].value("id", std::int64_t{-1});
    ids_.push_back(id);
    const std::string sweep = "/api/v1/sweeps/" + std::to_string(id);
    // The watch: progress events until the sweep ends (the stream ends then).
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/events"));
    std::string state;
    test_util::WaitFor(
        [&] {
          auto r = Get(sweep);
          state = r ? Json::parse(r->body, nullptr, false)["sweep"].value("state", "") : "(no answer)";
          return state == "done";
        },
        30);
    ASSERT_EQ(state, "done") << server_->Log();
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/results?bootstrap=200"));
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/results?bootstrap=200&unit=configuration"));
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/trials?page_size=50&order_by=ttf%20desc"));
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/trials?page_size=20&filter=found%3Dtrue&offset=10"));
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/configurations"));
    ASSERT_NO_FATAL_FAILURE(Ok(sweep + "/trials/" + std::to_string(round % 84) + "/replay"));
    for (std::int64_t other : ids_) {
      ASSERT_NO_FATAL_FAILURE(Ok("/api/v1/sweeps/" + std::to_string(other) + "/results?bootstrap=200"));
    }
  }

  ScratchDir dir_;
  std::unique_ptr<Vigild> server_;
  std::vector<std::unique_ptr<Process>> workers_;
  std::vector<std::int64_t> ids_;
};

// Twelve rounds; RSS after the twelfth is held to RSS after the sixth.
TEST_F(SoakTest, MemoryLevelsOffAtWhatTheCachesHold) {
  constexpr int kHalf = 6;
  std::vector<double> rss_mb = {Rss(server_->pid()) / 1048576.0};
  for (int round = 1; round <= 2 * kHalf; ++round) {
    ASSERT_NO_FATAL_FAILURE(Round(round)) << "round " << round;
    rss_mb.push_back(Rss(server_->pid()) / 1048576.0);
  }
  std::string curve;
  for (double mb : rss_mb) curve.append(" ").append(std::to_string(static_cast<int>(mb + 0.5)));
  std::printf("[ info ] vigild RSS (MB) after each round:%s\n", curve.c_str());
  // The second half of the rounds adds at most a few MB to the first's:
  // the level the caches allow is reached in the first half (about 20 MB
  // over the start), and what is left is allocator noise of 1 MB or so a
  // round. A leak of a replay's planner (7 MB a round) adds 40 MB or more.
  if (test_util::kRssBudgetsHold) {
    EXPECT_LT(rss_mb[2 * kHalf] - rss_mb[kHalf], 12.0) << "RSS after each round (MB):" << curve;
  }
  EXPECT_TRUE(server_->running());
}

}  // namespace
}  // namespace vigil
