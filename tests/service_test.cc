// The service end to end, with real processes on loopback: vigild on an
// ephemeral port with a temporary SQLite file, vigil-worker processes, and
// the vigil CLI. Every sweep's exported results are compared with the same
// sweep run in one process (`vigil sweep run`): trials are pure functions of
// their parameters, so the bytes must match whatever happened on the way.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "tests/process.h"
#include "tests/process_checks.h"
#include "tests/test_util.h"

namespace vigil {
namespace {

using test_util::Process;
using test_util::ReadAll;
using test_util::RunCommand;
using test_util::ScratchDir;
using test_util::WaitFor;

const std::string kVigil = VIGIL_CLI_PATH;
const std::string kVigild = VIGILD_PATH;
const std::string kWorker = VIGIL_WORKER_PATH;
const std::string kMaps = VIGIL_SHARED_MAPS_DIR;

// 7 k x 3 algorithms x 2 PM x `repeats` trials on Cumberland, N = 6.
std::string Spec(int repeats, int steps = 2000) {
  return R"({"name": "svc", "base_seed": 77, "repeats": )" + std::to_string(repeats) +
         R"(, "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
  "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [true, false]},
  "fixed": {"steps": )" + std::to_string(steps) + R"(, "comm_range": 4}})";
}

class ServiceTest : public ::testing::Test {
 protected:
  void StartServer(const std::string& listen = "127.0.0.1:0", const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv{kVigild,   "--db",   dir_.str() + "/var/vigil.db", "--listen", listen, "--maps",
                                  kMaps,     "--lease-ms", "1500", "--heartbeat-ms", "300", "--http-listen",
                                  "127.0.0.1:0"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    server_ = std::make_unique<Process>(argv, dir_.str() + "/vigild.log");
    ASSERT_TRUE(server_->WaitForLog("listening on ")) << server_->Log();
    std::smatch m;
    const std::string log = server_->Log();
    std::regex re("listening on (127\\.0\\.0\\.1:[0-9]+)");
    std::string last;
    for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
      last = (*it)[1];
    }
    address_ = last;
    std::smatch rest;
    if (std::regex_search(log, rest, std::regex("rest api on (127\\.0\\.0\\.1:[0-9]+)"))) rest_address_ = rest[1];
  }
  std::unique_ptr<Process> StartWorker(const std::string& name, const std::vector<std::string>& extra = {}) {
    std::vector<std::string> argv{kWorker, "--server", address_, "--threads", "1", "--map-path", kMaps, "--name", name};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return std::make_unique<Process>(argv, dir_.str() + "/" + name + ".log");
  }
  // Runs the CLI against the server, with cli_options_ (a token, a CA).
  std::string Cli(const std::string& args, int* code = nullptr) {
    auto r = RunCommand(kVigil + " " + args + " --server " + address_ + cli_options_);
    if (code) *code = r.exit_code;
    return r.out;
  }
  nlohmann::json Status(std::int64_t id) {
    auto j = nlohmann::json::parse(Cli("status " + std::to_string(id) + " --format json"), nullptr, false);
    return j.is_discarded() ? nlohmann::json::object() : j;
  }
  std::int64_t Submit(const std::string& spec) {
    const std::string file = dir_.Write("spec-" + std::to_string(++specs_) + ".json", spec);
    int code = 0;
    const std::string out = Cli("submit " + file, &code);
    EXPECT_EQ(code, 0) << out;
    std::istringstream in(out);
    std::string line, last;
    while (std::getline(in, line)) {
      if (!line.empty()) last = line;
    }
    return std::atoll(last.c_str());
  }
  // Waits until the sweep is done; false after `seconds`.
  bool WaitDone(std::int64_t id, int seconds = 120) {
    return WaitFor([&] { return Status(id).value("state", "") == "done"; }, seconds, 100);
  }
  bool WaitDoneAtLeast(std::int64_t id, int n, int seconds = 60) {
    return WaitFor([&] { return Status(id).value("done", 0) >= n; }, seconds);
  }
  // The exported CSV's lines must be exactly the one-process run's.
  void ExpectSameAsLocalRun(std::int64_t id, const std::string& spec) {
    const std::string exported = dir_.str() + "/export.csv", local = dir_.str() + "/local.csv";
    int code = 0;
    const std::string out = Cli("export " + std::to_string(id) + " --out " + exported, &code);
    ASSERT_EQ(code, 0) << out;
    const std::string file = dir_.Write("local-spec.json", spec);
    auto r = RunCommand(kVigil + " sweep run " + file + " --out " + local + " --quiet --map-path " + kMaps);
    ASSERT_EQ(r.exit_code, 0) << r.out;
    const std::string a = ReadAll(exported), b = ReadAll(local);
    EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), std::count(b.begin(), b.end(), '\n'));
    EXPECT_TRUE(a == b) << "the service's results differ from the same trials run in one process";
  }

  ScratchDir dir_;
  std::unique_ptr<Process> server_;
  std::string address_, rest_address_;
  std::string cli_options_;
  int specs_ = 0;
};

