// The REST routes behind the web page (docs/WEB_CONTRACT.md), for real: a
// vigild with a token and a vigil-worker on loopback run the demo sweep
// once; the tests then read it the way the page does — the static files,
// presets and expansion, the worker list, the trial table's paging,
// sorting and filtering, configurations, map pictures — and replay trials,
// checking that a replay's frames are the frames `vigil sim --telemetry`
// writes for the same parameters and that its outcome is the stored one.
#include <gtest/gtest.h>
#include <httplib.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "tests/process.h"
#include "tests/test_util.h"
#include "tests/vigild_process.h"

namespace vigil {
namespace {

using Json = nlohmann::json;
using test_util::Process;
using test_util::ScratchDir;
using test_util::Vigild;

const std::string kToken = "web-api-test-token";

struct Reply {
  int status = 0;
  std::string body, content_type;
  httplib::Headers headers;
  Json json() const { return Json::parse(body, nullptr, false); }
};

// Server-Sent Events as (name, data) pairs.
std::vector<std::pair<std::string, Json>> ParseEvents(const std::string& text) {
  std::vector<std::pair<std::string, Json>> out;
  std::istringstream in(text);
  std::string line, name;
  while (std::getline(in, line)) {
    if (line.rfind("event: ", 0) == 0) name = line.substr(7);
    if (line.rfind("data: ", 0) == 0) out.emplace_back(name, Json::parse(line.substr(6), nullptr, false));
  }
  return out;
}

// A number as `vigil sim --telemetry` writes it.
std::string Digits9(const Json& v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v.get<double>());
  return buf;
}

class WebApiTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir();
    const std::string token_file = dir_->Write("token", kToken + "\n");
    server_ = new Vigild(*dir_, {"--token-file", token_file, "--web-root", VIGIL_WEB_ROOT});
    ASSERT_TRUE(server_->Start()) << server_->Log();
    worker_ = new Process({VIGIL_WORKER_PATH, "--server", server_->grpc_address(), "--threads", "2", "--token-file",
                           token_file, "--map-path", VIGIL_SHARED_MAPS_DIR, "--name", "web-api-worker"},
                          dir_->str() + "/worker.log");
    Reply r = Call("POST", "/api/v1/sweeps?preset=demo");
    ASSERT_EQ(r.status, 201) << r.body;
    sweep_ = r.json()["sweep"]["id"].get<std::int64_t>();
    // Wait for the state, not for a time.
    std::string state;
    test_util::WaitFor(
        [&] {
          state = Call("GET", "/api/v1/sweeps/" + std::to_string(sweep_)).json()["sweep"].value("state", "");
          return state == "done";
        },
        240, 100);
    ASSERT_EQ(state, "done") << worker_->Log();
  }
  static void TearDownTestSuite() {
    delete worker_;
    delete server_;
    delete dir_;
  }

  static Reply Call(const std::string& method, const std::string& target, const std::string& body = "",
                    bool with_token = true) {
    httplib::Client cli("127.0.0.1", server_->rest_port());
    cli.set_read_timeout(60, 0);
    httplib::Headers h;
    if (with_token) h.emplace("Authorization", "Bearer " + kToken);
    auto res = method == "POST" ? cli.Post(target, h, body, "application/json") : cli.Get(target, h);
    Reply r;
    if (!res) return r;
    r.status = res->status;
    r.body = res->body;
    r.content_type = res->get_header_value("Content-Type");
    r.headers = res->headers;
    return r;
  }
  static std::string Sweep() { return "/api/v1/sweeps/" + std::to_string(sweep_); }

  static ScratchDir* dir_;
  static Vigild* server_;
  static Process* worker_;
  static std::int64_t sweep_;
};
ScratchDir* WebApiTest::dir_ = nullptr;
Vigild* WebApiTest::server_ = nullptr;
Process* WebApiTest::worker_ = nullptr;
std::int64_t WebApiTest::sweep_ = 0;

TEST_F(WebApiTest, ThePageIsServedWithoutTheTokenAndTheApiIsNot) {
  Reply page = Call("GET", "/", "", false);
  ASSERT_EQ(page.status, 200);
  EXPECT_NE(page.content_type.find("text/html"), std::string::npos);
  EXPECT_NE(page.body.find("type=\"module\""), std::string::npos) << page.body.substr(0, 400);
  const auto csp = page.headers.find("Content-Security-Policy");
  ASSERT_NE(csp, page.headers.end());
  EXPECT_NE(csp->second.find("default-src 'self'"), std::string::npos);
  Reply js = Call("GET", "/app.js", "", false);
  EXPECT_EQ(js.status, 200);
  EXPECT_NE(js.content_type.find("javascript"), std::string::npos) << js.content_type;
  // Nothing outside the web root.
  EXPECT_NE(Call("GET", "/../CMakeLists.txt", "", false).status, 200);
  EXPECT_NE(Call("GET", "/%2e%2e/CMakeLists.txt", "", false).status, 200);
  Reply api = Call("GET", "/api/v1/workers", "", false);
  EXPECT_EQ(api.status, 401);
  EXPECT_EQ(api.json()["error"]["message"], "unauthenticated");
}

TEST_F(WebApiTest, PresetsAndExpansionStoreNothing) {
  Reply presets = Call("GET", "/api/v1/presets");
  ASSERT_EQ(presets.status, 200);
  const Json listed = presets.json();
  std::map<std::string, std::int64_t> trials;
  Json demo;
  for (const Json& p : listed["presets"]) {
    trials[p["name"]] = p.value("trials", -1);
    if (p["name"] == "demo") demo = p["spec"];
  }
  EXPECT_EQ(trials["demo"], 252);
  EXPECT_EQ(trials["paper"], 87480);

  const std::size_t sweeps_before = Call("GET", "/api/v1/sweeps").json()["sweeps"].size();
  Reply paper = Call("POST", "/api/v1/sweeps:expand?preset=paper");
  ASSERT_EQ(paper.status, 200) << paper.body;
  EXPECT_EQ(paper.json()["total"], 87480);
  std::int64_t sum = 0;
  const Json groups = paper.json()["groups"];
  for (const Json& g : groups) sum += g["trials"].get<std::int64_t>();
  EXPECT_EQ(sum, 87480);
  EXPECT_EQ(groups.size(), 4u);

  // The demo's own spec, valid but for its map.
  Json bad = demo;
  bad["maps"][0]["map"] = "no-such-map";
  Reply refused = Call("POST", "/api/v1/sweeps:expand", bad.dump());
  EXPECT_EQ(refused.status, 400);
  EXPECT_EQ(refused.json()["error"]["field"], "/maps/0/map") << refused.body;
  EXPECT_EQ(Call("GET", "/api/v1/sweeps").json()["sweeps"].size(), sweeps_before);
}

