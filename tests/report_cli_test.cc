// `vigil report` as a user runs it, on the demo preset run locally: the page
// shows the knees `vigil analyze` finds, lists every number of the paper's
// data file with a verdict per unit, marks a value that differs as differing,
// names where the idleness maxima come from, and refuses bad input without
// leaving a report behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>

#include "core/trial_table.h"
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
  // The same numbers as numbers, for programs: the paper's beside each
  // claim but a knee, vigil's in each case (the text's number, rounded as
  // printed), null for a knee.
  int numbers = 0;
  for (std::size_t i = 0; i < paper["claims"].size(); ++i) {
    const auto& c = paper["claims"][i];
    const auto& jc = cmp["claims"][i];
    ASSERT_EQ(jc["id"], c["id"]);
    if (c["kind"] == "knee") {
      EXPECT_FALSE(jc.contains("paper_value")) << c["id"];
      for (const auto& cc : jc["vigil"]["trial"]["cases"]) EXPECT_TRUE(cc["number"].is_null()) << c["id"];
      continue;
    }
    EXPECT_EQ(jc["paper_value"], c["value"]) << c["id"];
    EXPECT_EQ(jc["paper_below"], c.value("bound", "") == "below") << c["id"];
    for (const auto& cc : jc["vigil"]["trial"]["cases"]) {
      if (cc["verdict"] == "n/a" || cc["number"].is_null()) continue;
      const double v = cc["number"];
      const std::string text = cc["value"];
      char buf[64];
      if (c["kind"] == "mw_r") std::snprintf(buf, sizeof buf, "r=%.3f", v);
      else if (c["kind"] == "mw_u") std::snprintf(buf, sizeof buf, "U=%.1f (n1 n2 = %.0f)", v, cc["n1_times_n2"].get<double>());
      else if (c["kind"] == "fisher_or") std::snprintf(buf, sizeof buf, "OR=%.1f", v);
      else if (c["kind"] == "bootstrap") std::snprintf(buf, sizeof buf, "%.0f", v);
      else if (c["kind"] == "median_change") std::snprintf(buf, sizeof buf, "%+.0f%%", 100 * v);
      else if (c["kind"] == "mw_p" || c["kind"] == "fisher_p") std::snprintf(buf, sizeof buf, v < 0.001 ? "p<0.001" : "p=%.3f", v);
      else std::snprintf(buf, sizeof buf, "%.1f%%", 100 * v);  // the rates
      EXPECT_EQ(text.rfind(buf, 0), 0u) << c["id"] << ": " << text << " vs " << buf;
      ++numbers;
    }
  }
  EXPECT_GT(numbers, 10);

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
    // comm_range: metres as a JSON number, or "global".
    ASSERT_TRUE(s["comm_range"] == "global" || s["comm_range"].is_number()) << s["comm_range"];
    const std::string range = s["comm_range"] == "global" ? "global" : TrialCsvReal(s["comm_range"].get<double>()) + " m";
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

// A trial table from elsewhere can hold anything in its text columns. Each
// value below is markup (a script, an attribute cut short by a quote, an
// entity, the end of a CDATA section, an ESC) with a word saying where it
// came from.
std::string Markup(const std::string& where) {
  return "<script>alert('" + where + "')</script>\"'&amp;]]><img src=x onerror=alert(1)>\x1b[2J";
}
// The same as the page must show it.
std::string Escaped(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      case '\x1b': out += "&#xFFFD;"; break;
      default: out += c;
    }
  }
  return out;
}
// One CSV field, quoted (RFC 4180).
std::string Quoted(const std::string& s) {
  std::string q = "\"";
  q += std::regex_replace(s, std::regex("\""), "\"\"");
  return q += "\"";
}