// The HTTP status curl gets for `url` (with extra curl arguments).
int CurlStatus(const std::string& url, const std::string& args = "") {
  auto r = RunCommand("curl -s -o /dev/null -w '%{http_code}' " + args + " '" + url + "'");
  return std::atoi(r.out.c_str());
}

TEST_F(ServiceTest, TwoWorkersCompleteASweepExactlyOnceAndResultsMatchAnalyze) {
  StartServer();
  auto a = StartWorker("w1");
  auto b = StartWorker("w2");
  const std::string spec = Spec(4);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << server_->Log();
  const auto s = Status(id);
  EXPECT_EQ(s["done"], 168);
  EXPECT_EQ(s["total"], 168);
  EXPECT_EQ(s["failed"], 0);
  ExpectSameAsLocalRun(id, spec);
  // The served aggregate equals `vigil analyze` of the exported CSV.
  const std::string served = Cli("results " + std::to_string(id) + " --format json --bootstrap 300 --seed 5");
  auto offline = RunCommand(kVigil + " analyze " + dir_.str() + "/export.csv --format json --bootstrap 300 --seed 5");
  ASSERT_EQ(offline.exit_code, 0) << offline.out;
  EXPECT_EQ(served, offline.out);
  // And under the configuration unit.
  const std::string config_args = " --format json --bootstrap 200 --seed 3 --unit configuration --aggregate mean";
  const std::string served_config = Cli("results " + std::to_string(id) + config_args);
  auto offline_config = RunCommand(kVigil + " analyze " + dir_.str() + "/export.csv" + config_args);
  ASSERT_EQ(offline_config.exit_code, 0) << offline_config.out;
  EXPECT_EQ(served_config, offline_config.out);
  EXPECT_NE(served_config.find("\"unit\": \"configuration\""), std::string::npos);
}

// `vigil report --sweep ID` fetches the trials as `vigil export` does: its
// page and table are those of the report of the exported CSV, but for the
// line that says where the data came from. An unknown sweep writes nothing.
TEST_F(ServiceTest, ReportOfASweepIsTheReportOfItsExport) {
  StartServer();
  auto w = StartWorker("w1");
  const std::string spec = Spec(2);
  const std::int64_t id = Submit(spec);
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump();
  int code = 0;
  std::string out = Cli("report --sweep " + std::to_string(id) + " --out " + dir_.str() + "/remote --bootstrap 100", &code);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find(": 84 trials;"), std::string::npos) << out;
  out = Cli("export " + std::to_string(id) + " --out " + dir_.str() + "/export.csv", &code);
  ASSERT_EQ(code, 0) << out;
  auto local = RunCommand(kVigil + " report " + dir_.str() + "/export.csv --out " + dir_.str() + "/local --bootstrap 100");
  ASSERT_EQ(local.exit_code, 0) << local.out;
  auto same_but_source = [&](const std::string& file, const std::string& remote_src, const std::string& local_src) {
    std::string a = ReadAll(dir_.str() + "/remote/" + file), b = ReadAll(dir_.str() + "/local/" + file);
    ASSERT_NE(a.find(remote_src), std::string::npos) << file;
    a.replace(a.find(remote_src), remote_src.size(), local_src);
    EXPECT_TRUE(a == b) << file << " differs between the remote and the local report";
  };
  const std::string exported = dir_.str() + "/export.csv";
  same_but_source("comparison.json", "\"source\": \"sweep " + std::to_string(id) + "\"", "\"source\": \"" + exported + "\"");
  same_but_source("index.html", "Data: sweep " + std::to_string(id) + " &mdash;", "Data: " + exported + " &mdash;");

  out = Cli("report --sweep 999 --out " + dir_.str() + "/none --bootstrap 0", &code);
  EXPECT_EQ(code, 4) << out;
  EXPECT_FALSE(std::filesystem::exists(dir_.str() + "/none/index.html"));
}