// A spec with variants expands to each variant's trials, in spec order,
// and a bad variant value is named by its JSON pointer.
TEST_F(WebApiTest, ExpansionCountsEachVariant) {
  Json demo;
  const Json presets = Call("GET", "/api/v1/presets").json();
  for (const Json& p : presets["presets"]) {
    if (p["name"] == "demo") demo = p["spec"];
  }
  ASSERT_TRUE(demo.is_object()) << presets.dump();
  Reply plain = Call("POST", "/api/v1/sweeps:expand", demo.dump());
  ASSERT_EQ(plain.status, 200) << plain.body;
  EXPECT_FALSE(plain.json().contains("variants")) << plain.body;
  // demo: k 0..6 x 3 algorithms x 2 ranges x 2 PM x 3 repeats = 252 static
  // trials; give-up at 2 k x 2 give_up_after: 4 x 36 = 144.
  Json spec = demo;
  spec["variants"] = Json::parse(R"([{"roles": "static"},
                                     {"roles": "give-up", "give_up_after": [100, 300], "k": [2, 6]}])");
  Reply r = Call("POST", "/api/v1/sweeps:expand", spec.dump());
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.json()["total"], 396);
  const Json variants = r.json()["variants"];
  ASSERT_EQ(variants.size(), 2u) << r.body;
  EXPECT_EQ(variants[0]["label"], "roles=static");
  EXPECT_EQ(variants[0]["trials"], 252);
  EXPECT_EQ(variants[1]["label"], "give_up_after=[100, 300] roles=give-up k=[2, 6]");
  EXPECT_EQ(variants[1]["trials"], 144);
  spec["variants"][1]["give_up_after"][0] = 0;
  Reply refused = Call("POST", "/api/v1/sweeps:expand", spec.dump());
  EXPECT_EQ(refused.status, 400);
  EXPECT_EQ(refused.json()["error"]["field"], "/variants/1/give_up_after/0") << refused.body;
}

TEST_F(WebApiTest, WorkersAreListedWithWhatTheyDid) {
  Reply r = Call("GET", "/api/v1/workers");
  ASSERT_EQ(r.status, 200) << r.body;
  const Json list = r.json()["workers"];
  ASSERT_EQ(list.size(), 1u) << r.body;
  EXPECT_EQ(list[0]["name"], "web-api-worker");
  EXPECT_EQ(list[0]["threads"], 2);
  EXPECT_EQ(list[0]["done"], 252);
  EXPECT_TRUE(list[0]["connected"].get<bool>());
  EXPECT_EQ(list[0]["leased"], 0);
}

TEST_F(WebApiTest, TheTrialTablePagesSortsAndFilters) {
  // Every index exactly once across the pages the tokens chain.
  std::set<std::int64_t> seen;
  std::string token;
  int pages = 0;
  do {
    Reply r = Call("GET", Sweep() + "/trials?page_size=100" + (token.empty() ? "" : "&page_token=" + token));
    ASSERT_EQ(r.status, 200) << r.body;
    EXPECT_EQ(r.json()["total_size"], 252);
    const Json page = r.json();
    for (const Json& row : page["trials"]) EXPECT_TRUE(seen.insert(row["index"].get<std::int64_t>()).second);
    token = r.json()["next_page_token"];
    ASSERT_LT(++pages, 10);
  } while (!token.empty());
  EXPECT_EQ(seen.size(), 252u);
  EXPECT_EQ(pages, 3);

  Reply sorted = Call("GET", Sweep() + "/trials?page_size=1000&order_by=ttf%20desc");
  ASSERT_EQ(sorted.status, 200);
  const Json rows = sorted.json()["trials"];
  ASSERT_EQ(rows.size(), 252u);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_GE(rows[i - 1]["ttf"].get<double>(), rows[i]["ttf"].get<double>()) << i;
  }
  // The table's outcome is the stored one.
  const Json first = rows[0];
  const Json stored = Call("GET", Sweep() + "/trials/" + std::to_string(first["index"].get<std::int64_t>())).json();
  EXPECT_EQ(stored["trial"]["result"]["ttf"].get<double>(), first["ttf"].get<double>());
  EXPECT_EQ(stored["trial"]["result"]["found"], first["found"]);

  Reply hc = Call("GET", Sweep() + "/trials?page_size=1000&filter=algorithm%3Dhcpso%3Bfound%3Dtrue");
  ASSERT_EQ(hc.status, 200) << hc.body;
  std::int64_t found_hcpso = 0;
  const Json all = Call("GET", Sweep() + "/trials?page_size=1000").json();
  for (const Json& row : all["trials"]) {
    found_hcpso += row["algorithm"] == "hcpso" && row["found"] == true;
  }
  EXPECT_EQ(hc.json()["total_size"], found_hcpso);
  EXPECT_GT(found_hcpso, 0);
  const Json hc_rows = hc.json()["trials"];
  for (const Json& row : hc_rows) {
    EXPECT_EQ(row["algorithm"], "hcpso");
    EXPECT_EQ(row["found"], true);
  }

  Reply bad = Call("GET", Sweep() + "/trials?filter=ttf%3Ex");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.json()["error"]["field"], "filter");
  EXPECT_NE(bad.json()["error"]["message"].get<std::string>().find("'x' is not a number"), std::string::npos);
  EXPECT_EQ(Call("GET", Sweep() + "/trials?order_by=colour").json()["error"]["field"], "order_by");
  EXPECT_EQ(Call("GET", Sweep() + "/trials?page_size=0").json()["error"]["field"], "page_size");
  EXPECT_EQ(Call("GET", "/api/v1/sweeps/999/trials").status, 404);
}

