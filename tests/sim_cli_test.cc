// `vigil sim` run as a user runs it: parameters from flags and from a JSON
// file, the outcome as JSON, telemetry files, and determinism across
// separate processes.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <cmath>
#include <sstream>
#include <vector>
#include <string>

#include "catalog/map_catalog.h"
#include "tests/test_util.h"

namespace vigil {
namespace {

using test_util::ReadAll;
using test_util::RunCommand;
using test_util::ScratchDir;

const std::string kSim = std::string(VIGIL_CLI_PATH) + " sim --map-path " + VIGIL_SHARED_MAPS_DIR;

nlohmann::json Outcome(const std::string& args) {
  auto r = RunCommand(kSim + " " + args);
  EXPECT_EQ(r.exit_code, 0) << r.out;
  auto j = nlohmann::json::parse(r.out, nullptr, false);
  EXPECT_FALSE(j.is_discarded()) << r.out;
  j.erase("wall_ms");  // the only field that may differ between runs
  return j;
}

TEST(SimCli, SameSeedSameOutcomeAndTelemetryAcrossProcesses) {
  ScratchDir tmp;
  const std::string a = tmp.str() + "/a.ndjson", b = tmp.str() + "/b.ndjson";
  const std::string args = "--map cumberland --n 6 --k 3 --algorithm hcpso --comm-range 2.5 --seed 42";
  const auto first = Outcome(args + " --telemetry " + a);
  const auto second = Outcome(args + " --telemetry " + b);
  EXPECT_EQ(first, second);
  const std::string ta = ReadAll(a);
  EXPECT_FALSE(ta.empty());
  EXPECT_EQ(ta, ReadAll(b));
  const auto other = Outcome("--map cumberland --n 6 --k 3 --algorithm hcpso --comm-range 2.5 --seed 43");
  EXPECT_NE(first["node_idleness"], other["node_idleness"]);
}

TEST(SimCli, OutcomeHasTheDocumentedFieldsAndEchoesParameters) {
  const auto j = Outcome("--map office --n 8 --k 2 --algorithm ecoli --comm-range global --pm false "
                         "--seed 7 --steps 900 --c2 2.0");
  for (const char* key : {"idleness", "ttf", "found", "max_idleness", "onset", "found_step", "found_by",
                          "search_steps", "searchers", "node_idleness", "params", "visit_idleness",
                          "visit_idleness_worst", "visit_idleness_sd", "visit_idleness_max", "interference",
                          "role_switches", "robot_role_switches", "robot_search_steps"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["params"]["roles"], "static");
  EXPECT_EQ(j["role_switches"], 0);
  EXPECT_EQ(j["robot_role_switches"], nlohmann::json(std::vector<int>(8, 0)));
  ASSERT_EQ(j["robot_search_steps"].size(), 8u);
  int searched = 0;
  for (const auto& v : j["robot_search_steps"]) searched += v.get<int>();
  EXPECT_EQ(searched, j["search_steps"].get<int>());
  EXPECT_EQ(j["params"]["comm_range"], "global");
  EXPECT_EQ(j["params"]["pm"], "false");
  EXPECT_EQ(j["params"]["c2"], "2");
  EXPECT_EQ(j["params"]["source"], "open");  // a missing --source is the map's first
  EXPECT_EQ(j["params"]["steps"], "900");
  EXPECT_EQ(j["searchers"].size(), 2u);
  EXPECT_EQ(j["params"]["patrol"], "sebs");
  EXPECT_EQ(j["params"]["interference_distance"], "0");
  EXPECT_TRUE(j["interference"].is_null()) << "not measured by default";
  const auto measured = Outcome("--map office --n 8 --k 2 --seed 7 --steps 900 --interference-distance 2");
  EXPECT_TRUE(measured["interference"].is_number_integer());
  EXPECT_EQ(measured["idleness"], Outcome("--map office --n 8 --k 2 --seed 7 --steps 900")["idleness"])
      << "interference_distance measures only";
  EXPECT_LE(j["visit_idleness"].get<double>(), j["visit_idleness_worst"].get<double>());
  EXPECT_LE(j["visit_idleness_worst"].get<double>(), j["visit_idleness_max"].get<double>());
  const int onset = j["onset"];
  EXPECT_GE(onset, 400);
  EXPECT_LE(onset, 600);
  if (j["found"] == false) {
    EXPECT_EQ(j["ttf"], 900 - onset);  // censored
  } else {
    EXPECT_EQ(j["ttf"], j["found_step"].get<int>() - onset);
  }
}

// A give-up team switches roles: the outcome says how often, per robot,
// and how long each searched; the same trial under static never switches.
TEST(SimCli, PrintsRoleSwitchesPerRobot) {
  const std::string trial = "--map cumberland --n 4 --k 4 --algorithm pso --pm true --comm-range 1.5 "
                            "--steps 1200 --seed 11";
  const auto adaptive = Outcome(trial + " --roles give-up --give-up-after 20");
  EXPECT_EQ(adaptive["params"]["roles"], "give-up");
  EXPECT_EQ(adaptive["params"]["give_up_after"], "20");
  const int switches = adaptive["role_switches"];
  EXPECT_GT(switches, 0);
  int per_robot = 0, searched = 0;
  ASSERT_EQ(adaptive["robot_role_switches"].size(), 4u);
  ASSERT_EQ(adaptive["robot_search_steps"].size(), 4u);
  for (const auto& v : adaptive["robot_role_switches"]) per_robot += v.get<int>();
  for (const auto& v : adaptive["robot_search_steps"]) searched += v.get<int>();
  EXPECT_EQ(per_robot, switches);
  EXPECT_EQ(searched, adaptive["search_steps"].get<int>());
  const auto fixed = Outcome(trial);
  EXPECT_EQ(fixed["role_switches"], 0);
  EXPECT_GT(fixed["search_steps"].get<int>(), searched) << "searchers that give up search less";
}

TEST(SimCli, ConfigFileSetsParametersAndFlagsWin) {
  ScratchDir tmp;
  const std::string cfg = tmp.Write("trial.json", R"({"map": "cumberland", "n": 6, "k": 6,
      "algorithm": "pso", "comm_range": "global", "pm": false, "seed": 5, "steps": 800})");
  const auto from_file = Outcome("--config " + cfg);
  EXPECT_EQ(from_file["params"]["k"], "6");
  EXPECT_EQ(from_file["params"]["steps"], "800");
  const auto overridden = Outcome("--config " + cfg + " --k 2");
  EXPECT_EQ(overridden["params"]["k"], "2");
  EXPECT_EQ(overridden["params"]["n"], "6");
  EXPECT_EQ(overridden["searchers"].size(), 2u);
}

TEST(SimCli, CsvTelemetryHasOneRowPerRobotPerStep) {
  ScratchDir tmp;
  const std::string csv = tmp.str() + "/t.csv";
  Outcome("--map office --n 5 --k 2 --steps 300 --onset-min 50 --onset-max 60 --telemetry " + csv);
  std::istringstream in(ReadAll(csv));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line.rfind("step,robot,role,mode,x,y,", 0), 0u) << line;
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 300 * 5);
}