TEST_F(ServiceTest, KilledWorkersTrialsComeBackAfterTheLease) {
  StartServer();
  auto a = StartWorker("w1");
  auto b = StartWorker("w2");
  const std::string spec = Spec(12);
  const std::int64_t id = Submit(spec);
  ASSERT_TRUE(WaitDoneAtLeast(id, 60)) << Status(id).dump();
  a->Kill(SIGKILL);
  a->Wait();
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump();
  EXPECT_EQ(Status(id)["done"], 504);
  ExpectSameAsLocalRun(id, spec);
}

TEST_F(ServiceTest, KilledServerRestartsOnTheSameDatabaseAndNothingIsLostOrDoubled) {
  StartServer();
  const std::string addr = address_;
  // Workers that call vigild every few trials, so that both meet the
  // outage (a worker with its default half second of work queued can sit
  // out a short one): what this test checks is that they ride it out.
  auto a = StartWorker("w1", {"--queue-ahead-ms", "0"});
  auto b = StartWorker("w2", {"--queue-ahead-ms", "0"});
  const std::string spec = Spec(12);
  const std::int64_t id = Submit(spec);
  ASSERT_TRUE(WaitDoneAtLeast(id, 60)) << Status(id).dump();
  const std::size_t a_seen = a->Log().size(), b_seen = b->Log().size();
  server_->Kill(SIGKILL);
  server_->Wait();
  // Down until both workers have met the outage (a call failed, retried).
  auto met_outage = [](Process& w, std::size_t from) { return w.Log().find("retrying in", from) != std::string::npos; };
  ASSERT_TRUE(WaitFor([&] { return met_outage(*a, a_seen) && met_outage(*b, b_seen); }, 60)) << a->Log() << b->Log();
  StartServer(addr);  // same file, same port: the workers reconnect
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << server_->Log();
  EXPECT_EQ(Status(id)["done"], 504);
  ExpectSameAsLocalRun(id, spec);
}

