// `vigil report` as a user runs it, on the demo preset run locally: the page
// shows the knees `vigil analyze` finds, lists every number of the paper's
// data file with a verdict per unit, marks a value that differs as differing,
// names where the idleness maxima come from, and refuses bad input without
// leaving a report behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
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
const std::string kPaperNumbers = VIGIL_PAPER_NUMBERS;

// The demo preset (252 trials) once for the whole suite.
class ReportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir;
    csv_ = dir_->str() + "/demo.csv";
    auto r = RunCommand(kVigil + " sweep run --preset demo --out " + csv_ + " --quiet" + kPath);
    ASSERT_EQ(r.exit_code, 0) << r.out;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static nlohmann::json Analyze(const std::string& args) {
    auto r = RunCommand(kVigil + " analyze " + csv_ + " --format json --bootstrap 200 --seed 3 " + args);
    EXPECT_EQ(r.exit_code, 0) << r.out;
    return nlohmann::json::parse(r.out, nullptr, false);
  }
  // The cell of claim `id` under `unit` in the page's table: its verdict.
  static std::string Verdict(const std::string& html, const std::string& id, const std::string& unit) {
    const auto row = html.find("<tr data-claim=\"" + id + "\">");
    if (row == std::string::npos) return "no row";
    const auto end = html.find("</tr>", row);
    const std::string tr = html.substr(row, end - row);
    std::smatch m;
    if (!std::regex_search(tr, m, std::regex("data-unit=\"" + unit + "\" data-verdict=\"([^\"]+)\""))) return "no cell";
    return m[1];
  }
  static ScratchDir* dir_;
  static std::string csv_;
};
ScratchDir* ReportCli::dir_ = nullptr;
std::string ReportCli::csv_;

std::string Knee(const nlohmann::json& analysis, bool pm) {
  for (const auto& p : analysis["points"]) {
    if (p["pm"] == pm && p["knee"] == true) return p["algorithm"].get<std::string>() + "|" + p["distribution"].get<std::string>();
  }
  return "";
}

TEST_F(ReportCli, ShowsTheKneesAnalyzeFindsAndEveryNumberOfThePaper) {
  ScratchDir out;
  auto r = RunCommand(kVigil + " report " + csv_ + " --out " + out.str() + "/rep --bootstrap 200 --seed 3");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string html = ReadAll(out.str() + "/rep/index.html");
  const auto cmp = nlohmann::json::parse(ReadAll(out.str() + "/rep/comparison.json"), nullptr, false);
  ASSERT_FALSE(cmp.is_discarded());

  const std::map<std::string, std::string> units = {
      {"trial", ""}, {"configuration_median", "--unit configuration"},
      {"configuration_mean", "--unit configuration --aggregate mean"}};
  for (const auto& [unit, args] : units) {
    const nlohmann::json a = Analyze(args);
    for (bool pm : {true, false}) {
      const std::string knee = Knee(a, pm);
      ASSERT_FALSE(knee.empty());
      EXPECT_EQ(cmp["knees"][unit][pm ? "pm_true" : "pm_false"], knee) << unit;
      if (unit != "trial") continue;
      // The figure (trial unit) rings the same point.
      const std::string svg_id = std::string("<svg xmlns=\"http://www.w3.org/2000/svg\" id=\"pareto-pm-") + (pm ? "true" : "false");
      const auto svg = html.find(svg_id);
      ASSERT_NE(svg, std::string::npos);
      const std::string fig = html.substr(svg, html.find("</svg>", svg) - svg);
      EXPECT_NE(fig.find("data-knee=\"" + knee + "\""), std::string::npos) << knee;
      const auto first = fig.find("data-knee=");
      EXPECT_EQ(fig.find("data-knee=", first + 1), std::string::npos) << "one knee per figure";
    }
  }

  // Every number of the data file has its row with the paper's text and a
  // verdict under each of the three units.
  const auto paper = nlohmann::json::parse(ReadAll(kPaperNumbers));
  ASSERT_EQ(paper["claims"].size(), cmp["claims"].size());
  for (const auto& c : paper["claims"]) {
    const std::string id = c["id"];
    const auto row = html.find("<tr data-claim=\"" + id + "\">");
    ASSERT_NE(row, std::string::npos) << id;
    const std::string tr = html.substr(row, html.find("</tr>", row) - row);
    std::string text = c["text"];
    text = std::regex_replace(text, std::regex("<"), "&lt;");  // the page escapes it
    EXPECT_NE(tr.find("<td class=\"paper\">" + text + "</td>"), std::string::npos) << id;
    for (const auto& [unit, _] : units) {
      EXPECT_NE(Verdict(html, id, unit), "no cell") << id << " " << unit;
    }
  }
  // The bootstrap ran 200 resamples, the paper 10,000: that must show.
  EXPECT_EQ(Verdict(html, "bootstrap", "trial"), "differs");
  // The demo has no 1.5 m... but it has 2.5 m: the Fisher numbers are answered.
  EXPECT_NE(Verdict(html, "pso.2.5m.odds_ratio", "trial"), "n/a");

  // Self-contained: no script, nothing fetched.
  EXPECT_EQ(html.find("<script"), std::string::npos);
  EXPECT_EQ(std::regex_search(html, std::regex("(src|href)=")), false);
  std::string rest = std::regex_replace(html, std::regex("http://www\\.w3\\.org/2000/svg"), "");
  EXPECT_EQ(rest.find("http"), std::string::npos);
}