TEST_F(WebApiTest, ConfigurationsAggregateTheRepeats) {
  Reply r = Call("GET", Sweep() + "/configurations");
  ASSERT_EQ(r.status, 200) << r.body;
  const Json list = r.json()["configurations"];
  ASSERT_EQ(list.size(), 252u / 3);  // the demo has 3 repeats
  for (const Json& c : list) {
    EXPECT_EQ(c["trials"], 3);
    EXPECT_GE(c["idleness"].get<double>(), 0.0);
    EXPECT_LE(c["ttf"].get<double>(), 1.0);
  }
}

TEST_F(WebApiTest, MapGeometryAndPictures) {
  Reply m = Call("GET", "/api/v1/maps/cumberland");
  ASSERT_EQ(m.status, 200) << m.body;
  const Json map = m.json()["map"];
  EXPECT_EQ(map["width"], 688);
  EXPECT_EQ(map["height"], 499);
  EXPECT_EQ(map["nodes"].size(), 40u);
  EXPECT_EQ(map["sources"].size(), 3u);
  // A PNG's size is in its IHDR: big-endian width and height at bytes 16-23.
  auto size_of = [](const std::string& png) {
    auto be = [&](int at) {
      return (static_cast<unsigned char>(png[at]) << 24) | (static_cast<unsigned char>(png[at + 1]) << 16) |
             (static_cast<unsigned char>(png[at + 2]) << 8) | static_cast<unsigned char>(png[at + 3]);
    };
    return png.size() > 24 ? std::make_pair(be(16), be(20)) : std::make_pair(0, 0);
  };
  for (const char* path : {"/api/v1/maps/cumberland/occupancy.png", "/api/v1/maps/cumberland/signal.png",
                                  "/api/v1/maps/cumberland/signal.png?source=obstructed"}) {
    Reply png = Call("GET", path);
    ASSERT_EQ(png.status, 200) << path << png.body;
    EXPECT_EQ(png.content_type, "image/png");
    EXPECT_EQ(size_of(png.body), std::make_pair(688, 499)) << path;
  }
  Reply no_source = Call("GET", "/api/v1/maps/cumberland/signal.png?source=nowhere");
  EXPECT_EQ(no_source.status, 404);
  EXPECT_EQ(no_source.json()["error"]["field"], "source");
  EXPECT_EQ(Call("GET", "/api/v1/maps/atlantis").json()["error"]["field"], "name");
  EXPECT_EQ(Call("GET", "/api/v1/maps/..").status, 400);
}

// Every map lists, per registered strategy (the patrol-strategies list, in
// its order), the team sizes it cannot patrol the map with; SEBS patrols
// every map with every team.
TEST_F(WebApiTest, MapsSayWhichPatrolStrategiesTheySupport) {
  Reply s = Call("GET", "/api/v1/patrol-strategies");
  ASSERT_EQ(s.status, 200) << s.body;
  const Json strategies = s.json()["strategies"];
  ASSERT_TRUE(strategies.is_array());
  ASSERT_FALSE(strategies.empty());
  std::size_t sebs = strategies.size();
  for (std::size_t i = 0; i < strategies.size(); ++i) {
    if (strategies[i] == "sebs") sebs = i;
  }
  ASSERT_LT(sebs, strategies.size()) << s.body;
  Reply m = Call("GET", "/api/v1/maps");
  ASSERT_EQ(m.status, 200) << m.body;
  int maps = 0;
  const Json list = m.json()["maps"];
  for (const Json& map : list) {
    if (map.contains("error")) continue;
    ++maps;
    SCOPED_TRACE(map.value("name", ""));
    const Json& support = map["patrol_support"];
    ASSERT_EQ(support.size(), strategies.size());
    for (std::size_t i = 0; i < support.size(); ++i) {
      EXPECT_EQ(support[i]["strategy"], strategies[i]);
      for (const Json& u : support[i]["unsupported"]) {
        EXPECT_GE(u["team_size"].get<int>(), 1);
        EXPECT_FALSE(u["reason"].get<std::string>().empty());
      }
    }
    EXPECT_TRUE(support[sebs]["unsupported"].empty());
  }
  EXPECT_GT(maps, 0);
}

// The trial table's CSV: the patrol metrics follow map_sha256 in every
// line, and the role columns follow them.
TEST_F(WebApiTest, ResultsCsvEndsWithThePatrolMetricsAndTheRoleColumns) {
  Reply csv = Call("GET", Sweep() + "/results.csv");
  ASSERT_EQ(csv.status, 200) << csv.body;
  std::istringstream in(csv.body);
  std::string header;
  std::getline(in, header);
  const std::string tail = ",map_sha256,visit_idleness,visit_idleness_worst,visit_idleness_sd,visit_idleness_max,"
                           "interference,roles,give_up_after,recruit_rssi,recruit_cap,threshold_signal,"
                           "threshold_idleness,stimulus_rssi_from,stimulus_idleness_from,threshold_learning,"
                           "role_period,role_switches,robot_role_switches,robot_search_steps";
  ASSERT_GE(header.size(), tail.size());
  EXPECT_EQ(header.substr(header.size() - tail.size()), tail);
  // The demo's lines have no quoted field (its sources are named).
  const auto split = [](const std::string& l) {
    std::vector<std::string> out(1);
    for (char c : l) {
      if (c == ',') {
        out.emplace_back();
      } else {
        out.back().push_back(c);
      }
    }
    return out;
  };
  const std::vector<std::string> names = split(header);
  const auto at = [&](const char* c) { return std::find(names.begin(), names.end(), c) - names.begin(); };
  int lines = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    ++lines;
    const std::vector<std::string> fields = split(line);
    ASSERT_EQ(fields.size(), names.size()) << line;
    // interference is empty: the sweep leaves interference_distance at 0,
    // not measured. The demo's roles are static: no switch.
    EXPECT_EQ(fields[at("interference")], "") << line;
    EXPECT_EQ(fields[at("roles")], "static") << line;
    EXPECT_EQ(fields[at("role_switches")], "0") << line;
    EXPECT_EQ(std::count(fields[at("robot_search_steps")].begin(), fields[at("robot_search_steps")].end(), ';') + 1,
              std::stoi(fields[at("n")]))
        << line;
  }
  EXPECT_GT(lines, 0);
  // A trial's result gives them by name too.
  Reply t = Call("GET", Sweep() + "/trials/0");
  ASSERT_EQ(t.status, 200) << t.body;
  const Json r = t.json()["trial"]["result"];
  for (const char* c : {"visit_idleness", "visit_idleness_worst", "visit_idleness_sd", "visit_idleness_max"}) {
    EXPECT_TRUE(r[c].is_number()) << c << ": " << t.body.substr(0, 400);
  }
  EXPECT_TRUE(r["interference"].is_null()) << t.body.substr(0, 400);
  EXPECT_LE(r["visit_idleness"].get<double>(), r["visit_idleness_worst"].get<double>());
}