// A spec with variants through vigild and a worker: every stored trial has
// the parameters of its place in the union (static splits, then each
// policy over its own parameters and k), and a trial has the seed and the
// outcome it has in a plain grid of the same parameters.
TEST_F(ServiceTest, SweepWithVariantsStoresEachVariantsTrials) {
  StartServer();
  auto w = StartWorker("w1");
  const std::string common = R"("base_seed": 41, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [4], "sources": ["open"]}],
    "fixed": {"steps": 700, "comm_range": 4, "algorithm": "pso")";
  const std::string spec = R"({"name": "variants", )" + common + R"(},
    "grid": {"k": [0, 2], "pm": [true, false]},
    "variants": [{"roles": "static"},
                 {"roles": "give-up", "give_up_after": [50, 200], "k": [2, 4]},
                 {"roles": "recruit", "recruit_rssi": -60}]})";
  // The give-up variant's trials as a plain grid.
  const std::string plain = R"({"name": "plain", )" + common + R"(, "roles": "give-up"},
    "grid": {"k": [2, 4], "give_up_after": [50, 200], "pm": [true, false]}})";
  const std::int64_t id = Submit(spec);
  const std::int64_t plain_id = Submit(plain);
  ASSERT_GT(id, 0);
  ASSERT_GT(plain_id, 0);
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << server_->Log();
  ASSERT_TRUE(WaitDone(plain_id)) << Status(plain_id).dump();
  EXPECT_EQ(Status(id)["total"], 16);  // 2 k x 2 PM + 2 k x 2 give_up_after x 2 PM + 2 k x 2 PM
  EXPECT_EQ(Status(id)["failed"], 0);
  EXPECT_EQ(Status(plain_id)["total"], 8);

  auto get = [&](std::int64_t sweep, int index) {
    auto r = RunCommand("curl -s 'http://" + rest_address_ + "/api/v1/sweeps/" + std::to_string(sweep) + "/trials/" +
                        std::to_string(index) + "'");
    auto j = nlohmann::json::parse(r.out, nullptr, false);
    return j.is_discarded() ? nlohmann::json::object() : j.value("trial", nlohmann::json::object());
  };
  // The union in its order: variant, k, the axes by name (give_up_after
  // before pm), the repeat.
  struct Want {
    const char* roles;
    int k;
    const char* own;  // the variant's own parameter, or ""
    const char* value;
    bool pm;
  };
  const std::vector<Want> want = {
      {"static", 0, "", "", true},  {"static", 0, "", "", false}, {"static", 2, "", "", true},
      {"static", 2, "", "", false},
      {"give-up", 2, "give_up_after", "50", true},  {"give-up", 2, "give_up_after", "50", false},
      {"give-up", 2, "give_up_after", "200", true}, {"give-up", 2, "give_up_after", "200", false},
      {"give-up", 4, "give_up_after", "50", true},  {"give-up", 4, "give_up_after", "50", false},
      {"give-up", 4, "give_up_after", "200", true}, {"give-up", 4, "give_up_after", "200", false},
      {"recruit", 0, "recruit_rssi", "-60", true},  {"recruit", 0, "recruit_rssi", "-60", false},
      {"recruit", 2, "recruit_rssi", "-60", true},  {"recruit", 2, "recruit_rssi", "-60", false}};
  std::map<std::string, nlohmann::json> plain_trials;  // by every parameter but the seed
  auto key = [](nlohmann::json params) {
    params.erase("seed");
    return params.dump();
  };
  for (int i = 0; i < 8; ++i) {
    const nlohmann::json t = get(plain_id, i);
    ASSERT_EQ(t.value("state", ""), "done") << t.dump();
    plain_trials[key(t["params"])] = t;
  }
  int matched = 0;
  for (std::size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE("trial " + std::to_string(i));
    const nlohmann::json t = get(id, static_cast<int>(i));
    ASSERT_EQ(t.value("state", ""), "done") << t.dump();
    const nlohmann::json& p = t["params"];
    EXPECT_EQ(p.value("roles", ""), want[i].roles);
    EXPECT_EQ(p.value("k", ""), std::to_string(want[i].k));
    EXPECT_EQ(p.value("pm", ""), want[i].pm ? "true" : "false");
    if (*want[i].own) {
      EXPECT_EQ(p.value(want[i].own, ""), want[i].value);
    }
    EXPECT_EQ(p.value("give_up_after", ""), *want[i].own == 'g' ? want[i].value : "300");  // else the default
    EXPECT_EQ(p.value("steps", ""), "700");
    // The stored line is this trial's: its index, k and seed.
    // (map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found,index,...)
    const std::string line = t["result"].value("csv_line", "");
    std::vector<std::string> field;
    std::istringstream cells(line);
    for (std::string cell; field.size() < 13 && std::getline(cells, cell, ',');) field.push_back(cell);
    ASSERT_EQ(field.size(), 13u) << line;
    EXPECT_EQ(field[2], std::to_string(want[i].k)) << line;
    EXPECT_EQ(field[5], want[i].pm ? "true" : "false") << line;
    EXPECT_EQ(field[8], p.value("seed", "?")) << line;
    EXPECT_EQ(field[12], std::to_string(i)) << line;
    // A give-up trial is the plain grid's: the same seed, the same outcome.
    if (std::string(want[i].roles) == "give-up") {
      const auto twin = plain_trials.find(key(p));
      ASSERT_NE(twin, plain_trials.end()) << p.dump();
      EXPECT_EQ(p.value("seed", ""), twin->second["params"].value("seed", "?"));
      EXPECT_EQ(t["result"]["idleness"], twin->second["result"]["idleness"]);
      EXPECT_EQ(t["result"]["ttf"], twin->second["result"]["ttf"]);
      EXPECT_EQ(t["result"]["found"], twin->second["result"]["found"]);
      ++matched;
    }
  }
  EXPECT_EQ(matched, 8);
  // The worker's trials are those of the spec run in one process.
  ExpectSameAsLocalRun(id, spec);
}

TEST_F(ServiceTest, InvalidSweepIsRefusedNamingTheFieldAndNothingIsStored) {
  StartServer();
  const std::string before = Cli("list --format json");
  const std::string file = dir_.Write("bad.json", R"({"name": "bad", "base_seed": 1, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [9], "comm_range": [-1]}})");
  int code = 0;
  const std::string out = Cli("submit " + file, &code);
  EXPECT_EQ(code, 3) << out;
  EXPECT_NE(out.find("/grid/k: 9 exceeds N = 6"), std::string::npos) << out;
  EXPECT_NE(out.find("/grid/comm_range/0"), std::string::npos) << out;
  EXPECT_EQ(Cli("list --format json"), before);
  // The server keeps serving.
  EXPECT_GT(Submit(Spec(1)), 0);
}