// Every robot position of a search-heavy trial lies on a free cell, and no
// robot moves more than 0.4 m in a step.
TEST(SimCli, RobotsStayOnFreeCellsAndWithinSpeed) {
  ScratchDir tmp;
  auto bundle = MapCatalog({VIGIL_PROJECT_MAPS_DIR}).Load("office");
  ASSERT_TRUE(bundle.ok());
  const OccupancyGrid& grid = bundle.value()->grid();
  for (const char* algorithm : {"pso", "ecoli", "hcpso"}) {
    const std::string csv = tmp.str() + "/" + algorithm + ".csv";
    Outcome(std::string("--map office --source obstructed --n 10 --k 10 --pm false --comm-range 2.5 ") +
            "--algorithm " + algorithm + " --seed 3 --telemetry " + csv);
    std::istringstream in(ReadAll(csv));
    std::string line;
    std::getline(in, line);
    std::vector<Point> last(10);
    int rows = 0;
    while (std::getline(in, line)) {
      std::istringstream ls(line);
      std::string f[6];
      for (auto& x : f) std::getline(ls, x, ',');
      const int robot = std::stoi(f[1]);
      const Point p{std::stod(f[4]), std::stod(f[5])};
      ASSERT_TRUE(grid.free(grid.cell_of(p))) << algorithm << ": " << line;
      if (rows >= 10) {
        ASSERT_LE(std::hypot(p.x - last[robot].x, p.y - last[robot].y), 0.4 + 1e-6) << algorithm << ": " << line;
      }
      last[robot] = p;
      ++rows;
    }
    EXPECT_EQ(rows, 2000 * 10);
  }
}

TEST(SimCli, BadParametersNameTheField) {
  ScratchDir tmp;
  auto k = RunCommand(kSim + " --map cumberland --n 12 --k 13");
  EXPECT_EQ(k.exit_code, 3) << k.out;
  EXPECT_NE(k.out.find("k: 13 exceeds n = 12"), std::string::npos) << k.out;
  auto algo = RunCommand(kSim + " --map cumberland --algorithm aco");
  EXPECT_EQ(algo.exit_code, 3);
  EXPECT_NE(algo.out.find("algorithm: unknown 'aco' (known: pso, ecoli, hcpso)"), std::string::npos) << algo.out;
  auto patrol = RunCommand(kSim + " --map cumberland --patrol nope");
  EXPECT_EQ(patrol.exit_code, 3);
  EXPECT_NE(patrol.out.find("patrol: unknown 'nope' (known: "), std::string::npos) << patrol.out;
  EXPECT_NE(patrol.out.find("sebs"), std::string::npos) << patrol.out;
  auto distance = RunCommand(kSim + " --map cumberland --interference-distance -1");
  EXPECT_EQ(distance.exit_code, 3);
  EXPECT_NE(distance.out.find("interference_distance: must be a number of metres in [0, 1000]"), std::string::npos)
      << distance.out;
  auto range = RunCommand(kSim + " --map cumberland --comm-range far");
  EXPECT_EQ(range.exit_code, 3);
  EXPECT_NE(range.out.find("--comm-range: 'far' is not a number of metres or 'global'"), std::string::npos)
      << range.out;
  const std::string cfg = tmp.Write("bad.json", R"({"n": 6, "warp": 9})");
  auto unknown = RunCommand(kSim + " --config " + cfg);
  EXPECT_EQ(unknown.exit_code, 3);
  EXPECT_NE(unknown.out.find("bad.json: /warp: unknown parameter"), std::string::npos) << unknown.out;
  auto source = RunCommand(kSim + " --map office --source basement");
  EXPECT_EQ(source.exit_code, 4) << source.out;
}

}  // namespace
}  // namespace vigil