TEST_F(ReportCli, SuccessFigureCarriesAnalyzesRates) {
  ScratchDir out;
  auto r = RunCommand(kVigil + " report " + csv_ + " --out " + out.str() + " --bootstrap 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string html = ReadAll(out.str() + "/index.html");
  // The demo is Cumberland N = 6, one of the paper caption's two groups, so
  // the figure's rates are analyze's PSO rates.
  const nlohmann::json a = Analyze("");
  int checked = 0;
  for (const auto& s : a["success"]) {
    if (s["algorithm"] != "pso") continue;
    char buf[160];
    const std::string range = s["comm_range"] == "global" ? "global" : s["comm_range"].get<std::string>() + " m";
    std::snprintf(buf, sizeof buf, "%s at %s: %.1f%% (%d of %d)", s["distribution"].get<std::string>().c_str(),
                  range.c_str(), 100 * s["rate"].get<double>(), s["found"].get<int>(), s["units"].get<int>());
    EXPECT_NE(html.find(buf), std::string::npos) << buf;
    ++checked;
  }
  EXPECT_EQ(checked, 20);  // 5 distributions x 2 ranges x 2 PM
  // Without a bootstrap, the rates cannot be compared: n/a, never "agrees".
  EXPECT_EQ(Verdict(html, "pm_true.knee_rate", "trial"), "n/a");
}

TEST_F(ReportCli, AValueThatDiffersIsMarkedDiffersAndOneThatMatchesAgrees) {
  const nlohmann::json a = Analyze("");
  std::string alg, dist;
  double rate = 0;
  for (const auto& p : a["points"]) {
    if (p["pm"] == true && p["knee"] == true) {
      alg = p["algorithm"];
      dist = p["distribution"];
      rate = p["knee_rate"];
    }
  }
  ASSERT_FALSE(alg.empty());
  const std::string other = dist == "All Search" ? "Patrol Skew" : "All Search";
  auto claim = [](const std::string& id, const std::string& kind) {
    return nlohmann::json{{"id", id}, {"kind", kind}, {"text", id}, {"where", "section 3"}, {"quote", "made up"}};
  };
  nlohmann::json same = claim("same_knee", "knee"), moved = claim("moved_knee", "knee");
  same.update({{"pm", true}, {"scope", "all"}, {"algorithm", alg}, {"distribution", dist}});
  moved.update({{"pm", true}, {"scope", "all"}, {"algorithm", alg}, {"distribution", other}});
  nlohmann::json near = claim("near_rate", "knee_rate"), far = claim("far_rate", "knee_rate");
  near.update({{"pm", true}, {"scope", "all"}, {"algorithm", alg}, {"distribution", dist}, {"value", rate}});
  far.update({{"pm", true}, {"scope", "all"}, {"algorithm", alg}, {"distribution", dist}, {"value", rate > 0.5 ? rate - 0.3 : rate + 0.3}});
  ScratchDir out;
  const std::string file = out.Write("paper.json", nlohmann::json{{"claims", {same, moved, near, far}}}.dump());
  auto r = RunCommand(kVigil + " report " + csv_ + " --out " + out.str() + "/rep --bootstrap 200 --seed 3 --paper " + file);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string html = ReadAll(out.str() + "/rep/index.html");
  EXPECT_EQ(Verdict(html, "same_knee", "trial"), "agrees");
  EXPECT_EQ(Verdict(html, "moved_knee", "trial"), "differs");
  EXPECT_EQ(Verdict(html, "near_rate", "trial"), "agrees");
  EXPECT_EQ(Verdict(html, "far_rate", "trial"), "differs");
}

TEST_F(ReportCli, NamesTheTrialsThatMakeTheIdlenessMaxima) {
  ScratchDir out;
  auto r = RunCommand(kVigil + " report " + csv_ + " --out " + out.str() + " --bootstrap 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string html = ReadAll(out.str() + "/index.html");
  // The highest idleness of the table, found here from the CSV itself.
  std::istringstream in(ReadAll(csv_));
  std::string line;
  std::getline(in, line);
  double best = -1;
  std::vector<std::string> worst;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (std::stod(f[9]) > best) {
      best = std::stod(f[9]);
      worst = f;
    }
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, "cumberland N=6: %.1f s &mdash; ", best);
  const auto at = html.find(buf);
  ASSERT_NE(at, std::string::npos) << buf;
  const std::string li = html.substr(at, html.find("</li>", at) - at);
  EXPECT_NE(li.find("k = " + worst[2] + " of 6"), std::string::npos) << li;
  EXPECT_NE(li.find("repeat " + worst[7]), std::string::npos) << li;
  EXPECT_NE(li.find(worst[11] == "true" ? "found the source" : "never found the source"), std::string::npos) << li;
}

TEST_F(ReportCli, BadInputIsRefusedNamingItAndLeavesNoReport) {
  ScratchDir out;
  const std::string dir = out.str() + "/rep";
  auto expect_refused = [&](const std::string& args, int code, const std::string& message) {
    auto r = RunCommand(kVigil + " report " + args + " --out " + dir + " --bootstrap 0");
    EXPECT_EQ(r.exit_code, code) << args << "\n" << r.out;
    EXPECT_NE(r.out.find(message), std::string::npos) << args << "\n" << r.out;
    EXPECT_FALSE(std::filesystem::exists(dir + "/index.html")) << args;
    EXPECT_FALSE(std::filesystem::exists(dir + "/comparison.json")) << args;
  };
  std::string text = ReadAll(kPaperNumbers);
  text.replace(text.find("\"Patrol Skew\""), 13, "\"Patroller Skew\"");
  const std::string bad_paper = out.Write("paper.json", text);
  expect_refused(csv_ + " --paper " + bad_paper,
                 3, "claims[1] (pm_true.knee): field 'distribution': 'Patroller Skew' is not a distribution");
  expect_refused(csv_ + " --paper " + out.str() + "/none.json", 4, "none.json: cannot open");
  std::string rows = ReadAll(csv_);
  const auto second = rows.find('\n') + 1;
  const auto comma = rows.find(',', rows.find(',', rows.find(',', second) + 1) + 1);  // after map, n, k
  rows.replace(second, comma - second, "cumberland,6,x");
  const std::string bad_csv = out.Write("bad.csv", rows);
  expect_refused(bad_csv, 3, "bad.csv:2: column 'k'");
  expect_refused(out.str() + "/missing.csv", 4, "missing.csv: cannot open");
  expect_refused(csv_ + " --sweep 1", 3, "give a trial CSV or --sweep ID (one of them)");
  expect_refused("--sweep x", 3, "--sweep: 'x' is not a positive integer");
}

}  // namespace
}  // namespace vigil