// The role policies are listed with their parameters; a sweep over roles
// shows each trial's policy and switches in the table page, sorts by them,
// and its trials' results give the per robot counts.
TEST_F(WebApiTest, RolePoliciesAndARolesSweepsSwitches) {
  Reply policies = Call("GET", "/api/v1/role-policies");
  ASSERT_EQ(policies.status, 200) << policies.body;
  const Json list = policies.json()["policies"];
  ASSERT_GE(list.size(), 2u) << policies.body;
  EXPECT_EQ(list[0]["name"], "static");
  EXPECT_TRUE(list[0]["params"].empty());
  EXPECT_EQ(list[1]["name"], "give-up");
  ASSERT_EQ(list[1]["params"].size(), 1u);
  EXPECT_EQ(list[1]["params"][0]["name"], "give_up_after");
  EXPECT_EQ(list[1]["params"][0]["default"], "300");
  EXPECT_FALSE(list[1]["params"][0]["help"].get<std::string>().empty());

  Reply created = Call("POST", "/api/v1/sweeps", R"({"name": "roles", "base_seed": 11, "repeats": 2,
      "maps": [{"map": "cumberland", "n": [4], "sources": ["open"]}],
      "grid": {"k": [4], "algorithm": ["pso"], "comm_range": [1.5], "pm": [true], "roles": ["static", "give-up"]},
      "fixed": {"steps": 1200, "give_up_after": 20}})");
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string sweep = "/api/v1/sweeps/" + std::to_string(created.json()["sweep"]["id"].get<std::int64_t>());
  std::string state;
  test_util::WaitFor(
      [&] {
        state = Call("GET", sweep).json()["sweep"].value("state", "");
        return state == "done";
      },
      120, 100);
  ASSERT_EQ(state, "done") << worker_->Log();
  Reply page = Call("GET", sweep + "/trials?order_by=role_switches%20desc");
  ASSERT_EQ(page.status, 200) << page.body;
  const Json rows = page.json()["trials"];
  ASSERT_EQ(rows.size(), 4u) << page.body;
  const Json columns = page.json()["columns"];
  EXPECT_NE(std::find(columns.begin(), columns.end(), "roles"), columns.end());
  int adaptive = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Json& r = rows[i];
    SCOPED_TRACE(r.dump());
    if (r["roles"] == "static") {
      EXPECT_EQ(r["role_switches"], 0);
    } else {
      EXPECT_EQ(r["roles"], "give-up");
      EXPECT_GT(r["role_switches"].get<int>(), 0);
      EXPECT_LT(i, 2u) << "ordered by role_switches desc: the give-up trials first";
      ++adaptive;
    }
    Reply t = Call("GET", sweep + "/trials/" + std::to_string(r["index"].get<int>()));
    ASSERT_EQ(t.status, 200) << t.body;
    const Json result = t.json()["trial"]["result"];
    EXPECT_EQ(result["roles"], r["roles"]);
    EXPECT_EQ(result["role_switches"], r["role_switches"]);
    ASSERT_EQ(result["robot_role_switches"].size(), 4u);
    ASSERT_EQ(result["robot_search_steps"].size(), 4u);
    int switches = 0;
    for (const Json& v : result["robot_role_switches"]) switches += v.get<int>();
    EXPECT_EQ(switches, r["role_switches"].get<int>());
    EXPECT_EQ(t.json()["trial"]["params"]["give_up_after"], "20");
  }
  EXPECT_EQ(adaptive, 2);
  Reply filtered = Call("GET", sweep + "/trials?filter=roles%3Dgive-up%3Brole_switches%3E0");
  ASSERT_EQ(filtered.status, 200) << filtered.body;
  EXPECT_EQ(filtered.json()["total_size"], 2);
}

