// `vigil sweep` and `vigil analyze` as a user runs them: a preset expanded,
// a sweep run locally into a CSV that pandas can read, and that CSV analysed.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/test_util.h"

namespace vigil {
namespace {

using test_util::ReadAll;
using test_util::RunCommand;
using test_util::ScratchDir;

const std::string kVigil = std::string(VIGIL_CLI_PATH);
const std::string kPath = std::string(" --map-path ") + VIGIL_SHARED_MAPS_DIR;

TEST(SweepCli, PaperPresetExpandsToTableOne) {
  auto r = RunCommand(kVigil + " sweep expand --preset paper" + kPath);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("sweep 'paper': 87480 trials"), std::string::npos) << r.out;
  for (const char* block : {"cumberland         6     11340", "cumberland        12     21060",
                            "office            12     21060", "office            20     34020"}) {
    EXPECT_NE(r.out.find(block), std::string::npos) << block << "\n" << r.out;
  }
}

TEST(SweepCli, InvalidSpecListsEveryErrorWithItsPath) {
  ScratchDir tmp;
  const std::string spec = tmp.Write("bad.json", R"({"name": "x", "base_seed": 1, "repeats": 2,
    "maps": [{"map": "cumberland", "n": [12], "sources": ["open", "cellar"]}],
    "grid": {"k": [0, 13], "comm_range": [1, 2, -3], "algorithm": ["pso"]}})");
  auto r = RunCommand(kVigil + " sweep expand " + spec + kPath);
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("/grid/comm_range/2: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/grid/k: 13 exceeds N = 12"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/maps/0/sources/1: map 'cumberland' has no source 'cellar'"), std::string::npos) << r.out;
}

// A spec with variants: the count per (map, N) is the sum over them, each
// variant's trials are listed, and the samples name their role policy.
TEST(SweepCli, ExpandListsEachVariant) {
  ScratchDir tmp;
  const std::string spec = tmp.Write("variants.json", R"({"name": "v", "base_seed": 3, "repeats": 2,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": "all", "pm": [true, false]},
    "variants": [{"roles": "static"}, {"roles": "give-up", "give_up_after": [100, 300], "k": [2, 6]}]})");
  auto r = RunCommand(kVigil + " sweep expand " + spec + " --samples 4" + kPath);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  // static: 7 k x 2 PM x 2 repeats = 28; give-up: 2 k x 2 x 2 x 2 = 16.
  EXPECT_NE(r.out.find("sweep 'v': 44 trials"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0              28  roles=static"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1              16  give_up_after=[100, 300] roles=give-up k=[2, 6]"), std::string::npos) << r.out;
  // Samples every 11th trial: #33 is give-up's 6th (k 2, give_up_after
  // 300, PM true, repeat 1).
  EXPECT_NE(r.out.find("#33 map=cumberland n=6 k=2 algorithm=pso comm_range=4 pm=true source=open roles=give-up "
                       "give_up_after=300 repeat=1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("#0 map=cumberland n=6 k=0 algorithm=pso comm_range=4 pm=true source=open roles=static repeat=0"),
            std::string::npos) << r.out;
  // A bad variant value, by its path.
  const std::string bad = tmp.Write("bad.json", R"({"name": "v", "base_seed": 3, "repeats": 2,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}], "grid": {"k": "all", "pm": [true]},
    "variants": [{"roles": "static", "pm": false}, {"roles": "give-up", "k": [7]}]})");
  r = RunCommand(kVigil + " sweep expand " + bad + kPath);
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("/variants/0/pm: also set in /grid/pm"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("/variants/1/k: 7 exceeds N = 6"), std::string::npos) << r.out;
}