// `csv` with each row's text columns rewritten by `rewrite(column, value)`.
std::string RewriteTable(const std::string& csv, const std::function<std::string(const std::string&, const std::string&)>& rewrite) {
  std::istringstream in(csv);
  std::string header, line, out;
  std::getline(in, header);
  out = header + "\n";
  std::vector<std::string> names;
  std::stringstream hs(header);
  for (std::string x; std::getline(hs, x, ',');) names.push_back(x);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::size_t i = 0;
    std::string row;
    for (std::string x; std::getline(ls, x, ','); ++i) {
      if (i) row += ',';
      row += rewrite(names.at(i), x);
    }
    if (line.back() == ',') row += ",";  // an empty last field
    out += row + "\n";
  }
  return out;
}

// Every element and attribute of `html` (outside <style>) as a parser
// would see them; `error` says where it is not a well-formed tag.
struct Markups {
  std::set<std::string> elements, attributes;
  std::string error;
};
Markups ParseTags(std::string html) {
  Markups m;
  const auto style = html.find("<style>"), style_end = html.find("</style>");
  if (style != std::string::npos && style_end != std::string::npos) html.erase(style + 7, style_end - style - 7);
  const std::regex tag(R"re(<(/?)([A-Za-z!][A-Za-z0-9]*)((?:\s+[A-Za-z0-9:-]+(?:="[^"<>]*")?)*)\s*/?>)re");
  const std::regex attribute(R"re(\s+([A-Za-z0-9:-]+))re");
  for (std::size_t at = html.find('<'); at != std::string::npos; at = html.find('<', at + 1)) {
    std::smatch t;
    const std::string rest = html.substr(at, 2000);
    if (!std::regex_search(rest, t, tag, std::regex_constants::match_continuous)) {
      m.error = "not a tag at " + std::to_string(at) + ": " + rest.substr(0, 120);
      return m;
    }
    m.elements.insert(t[2]);
    const std::string attrs = std::regex_replace(t[3].str(), std::regex(R"re(="[^"]*")re"), "");
    for (auto it = std::sregex_iterator(attrs.begin(), attrs.end(), attribute); it != std::sregex_iterator(); ++it) {
      m.attributes.insert((*it)[1]);
    }
  }
  return m;
}

// Markup in every text column of the table (map, algorithm, source, and
// those the report does not show), in the table's file name and in every
// string of the paper's numbers is text on the page: it appears only
// escaped, and the page has no element or attribute the report of the
// clean table lacks.
TEST_F(ReportCli, MarkupInTheTableIsTextOnThePage) {
  ScratchDir out;
  const std::string csv = RewriteTable(ReadAll(csv_), [](const std::string& column, const std::string& v) {
    if (column == "map") return Quoted(v + Markup("map"));
    if (column == "algorithm") return Quoted(v == "pso" ? v : v == "hcpso" ? v + Markup("alg") : Markup("ecoli"));
    if (column == "source") return Quoted(v + Markup("source"));
    if (column == "map_sha256" || column == "found_by") return Quoted(Markup(column));
    return v;
  });
  const std::string file = out.str() + "/t" + "<b>&\"]]>.csv";  // no ' : the shell quotes it with those
  { std::ofstream(file, std::ios::binary) << csv; }
  nlohmann::json claim = {{"id", Markup("id")},       {"kind", "knee"},          {"pm", true},
                          {"scope", "all"},           {"algorithm", "hcpso" + Markup("alg")},
                          {"distribution", "Patrol Skew"},
                          {"text", Markup("text")},   {"where", Markup("where")}, {"quote", Markup("quote")},
                          {"note", Markup("note")}};
  const std::string paper = out.Write("paper.json", nlohmann::json{{"paper", Markup("paper")}, {"claims", {claim}}}.dump());
  auto r = RunCommand(kVigil + " report '" + file + "' --out " + out.str() + "/rep --bootstrap 20 --paper " + paper);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::string html = ReadAll(out.str() + "/rep/index.html");
  EXPECT_EQ(std::regex_search(html, std::regex("<script", std::regex::icase)), false);
  EXPECT_EQ(html.find('\x1b'), std::string::npos);
  for (const char* where : {"map", "alg", "ecoli", "source", "id", "text", "where", "quote", "note", "paper"}) {
    EXPECT_EQ(html.find(Markup(where)), std::string::npos) << where;
    EXPECT_NE(html.find(Escaped(Markup(where))), std::string::npos) << where << " is not on the page";
  }
  EXPECT_NE(html.find(Escaped(file)), std::string::npos) << "the file's name";
  EXPECT_NE(html.find(Escaped("cumberland" + Markup("map") + " N=6") + ": idleness"), std::string::npos)
      << "the trade-off's caption";

  // As a parser reads it: well-formed tags only, and no element or
  // attribute the clean table's page does not have (no script, no on*).
  ScratchDir clean;
  auto c = RunCommand(kVigil + " report " + csv_ + " --out " + clean.str() + " --bootstrap 20 --paper " + paper);
  ASSERT_EQ(c.exit_code, 0) << c.out;
  const Markups hostile = ParseTags(html), plain = ParseTags(ReadAll(clean.str() + "/index.html"));
  EXPECT_EQ(hostile.error, "");
  EXPECT_EQ(plain.error, "");
  for (const std::string& e : hostile.elements) EXPECT_TRUE(plain.elements.count(e)) << "element <" << e << ">";
  for (const std::string& a : hostile.attributes) EXPECT_TRUE(plain.attributes.count(a)) << "attribute " << a;
  EXPECT_GT(hostile.elements.count("figcaption"), 0u);

  // The table for programs holds the values as they are.
  const auto cmp = nlohmann::json::parse(ReadAll(out.str() + "/rep/comparison.json"), nullptr, false);
  ASSERT_FALSE(cmp.is_discarded());
  EXPECT_EQ(cmp["source"], file);
}

// `vigil analyze` of a table whose text columns hold terminal escapes (ESC
// [2J clears the screen, OSC 52 writes the clipboard, a C1 CSI, a bidi
// override): in every format none reaches the terminal. The table and the
// CSV print them as \u{1B}; JSON as \u001b, and parses back to the values.
TEST_F(ReportCli, AnalyzePrintsTerminalEscapesOfTheTableAsText) {
  ScratchDir out;
  const std::string clear = "\x1b[2J", clipboard = "\x1b]52;c;cm0gLXJmIH4K\x07", csi = "\xc2\x9b" "31m",
                    bidi = "\xe2\x80\xae";
  const std::string csv = RewriteTable(ReadAll(csv_), [&](const std::string& column, const std::string& v) {
    if (column == "map") return Quoted(v + clear + clipboard);
    if (column == "algorithm") return Quoted(v + csi + bidi + "," + clear);
    if (column == "source") return Quoted(v + clipboard);
    return v;
  });
  const std::string file = out.Write("escapes.csv", csv);
  auto raw = [&](const std::string& text) {
    return text.find('\x1b') != std::string::npos || text.find('\x07') != std::string::npos ||
           text.find("\xc2\x9b") != std::string::npos || text.find(bidi) != std::string::npos;
  };
  for (const char* format : {"table", "csv", "json"}) {
    auto r = RunCommand(kVigil + " analyze " + file + " --bootstrap 20 --format " + format);
    ASSERT_EQ(r.exit_code, 0) << format << "\n" << r.out;
    EXPECT_FALSE(raw(r.out)) << format;
    if (std::string(format) == "json") {
      const auto j = nlohmann::json::parse(r.out, nullptr, false);
      ASSERT_FALSE(j.is_discarded());
      EXPECT_EQ(j["groups"][0]["map"], "cumberland" + clear + clipboard);
      std::set<std::string> algorithms;
      for (const auto& p : j["points"]) algorithms.insert(p["algorithm"].get<std::string>());
      EXPECT_TRUE(algorithms.count("pso" + csi + bidi + "," + clear)) << r.out.substr(0, 2000);
      EXPECT_NE(r.out.find("\\u001b]52;c;cm0gLXJmIH4K\\u0007"), std::string::npos);
      EXPECT_NE(r.out.find("\\u009b31m\\u202e"), std::string::npos);
    } else {
      if (std::string(format) == "table") {  // the CSV has no map column
        EXPECT_NE(r.out.find("cumberland\\u{1B}[2J\\u{1B}]52;c;cm0gLXJmIH4K\\u{7}"), std::string::npos);
      }
      EXPECT_NE(r.out.find("pso\\u{9B}31m\\u{202E},\\u{1B}[2J"), std::string::npos) << format;
    }
    if (std::string(format) == "csv") {  // the comma in the name is quoted: every row keeps its width
      std::istringstream in(r.out);
      std::string line;
      while (std::getline(in, line)) {
        EXPECT_EQ(SplitCsvRecord(line).size(), 28u) << line;
      }
    }
  }
  // An error quotes the bad value escaped too.
  const std::string bad = out.Write("bad.csv", RewriteTable(ReadAll(csv_), [&](const std::string& column, const std::string& v) {
    return column == "n" ? Quoted(clear + clipboard) : v;
  }));
  auto r = RunCommand(kVigil + " analyze " + bad);
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_FALSE(raw(r.out)) << r.out;
  EXPECT_NE(r.out.find("column 'n': '\\u{1B}[2J\\u{1B}]52;c;cm0gLXJmIH4K\\u{7}' is not"), std::string::npos) << r.out;
  // And so does `vigil report`'s.
  r = RunCommand(kVigil + " report " + bad + " --out " + out.str() + "/rep --bootstrap 0");
  EXPECT_EQ(r.exit_code, 3) << r.out;
  EXPECT_FALSE(raw(r.out)) << r.out;
}

// A table of static trials beside another role policy's gets the adaptive
// study's page and JSON; the demo table, all static, gets neither.
TEST_F(ReportCli, WritesTheAdaptiveStudyBesideStaticAndAnotherPolicy) {
  ScratchDir out;
  auto r = RunCommand(kVigil + " report " + csv_ + " --out " + out.str() + "/static --bootstrap 0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out.path() / "static" / "adaptive.html"));
  const std::string spec = out.Write("roles.json", R"({
    "name": "roles", "base_seed": 1, "repeats": 2,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": [3, 6], "algorithm": ["pso"], "comm_range": [2.5], "pm": [true, false],
             "roles": ["static", "give-up"]},
    "fixed": {"steps": 2000, "give_up_after": 100}})");
  const std::string table = out.str() + "/roles.csv";
  r = RunCommand(kVigil + " sweep run " + spec + " --out " + table + " --quiet" + kPath);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  r = RunCommand(kVigil + " report " + table + " --out " + out.str() + "/rep --bootstrap 100 --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("adaptive-roles study of 1 policies"), std::string::npos) << r.out;
  const std::string html = ReadAll((out.path() / "rep" / "adaptive.html").string());
  EXPECT_NE(html.find("id=\"adaptive-pm-true"), std::string::npos);
  EXPECT_NE(html.find("id=\"adaptive-pm-false"), std::string::npos);
  const auto j = nlohmann::json::parse(ReadAll((out.path() / "rep" / "adaptive.json").string()), nullptr, false);
  ASSERT_FALSE(j.is_discarded());
  EXPECT_EQ(j["trials"], 16);
  EXPECT_EQ(j["policies"], nlohmann::json::array({"give-up"}));
  ASSERT_EQ(j["best"].size(), 2u);  // give-up per PM
  for (const auto& b : j["best"]) {
    const auto& p = j["points"][b["point"].get<int>()];
    EXPECT_EQ(p["roles"], "give-up");
    EXPECT_EQ(p["role_config"], "give_up_after=100");
    EXPECT_TRUE(j["points"][b["knee"].get<int>()]["static_knee"].get<bool>());
    EXPECT_GE(p["dominance_rate"].get<double>(), 0.0);
    EXPECT_LE(p["dominance_rate"].get<double>(), 1.0);
  }
}

}  // namespace
}  // namespace vigil