TEST_F(WebApiTest, AReplayIsTheTrialAgainBitForBit) {
  // A searching trial (k > 0) late in the sweep.
  Reply page = Call("GET", Sweep() + "/trials?page_size=1&filter=k%3E%3D3%3Balgorithm%3Dhcpso%3Bfound%3Dtrue");
  ASSERT_EQ(page.status, 200) << page.body;
  ASSERT_EQ(page.json()["trials"].size(), 1u);
  const std::int64_t index = page.json()["trials"][0]["index"];
  const std::string trial_path = Sweep() + "/trials/" + std::to_string(index);
  const Json trial = Call("GET", trial_path).json()["trial"];
  ASSERT_EQ(trial["state"], "done");

  Reply replay = Call("GET", trial_path + "/replay");
  ASSERT_EQ(replay.status, 200) << replay.body;
  EXPECT_NE(replay.content_type.find("text/event-stream"), std::string::npos);
  const auto events = ParseEvents(replay.body);
  ASSERT_FALSE(events.empty());
  std::vector<Json> frames;
  for (const auto& [name, data] : events) {
    if (name == "frame") frames.push_back(data);
  }
  ASSERT_EQ(frames.size(), 2000u);
  EXPECT_EQ(frames.front()["step"], 1);
  EXPECT_TRUE(frames.back()["last"].get<bool>());
  ASSERT_EQ(events.back().first, "outcome") << events.back().second.dump();
  const Json outcome = events.back().second;
  EXPECT_TRUE(outcome["match"].get<bool>()) << outcome.dump();
  EXPECT_EQ(outcome["stored"]["csv_line"], trial["result"]["csv_line"]);
  EXPECT_EQ(outcome["replayed"]["csv_line"], trial["result"]["csv_line"]);

  // The same parameters through `vigil sim`: the same robots at every step
  // (its NDJSON writes 9 significant digits: compare at those).
  const std::string config = dir_->Write("trial.json", trial["params"].dump());
  const std::string ndjson = dir_->str() + "/trial.ndjson";
  auto sim = test_util::RunCommand(std::string(VIGIL_CLI_PATH) + " sim --config " + config + " --map-path " +
                                   VIGIL_SHARED_MAPS_DIR + " --telemetry " + ndjson);
  ASSERT_EQ(sim.exit_code, 0) << sim.out;
  std::ifstream in(ndjson);
  std::string line;
  std::size_t step = 0;
  while (std::getline(in, line)) {
    const Json f = Json::parse(line);
    ASSERT_LT(step, frames.size());
    const Json& g = frames[step++];
    ASSERT_EQ(f["step"], g["step"]);
    ASSERT_EQ(f["robots"].size(), g["robots"].size());
    for (std::size_t r = 0; r < f["robots"].size(); ++r) {
      ASSERT_EQ(Digits9(f["robots"][r]["x"]), Digits9(g["robots"][r]["x"])) << "step " << step;
      ASSERT_EQ(Digits9(f["robots"][r]["y"]), Digits9(g["robots"][r]["y"])) << "step " << step;
      ASSERT_EQ(f["robots"][r]["mode"], g["robots"][r]["mode"]) << "step " << step;
    }
    ASSERT_EQ(f["found"], g["found"]) << "step " << step;
  }
  EXPECT_EQ(step, frames.size());

  // The gRPC method behind it, through the CLI: the same frames, the same
  // verdict.
  auto cli = test_util::RunCommand(std::string(VIGIL_CLI_PATH) + " trial " + std::to_string(sweep_) + " " +
                                   std::to_string(index) + " --replay --server " + server_->grpc_address() +
                                   " --token-file " + dir_->str() + "/token");
  ASSERT_EQ(cli.exit_code, 0) << cli.out.substr(0, 500);
  std::vector<std::string> lines;
  std::istringstream cli_out(cli.out);
  for (std::string l; std::getline(cli_out, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 2001u);
  EXPECT_EQ(Json::parse(lines[599])["robots"], frames[599]["robots"]);
  const Json verdict = Json::parse(lines.back());
  EXPECT_TRUE(verdict["match"].get<bool>());
  EXPECT_EQ(verdict["stored"], trial["result"]["csv_line"]);

  Reply cancelled = Call("POST", "/api/v1/sweeps?preset=demo");
  ASSERT_EQ(cancelled.status, 201);
  const std::string other = "/api/v1/sweeps/" + std::to_string(cancelled.json()["sweep"]["id"].get<std::int64_t>());
  ASSERT_EQ(Call("POST", other + ":cancel").status, 200);
  Reply refused = Call("GET", other + "/trials/251/replay");
  EXPECT_EQ(refused.status, 409) << refused.body;
  EXPECT_EQ(refused.json()["error"]["field"], "index");
  EXPECT_EQ(Call("GET", Sweep() + "/trials/252/replay").status, 404);
}

// The page asks for a replay's first frames alone (?to=), then the rest
// (?from=): together they are the whole replay, byte for byte, with the
// outcome only at the end of the rest.
TEST_F(WebApiTest, AReplayInTwoPartsIsTheWholeReplay) {
  const std::string trial = Sweep() + "/trials/7";
  Reply whole = Call("GET", trial + "/replay");
  ASSERT_EQ(whole.status, 200) << whole.body;
  Reply head = Call("GET", trial + "/replay?to=60");
  ASSERT_EQ(head.status, 200) << head.body;
  Reply rest = Call("GET", trial + "/replay?from=61");
  ASSERT_EQ(rest.status, 200) << rest.body;
  const auto w = ParseEvents(whole.body), h = ParseEvents(head.body), r = ParseEvents(rest.body);
  ASSERT_EQ(h.size(), 61u);
  for (std::size_t i = 0; i < 60; ++i) {
    ASSERT_EQ(h[i].first, "frame");
    ASSERT_EQ(h[i].second.dump(), w[i].second.dump()) << "step " << i + 1;
  }
  EXPECT_EQ(h.back().first, "more");  // no outcome: the re-run stopped after step 60
  EXPECT_EQ(h.back().second, (Json{{"to", 60}, {"steps", 2000}}));
  ASSERT_EQ(r.size(), w.size() - 60);
  for (std::size_t i = 0; i < r.size(); ++i) {
    ASSERT_EQ(r[i].first, w[i + 60].first);
    ASSERT_EQ(r[i].second.dump(), w[i + 60].second.dump()) << "event " << i + 60;
  }
  EXPECT_EQ(r.front().second["step"], 61);
  EXPECT_EQ(r.back().first, "outcome");
  EXPECT_TRUE(r.back().second["match"].get<bool>());
  // A middle range: frames only, then "more".
  const auto mid = ParseEvents(Call("GET", trial + "/replay?from=100&to=102").body);
  ASSERT_EQ(mid.size(), 4u);
  EXPECT_EQ(mid[0].second.dump(), w[99].second.dump());
  EXPECT_EQ(mid[2].second.dump(), w[101].second.dump());
  EXPECT_EQ(mid[3].first, "more");
  // Bad ranges are refused before the stream starts, naming the field.
  for (const auto& [query, field] : std::vector<std::pair<std::string, std::string>>{
           {"from=0", "from"}, {"from=2001", "from"}, {"to=2001", "to"}, {"from=9&to=8", "to"}, {"to=x", "to"}}) {
    Reply bad = Call("GET", trial + "/replay?" + query);
    EXPECT_EQ(bad.status, 400) << query << ": " << bad.body;
    EXPECT_EQ(bad.json()["error"]["field"], field) << query << ": " << bad.body;
  }
}

// A trial-table page has vigild build the replay worlds of its done rows
// (map, source, signal model) on a thread of its own, before any replay,
// so a click on a row does not wait for a signal map: vigild holds no world
// until the page is served, one after it, and the replay then needs no
// other (the one built is the replay's). Its own vigild: the suite's has
// replayed trials already.
TEST(WebApiWarmTest, ATrialTablePageBuildsItsRowsReplayWorlds) {
  ScratchDir dir;
  const std::string token_file = dir.Write("token", kToken + "\n");
  Vigild server(dir, {"--token-file", token_file});
  ASSERT_TRUE(server.Start()) << server.Log();
  auto call = [&](const std::string& method, const std::string& target, const std::string& body = "") {
    httplib::Client cli("127.0.0.1", server.rest_port());
    cli.set_read_timeout(60, 0);
    httplib::Headers h{{"Authorization", "Bearer " + kToken}};
    auto res = method == "POST" ? cli.Post(target, h, body, "application/json") : cli.Get(target, h);
    return res ? std::make_pair(res->status, res->body) : std::make_pair(0, std::string());
  };
  auto worlds = [&]() {
    const std::string m = call("GET", "/metrics").second;
    const auto at = m.find("\nvigil_replay_worlds ");
    return at == std::string::npos ? -1 : std::atoi(m.c_str() + at + 21);
  };
  const auto [code, created] = call("POST", "/api/v1/sweeps",
                                    R"({"name": "warm", "base_seed": 3, "repeats": 2,
                                        "maps": [{"map": "office", "n": [4], "sources": ["corner"]}],
                                        "grid": {"k": [2], "algorithm": ["pso"], "comm_range": [4], "pm": [true]},
                                        "fixed": {"steps": 700}})");
  ASSERT_EQ(code, 201) << created;
  const std::string sweep = "/api/v1/sweeps/" + std::to_string(Json::parse(created)["sweep"]["id"].get<std::int64_t>());
  Process worker({VIGIL_WORKER_PATH, "--server", server.grpc_address(), "--threads", "1", "--token-file", token_file,
                  "--map-path", VIGIL_SHARED_MAPS_DIR, "--name", "warm-worker"},
                 dir.str() + "/worker.log");
  std::string state;
  test_util::WaitFor(
      [&] {
        state = Json::parse(call("GET", sweep).second, nullptr, false)["sweep"].value("state", "");
        return state == "done";
      },
      120);
  ASSERT_EQ(state, "done") << worker.Log();
  EXPECT_EQ(worlds(), 0);  // the worker's trials built nothing in vigild

  const auto [page_code, page] = call("GET", sweep + "/trials");
  ASSERT_EQ(page_code, 200) << page;
  ASSERT_EQ(Json::parse(page)["trials"].size(), 2u);
  int held = 0;
  test_util::WaitFor([&] { return (held = worlds()) >= 1; }, 60, 20);
  EXPECT_EQ(held, 1) << "/metrics vigil_replay_worlds after the trial table's page; vigild:\n" << server.Log();

  const auto [replay_code, replay] = call("GET", sweep + "/trials/1/replay?to=1");
  ASSERT_EQ(replay_code, 200) << replay;
  EXPECT_EQ(ParseEvents(replay).front().first, "frame") << replay;
  EXPECT_EQ(worlds(), 1) << "the replay needed a world other than the one built for it";
}