TEST(SweepCli, RunWritesACsvThatAnalyzeReads) {
  ScratchDir tmp;
  const std::string spec = tmp.Write("small.json", R"({"name": "small", "base_seed": 9, "repeats": 2,
    "maps": [{"map": "cumberland", "n": [4], "sources": ["open"]}],
    "grid": {"k": "all", "algorithm": ["hcpso", "ecoli"], "pm": [true, false]},
    "fixed": {"steps": 800, "comm_range": "global"}})");
  const std::string csv = tmp.str() + "/trials.csv";
  auto run = RunCommand(kVigil + " sweep run " + spec + " --out " + csv + " --quiet --threads 2" + kPath);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  EXPECT_NE(run.out.find("ran 40 trials"), std::string::npos) << run.out;  // 5 k x 2 algorithms x 2 PM x 2 repeats
  std::istringstream in(ReadAll(csv));
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found,", 0), 0u);
  int rows = 0;
  while (std::getline(in, line)) ++rows;
  EXPECT_EQ(rows, 40);

  // The same run twice gives the same bytes (trials are pure functions of their seeds).
  const std::string again = tmp.str() + "/again.csv";
  ASSERT_EQ(RunCommand(kVigil + " sweep run " + spec + " --out " + again + " --quiet --threads 1" + kPath).exit_code, 0);
  EXPECT_EQ(ReadAll(csv), ReadAll(again));

  auto table = RunCommand(kVigil + " analyze " + csv + " --bootstrap 200");
  ASSERT_EQ(table.exit_code, 0) << table.out;
  EXPECT_NE(table.out.find("KNEE"), std::string::npos) << table.out;
  auto json = RunCommand(kVigil + " analyze " + csv + " --format json --bootstrap 200 --seed 4");
  ASSERT_EQ(json.exit_code, 0) << json.out;
  const auto j = nlohmann::json::parse(json.out);
  EXPECT_EQ(j["trials"], 40);
  EXPECT_EQ(j["bootstrap"]["seed"], 4);
  // 2 algorithms x 2 PM x 5 distributions (N = 4 has a 50/50).
  EXPECT_EQ(j["points"].size(), 20u);
  // Reproducible with the seed.
  EXPECT_EQ(RunCommand(kVigil + " analyze " + csv + " --format json --bootstrap 200 --seed 4").out, json.out);

  // The configuration unit: the spec's repeats collapse into configurations.
  auto cj = RunCommand(kVigil + " analyze " + csv + " --format json --bootstrap 100 --unit configuration");
  ASSERT_EQ(cj.exit_code, 0) << cj.out;
  const auto c = nlohmann::json::parse(cj.out);
  EXPECT_EQ(c["unit"], "configuration");
  EXPECT_EQ(c["aggregate"], "median");
  EXPECT_EQ(c["trials"], 40);
  EXPECT_EQ(c["units"], 20);  // 2 repeats of each of 5 k x 2 algorithms x 2 PM
  // Bad pairs are refused, naming the flag.
  auto bad = RunCommand(kVigil + " analyze " + csv + " --aggregate mean");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.out.find("--aggregate mean: only with --unit configuration"), std::string::npos) << bad.out;
  auto bad_unit = RunCommand(kVigil + " analyze " + csv + " --unit repeat");
  EXPECT_NE(bad_unit.exit_code, 0);
  EXPECT_NE(bad_unit.out.find("--unit"), std::string::npos) << bad_unit.out;
}

TEST(SweepCli, AnalyzeNamesTheLineAndColumnOfABadRow) {
  ScratchDir tmp;
  const std::string csv = tmp.Write("t.csv",
                                    "map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found\n"
                                    "cumberland,6,1,pso,4,true,open,0,1,30.5,120,true\n"
                                    "cumberland,6,2,pso,4,maybe,open,0,2,31.5,100,true\n");
  auto r = RunCommand(kVigil + " analyze " + csv);
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_NE(r.out.find("t.csv:3: column 'pm': 'maybe' is not true or false"), std::string::npos) << r.out;
}

// Names that are not vigil's, with terminal escapes in them (ESC [2J clears
// the screen, OSC 52 writes the clipboard), reach the terminal as text when
// `vigil sweep` and `vigil sim` quote them in their errors.
TEST(SweepCli, EscapesInNamesAreQuotedAsText) {
  ScratchDir tmp;
  const std::string evil = "\x1b[2J\x1b]52;c;cm0gLXJmIH4K\x07";
  const std::string shown = "\\u{1B}[2J\\u{1B}]52;c;cm0gLXJmIH4K\\u{7}";
  nlohmann::json spec = {{"name", "escapes"}, {"base_seed", 1}, {"repeats", 1},
                         {"maps", {{{"map", "cumberland" + evil}, {"n", {4}}, {"sources", {"open"}}}}},
                         {"grid", {{"k", {1}}, {"algorithm", {"pso" + evil}}}}};
  const std::string file = tmp.Write("spec.json", spec.dump());
  for (const std::string& command : {kVigil + " sweep expand " + file + kPath,
                                     kVigil + " sweep run " + file + " --out " + tmp.str() + "/t.csv" + kPath,
                                     kVigil + " sim --map \"$(printf 'cumberland\\033[2J\\033]52;c;cm0gLXJmIH4K\\007')\"" + kPath,
                                     kVigil + " sim --map cumberland --source \"$(printf '\\033[2J\\033]52;c;cm0gLXJmIH4K\\007')\"" + kPath}) {
    auto r = RunCommand(command);
    EXPECT_NE(r.exit_code, 0) << command << "\n" << r.out;
    EXPECT_EQ(r.out.find('\x1b'), std::string::npos) << command << "\n" << r.out;
    EXPECT_EQ(r.out.find('\x07'), std::string::npos) << command << "\n" << r.out;
    EXPECT_NE(r.out.find(shown), std::string::npos) << command << "\n" << r.out;
  }
}

}  // namespace
}  // namespace vigil