TEST_F(ServiceTest, TrialFollowPrintsTelemetryOfARunningTrial) {
  StartServer();
  // One long trial (a million steps, a few seconds), watched before it starts.
  const std::int64_t id = Submit(R"({"name": "long", "base_seed": 3, "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": [3]},
    "fixed": {"steps": 1000000}})");
  ASSERT_GT(id, 0);
  Process follow({kVigil, "trial", std::to_string(id), "0", "--follow", "--server", address_},
                 dir_.str() + "/follow.log");
  // The worker starts once vigild counts the watch (so the lease carries send_telemetry).
  const int rest_port = std::atoi(rest_address_.substr(rest_address_.rfind(':') + 1).c_str());
  ASSERT_TRUE(WaitFor([&] {
    return test_util::HttpGet(rest_port, "/metrics").find("\nvigil_telemetry_watchers 1\n") != std::string::npos;
  }, 30)) << test_util::HttpGet(rest_port, "/metrics");
  auto w = StartWorker("w1");
  std::string first_line;  // the first whole frame printed
  ASSERT_TRUE(WaitFor([&] {
    const std::string log = follow.Log();
    first_line = log.substr(0, log.find('\n'));
    return log.find('\n') != std::string::npos && first_line.find("\"step\":") != std::string::npos;
  }, 60)) << follow.Log() << w->Log();
  // Watched before it started: the stream begins at the first step.
  EXPECT_TRUE(std::regex_search(first_line, std::regex("\"step\":1[,}]"))) << first_line.substr(0, 300);
  follow.Kill(SIGTERM);
}

TEST_F(ServiceTest, WithATokenEveryCallMustCarryItAndWorkersUseIt) {
  const std::string token_file = dir_.Write("token", "t0k3n-for-the-test\n");
  StartServer("127.0.0.1:0", {"--token-file", token_file});
  ASSERT_FALSE(rest_address_.empty()) << server_->Log();

  // No token, a wrong token: UNAUTHENTICATED (exit 6), and nothing more.
  int code = 0;
  std::string out = Cli("list", &code);
  EXPECT_EQ(code, 6) << out;
  EXPECT_NE(out.find("unauthenticated"), std::string::npos) << out;
  auto wrong = RunCommand("VIGIL_TOKEN=t0k3n-for-the-tesT " + kVigil + " list --server " + address_);
  EXPECT_EQ(wrong.exit_code, 6) << wrong.out;
  EXPECT_EQ(wrong.out.find("t0k3n"), std::string::npos) << "the refusal must not echo tokens: " << wrong.out;
  EXPECT_EQ(CurlStatus("http://" + rest_address_ + "/api/v1/sweeps"), 401);
  EXPECT_EQ(CurlStatus("http://" + rest_address_ + "/metrics", "-H 'Authorization: Bearer nope'"), 401);
  EXPECT_EQ(CurlStatus("http://" + rest_address_ + "/api/v1/sweeps", "-H 'Authorization: Bearer t0k3n-for-the-test'"),
            200);

  // A worker without the token gives up with the reason; one with it runs a sweep.
  auto stray = StartWorker("stray");
  EXPECT_NE(stray->Wait(30), 0);
  EXPECT_NE(stray->Log().find("UNAUTHENTICATED"), std::string::npos) << stray->Log();
  cli_options_ = " --token-file " + token_file;
  auto w = StartWorker("w1", {"--token-file", token_file});
  const std::string spec = Spec(1);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << w->Log();
  ExpectSameAsLocalRun(id, spec);
  // The environment variable works as the file does.
  auto env = RunCommand("VIGIL_TOKEN=t0k3n-for-the-test " + kVigil + " status " + std::to_string(id) +
                        " --format json --server " + address_);
  EXPECT_EQ(env.exit_code, 0) << env.out;
}