// A vigild started on a database with a finished sweep analyses it and
// builds its trial table before anyone asks: the report cache and the
// table cache hold bytes while no /results or /trials has been called,
// and the first /results is that report.
TEST(WebApiWarmTest, AStartedVigildAnalysesItsNewestFinishedSweepAhead) {
  ScratchDir dir, again;
  const std::string token_file = dir.Write("token", kToken + "\n");
  auto call = [&](int port, const std::string& method, const std::string& target, const std::string& body = "") {
    httplib::Client cli("127.0.0.1", port);
    cli.set_read_timeout(60, 0);
    httplib::Headers h{{"Authorization", "Bearer " + kToken}};
    auto res = method == "POST" ? cli.Post(target, h, body, "application/json") : cli.Get(target, h);
    return res ? std::make_pair(res->status, res->body) : std::make_pair(0, std::string());
  };
  auto metric = [&](int port, const std::string& name) {
    const std::string m = call(port, "GET", "/metrics").second;
    const auto at = m.find("\n" + name + " ");
    return at == std::string::npos ? -1.0 : std::atof(m.c_str() + at + name.size() + 2);
  };
  std::string sweep;
  {
    Vigild server(dir, {"--token-file", token_file});
    ASSERT_TRUE(server.Start()) << server.Log();
    const auto [code, created] = call(server.rest_port(), "POST", "/api/v1/sweeps",
                                      R"({"name": "ahead", "base_seed": 4, "repeats": 2,
                                          "maps": [{"map": "office", "n": [4], "sources": ["corner"]}],
                                          "grid": {"k": [1, 2], "algorithm": ["pso"], "comm_range": [4], "pm": [true]},
                                          "fixed": {"steps": 700}})");
    ASSERT_EQ(code, 201) << created;
    sweep = "/api/v1/sweeps/" + std::to_string(Json::parse(created)["sweep"]["id"].get<std::int64_t>());
    Process worker({VIGIL_WORKER_PATH, "--server", server.grpc_address(), "--threads", "1", "--token-file",
                    token_file, "--map-path", VIGIL_SHARED_MAPS_DIR, "--name", "ahead-worker"},
                   dir.str() + "/worker.log");
    std::string state;
    test_util::WaitFor(
        [&] {
          state = Json::parse(call(server.rest_port(), "GET", sweep).second, nullptr, false)["sweep"].value("state", "");
          return state == "done";
        },
        120);
    ASSERT_EQ(state, "done") << worker.Log();
    worker.Kill(SIGTERM);
    ASSERT_GE(worker.Wait(30), 0);
    server.Kill(SIGTERM);
    ASSERT_EQ(server.Wait(30), 0) << server.Log();
  }
  // The same database, in a folder of its own (a log of its own).
  for (const char* suffix : {"", "-wal", "-shm"}) {
    std::ifstream in(dir.str() + "/vigil.db" + suffix, std::ios::binary);
    if (!in) continue;
    std::ofstream(again.str() + "/vigil.db" + suffix, std::ios::binary) << in.rdbuf();
  }
  Vigild server(again, {"--token-file", token_file});
  ASSERT_TRUE(server.Start()) << server.Log();
  const int port = server.rest_port();
  double report = 0, table = 0;
  test_util::WaitFor(
      [&] {
        report = metric(port, "vigil_report_cache_bytes");
        table = metric(port, "vigil_table_cache_bytes");
        return report > 0 && table > 0;
      },
      60, 20);
  EXPECT_GT(report, 0) << "no analysis kept before any /results; vigild:\n" << server.Log();
  EXPECT_GT(table, 0) << "no trial table kept before any /trials; vigild:\n" << server.Log();
  const auto [code, body] = call(port, "GET", sweep + "/results");
  ASSERT_EQ(code, 200) << body;
  EXPECT_EQ(Json::parse(body)["trials"], 4) << body;
  // The page's first report was the one computed ahead: nothing new kept.
  EXPECT_EQ(metric(port, "vigil_report_cache_bytes"), report);
}

// Every REST route answers a sweep that has no finished trial yet (no
// worker runs) and one that does not exist with a body of its content
// type: valid JSON for every JSON route, whatever its status (a results
// report there is null, not nlohmann's "discarded" printed as
// `<discarded>`); CSV, PNG, the page's files and the SSE routes by their
// type, the first event's data as JSON. The routes are read from the route
// tables' sources, so a route added without a case here fails the test.
TEST(WebApiEmptyTest, EveryRouteAnswersValidJsonOnAnEmptySweep) {
  ScratchDir dir;
  const std::string token_file = dir.Write("token", kToken + "\n");
  Vigild server(dir, {"--token-file", token_file, "--web-root", VIGIL_WEB_ROOT});
  ASSERT_TRUE(server.Start()) << server.Log();
  const httplib::Headers auth{{"Authorization", "Bearer " + kToken}};
  auto call = [&](const std::string& method, const std::string& target, const std::string& body = "") {
    httplib::Client cli("127.0.0.1", server.rest_port());
    cli.set_read_timeout(30, 0);
    auto res = method == "POST" ? cli.Post(target, auth, body, "application/json") : cli.Get(target, auth);
    Reply r;
    if (!res) return r;
    r.status = res->status;
    r.body = res->body;
    r.content_type = res->get_header_value("Content-Type");
    return r;
  };
  // A stream's status, type and first event (or, with `headers_only`, only
  // its head: a watch of a queued trial sends nothing until it runs).
  auto stream = [&](const std::string& target, bool headers_only) {
    httplib::Client cli("127.0.0.1", server.rest_port());
    cli.set_read_timeout(30, 0);
    Reply r;
    cli.Get(
        target, auth,
        [&](const httplib::Response& res) {
          r.status = res.status;
          r.content_type = res.get_header_value("Content-Type");
          return !(headers_only && res.status == 200);
        },
        [&](const char* data, std::size_t n) {
          r.body.append(data, n);
          return r.status != 200 || r.body.find("\n\n") == std::string::npos;
        });
    return r;
  };

  const Reply created = call("POST", "/api/v1/sweeps", R"({"name": "empty", "base_seed": 3, "repeats": 2,
      "maps": [{"map": "office", "n": [4], "sources": ["corner"]}],
      "grid": {"k": [2], "algorithm": ["pso"], "comm_range": [4], "pm": [true]}, "fixed": {"steps": 700}})");
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string sweep = "/api/v1/sweeps/" + std::to_string(created.json()["sweep"]["id"].get<std::int64_t>());
  const std::string none = "/api/v1/sweeps/999";

  enum class Kind { kJson, kCsv, kPng, kSse, kSseHead, kHtml, kScript, kText };
  struct Case {
    std::string method, target, body;
    Kind kind;
    int status;  // expected
  };
  std::vector<Case> cases = {
      {"GET", "/", "", Kind::kHtml, 200},
      {"GET", "/app.js", "", Kind::kScript, 200},
      {"GET", "/healthz", "", Kind::kJson, 200},
      {"GET", "/metrics", "", Kind::kText, 200},
      {"GET", "/api/v1/presets", "", Kind::kJson, 200},
      {"GET", "/api/v1/sweeps", "", Kind::kJson, 200},
      {"GET", "/api/v1/sweeps?page_size=0", "", Kind::kJson, 400},
      {"POST", "/api/v1/sweeps", "", Kind::kJson, 400},
      {"POST", "/api/v1/sweeps", "{", Kind::kJson, 400},
      {"POST", "/api/v1/sweeps:expand?preset=demo", "", Kind::kJson, 200},
      {"POST", "/api/v1/sweeps:expand", "[]", Kind::kJson, 400},
      {"GET", sweep, "", Kind::kJson, 200},
      {"GET", sweep + "/results", "", Kind::kJson, 200},
      {"GET", sweep + "/results?bootstrap=20&seed=4", "", Kind::kJson, 200},
      {"GET", sweep + "/results?unit=configuration", "", Kind::kJson, 200},
      {"GET", sweep + "/results?unit=configuration&aggregate=mean", "", Kind::kJson, 200},
      {"GET", sweep + "/results?unit=x", "", Kind::kJson, 400},
      {"GET", sweep + "/configurations", "", Kind::kJson, 200},
      {"GET", sweep + "/configurations?unit=configuration", "", Kind::kJson, 200},
      {"GET", sweep + "/results.csv", "", Kind::kCsv, 200},
      {"GET", sweep + "/events", "", Kind::kSse, 200},
      {"GET", sweep + "/trials", "", Kind::kJson, 200},
      {"GET", sweep + "/trials?filter=ttf>x", "", Kind::kJson, 400},
      {"GET", sweep + "/trials/0", "", Kind::kJson, 200},
      {"GET", sweep + "/trials/2", "", Kind::kJson, 404},
      {"GET", sweep + "/trials/0/telemetry", "", Kind::kSseHead, 200},
      {"GET", sweep + "/trials/0/replay", "", Kind::kJson, 409},
      {"GET", "/api/v1/maps", "", Kind::kJson, 200},
      {"GET", "/api/v1/patrol-strategies", "", Kind::kJson, 200},
      {"GET", "/api/v1/role-policies", "", Kind::kJson, 200},
      {"GET", "/api/v1/maps/office", "", Kind::kJson, 200},
      {"GET", "/api/v1/maps/nowhere", "", Kind::kJson, 404},
      {"GET", "/api/v1/maps/office/occupancy.png", "", Kind::kPng, 200},
      {"GET", "/api/v1/maps/office/signal.png?source=corner", "", Kind::kPng, 200},
      {"GET", "/api/v1/maps/office/signal.png?source=nowhere", "", Kind::kJson, 404},
      {"GET", "/api/v1/workers", "", Kind::kJson, 200},
      {"GET", "/api/v1/nothing", "", Kind::kJson, 404},
      // Cancelling keeps it empty; then its answers once more.
      {"POST", sweep + ":cancel", "", Kind::kJson, 200},
      {"POST", sweep + "/cancel", "", Kind::kJson, 200},
      {"GET", sweep + "/results", "", Kind::kJson, 200},
      {"GET", sweep + "/configurations", "", Kind::kJson, 200},
      {"GET", sweep + "/events", "", Kind::kSse, 200},
      {"GET", sweep + "/trials", "", Kind::kJson, 200},
  };
  // Every sweep route on a sweep that does not exist: a JSON 404.
  for (const char* tail : {"", "/results", "/configurations", "/results.csv", "/events", "/trials", "/trials/0",
                           "/trials/0/telemetry", "/trials/0/replay"}) {
    cases.push_back({"GET", none + tail, "", Kind::kJson, 404});
  }
  cases.push_back({"POST", none + ":cancel", "", Kind::kJson, 404});
  cases.push_back({"POST", none + "/cancel", "", Kind::kJson, 404});

  for (const Case& c : cases) {
    SCOPED_TRACE(c.method + " " + c.target);
    const bool streamed = c.kind == Kind::kSse || c.kind == Kind::kSseHead ||
                          c.target.find("/events") != std::string::npos ||
                          c.target.find("/telemetry") != std::string::npos;
    const Reply r = streamed ? stream(c.target, c.kind == Kind::kSseHead) : call(c.method, c.target, c.body);
    EXPECT_EQ(r.status, c.status) << r.body.substr(0, 300);
    switch (c.kind) {
      case Kind::kJson: {
        EXPECT_EQ(r.content_type, "application/json");
        const Json j = r.json();
        ASSERT_FALSE(j.is_discarded()) << "not JSON: " << r.body.substr(0, 300);
        if (c.status >= 400) {
          EXPECT_TRUE(j["error"].is_object()) << r.body;
        }
        break;
      }
      case Kind::kCsv:
        EXPECT_EQ(r.content_type, "text/csv");
        EXPECT_EQ(std::count(r.body.begin(), r.body.end(), '\n'), 1) << "an empty sweep's CSV is its header: " << r.body;
        break;
      case Kind::kPng:
        EXPECT_EQ(r.content_type, "image/png");
        EXPECT_EQ(r.body.substr(1, 3), "PNG");
        break;
      case Kind::kSse: {
        EXPECT_EQ(r.content_type, "text/event-stream");
        const auto events = ParseEvents(r.body);
        ASSERT_FALSE(events.empty()) << r.body;
        EXPECT_EQ(events.front().first, "progress");
        EXPECT_FALSE(events.front().second.is_discarded()) << r.body;
        EXPECT_EQ(events.front().second["sweep"]["done"], 0) << r.body;
        break;
      }
      case Kind::kSseHead:
        EXPECT_EQ(r.content_type, "text/event-stream");
        break;
      case Kind::kHtml:
        EXPECT_NE(r.content_type.find("text/html"), std::string::npos) << r.content_type;
        break;
      case Kind::kScript:
        EXPECT_NE(r.content_type.find("javascript"), std::string::npos) << r.content_type;
        break;
      case Kind::kText:
        EXPECT_EQ(r.content_type.rfind("text/plain", 0), 0u) << r.content_type;
        break;
    }
  }
  // An empty sweep's results: no trials and no report.
  const Json results = call("GET", sweep + "/results").json();
  EXPECT_EQ(results["trials"], 0);
  EXPECT_TRUE(results["report"].is_null()) << results.dump();

  // Every route the tables register has a case above (matched as httplib
  // matches it: the whole path against the pattern).
  const std::string server_dir = std::string(VIGIL_WEB_ROOT) + "/../server/";
  const std::regex route(R"re(\{(?:M|RestRoute::Method)::k(Get|Post),\s*(?:R"\((.*?)\)"|"(.*?)"))re");
  const std::regex direct(R"re(\bh\.(Get|Post)\("([^"]+)")re");
  int routes = 0;
  for (const char* file : {"rest_sweeps.cc", "rest_trials.cc", "rest_maps.cc", "rest_workers.cc", "rest_api.cc"}) {
    const std::string text = test_util::ReadAll(server_dir + file);
    ASSERT_FALSE(text.empty()) << server_dir + file;
    auto check = [&](const std::string& method, const std::string& pattern) {
      if (pattern == ".*") return;  // the catch-all POST: "/api/v1/nothing"'s kind
      ++routes;
      const std::regex re(pattern);
      const bool covered = std::any_of(cases.begin(), cases.end(), [&](const Case& c) {
        return c.method == method && std::regex_match(c.target.substr(0, c.target.find('?')), re);
      });
      EXPECT_TRUE(covered) << file << ": no case for " << method << " " << pattern;
    };
    for (std::sregex_iterator it(text.begin(), text.end(), route), end; it != end; ++it) {
      check((*it)[1] == "Get" ? "GET" : "POST", (*it)[2].matched ? (*it)[2].str() : (*it)[3].str());
    }
    for (std::sregex_iterator it(text.begin(), text.end(), direct), end; it != end; ++it) {
      check((*it)[1] == "Get" ? "GET" : "POST", (*it)[2].str());
    }
  }
  EXPECT_GE(routes, 20) << "the route tables' sources were not read as expected";
  EXPECT_TRUE(server.running());
}

}  // namespace
}  // namespace vigil