TEST_F(ServiceTest, TlsServesGrpcAndRestToClientsThatTrustItsCertificate) {
  const std::string cert = dir_.str() + "/cert.pem", key = dir_.str() + "/key.pem";
  auto gen = RunCommand("openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=localhost -addext "
                        "subjectAltName=IP:127.0.0.1,DNS:localhost -keyout " + key + " -out " + cert);
  ASSERT_EQ(gen.exit_code, 0) << gen.out;
  StartServer("127.0.0.1:0", {"--tls-cert", cert, "--tls-key", key});
  // Plaintext clients cannot talk to it.
  int code = 0;
  std::string out = Cli("list", &code);
  EXPECT_EQ(code, 5) << out;
  cli_options_ = " --tls-ca " + cert;
  out = Cli("list", &code);
  EXPECT_EQ(code, 0) << out;
  EXPECT_EQ(CurlStatus("https://" + rest_address_ + "/healthz", "--cacert " + cert), 200);
  EXPECT_NE(CurlStatus("https://" + rest_address_ + "/healthz"), 200);  // untrusted without the CA
  auto w = StartWorker("w1", {"--tls-ca", cert});
  const std::string spec = Spec(1);
  const std::int64_t id = Submit(spec);
  ASSERT_GT(id, 0);
  ASSERT_TRUE(WaitDone(id)) << Status(id).dump() << w->Log();
  ExpectSameAsLocalRun(id, spec);
}

// `vigil watch` rides out a restart of vigild (killed, then started again on
// the same database and port) the way workers do: its progress line says
// vigild is unreachable and that it retries, and the watch resumes and ends
// with exit 0 when the sweep is done. With a short --reconnect-timeout and
// no vigild coming back, it gives up with exit 5 saying why; a vigild that
// was never reached fails at once, as every remote command does.
TEST_F(ServiceTest, WatchRidesOutARestartOfVigild) {
  StartServer();
  const std::string addr = address_;
  auto w = StartWorker("w1", {"--queue-ahead-ms", "0"});
  const std::int64_t id = Submit(Spec(12, 20000));
  ASSERT_GT(id, 0);
  Process watch({kVigil, "watch", std::to_string(id), "--server", addr}, dir_.str() + "/watch.log");
  ASSERT_TRUE(WaitFor([&] { return watch.Log().find("/504  ") != std::string::npos; }, 60)) << watch.Log();
  ASSERT_NE(Status(id).value("state", ""), "done") << "the sweep must outlast the restart";
  server_->Kill(SIGKILL);
  server_->Wait();
  ASSERT_TRUE(WaitFor([&] { return watch.Log().find("vigild unreachable, retrying") != std::string::npos; }, 60))
      << watch.Log();
  EXPECT_TRUE(watch.running()) << watch.Log();
  StartServer(addr);  // same file, same port
  EXPECT_EQ(watch.Wait(240), 0) << watch.Log() << server_->Log();
  const std::string log = watch.Log();
  EXPECT_NE(log.find("vigild is back after"), std::string::npos) << log;
  const std::string last = log.substr(log.rfind("[", log.size() - 2));
  EXPECT_NE(last.find("504/504"), std::string::npos) << last;
  EXPECT_NE(last.find("done"), std::string::npos) << last;
  EXPECT_EQ(Status(id).value("done", 0), 504);
}

TEST_F(ServiceTest, WatchGivesUpWhenVigildStaysAwayForTheReconnectTimeout) {
  StartServer();
  const std::string addr = address_;
  const std::int64_t id = Submit(Spec(1));  // no worker: it never ends
  ASSERT_GT(id, 0);
  Process watch({kVigil, "watch", std::to_string(id), "--server", addr, "--reconnect-timeout", "2"},
                dir_.str() + "/watch.log");
  ASSERT_TRUE(WaitFor([&] { return watch.Log().find("/42  ") != std::string::npos; }, 60)) << watch.Log();
  server_->Kill(SIGKILL);
  server_->Wait();
  EXPECT_EQ(watch.Wait(60), 5) << watch.Log();
  const std::string log = watch.Log();
  EXPECT_NE(log.find("vigild unreachable, retrying"), std::string::npos) << log;
  EXPECT_NE(log.find("(--reconnect-timeout 2): stopped watching sweep " + std::to_string(id)), std::string::npos)
      << log;
  // Never reached: no retrying, exit 5 at once.
  auto r = RunCommand(kVigil + " watch " + std::to_string(id) + " --server " + addr);
  EXPECT_EQ(r.exit_code, 5) << r.out;
  EXPECT_EQ(r.out.find("retrying"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace vigil
