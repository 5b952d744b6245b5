#include "core/trial_table.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "core/trial_params.h"

namespace vigil {
namespace {

// True when `s` contains `part`; the failure shows the whole message.
::testing::AssertionResult Contains(const std::string& s, const std::string& part) {
  if (s.find(part) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "\"" << s << "\" does not contain \"" << part << "\"";
}

const char* const kAnalysis[] = {"map",    "n",    "k",        "algorithm", "comm_range", "pm",
                                 "source", "repeat", "seed",   "idleness",  "ttf",        "found"};

// Splits one CSV line (no trailing newline) the RFC 4180 way, so that a
// quoted field with commas counts as one.
std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

std::string Chomp(std::string s) {
  EXPECT_FALSE(s.empty());
  EXPECT_EQ(s.back(), '\n');
  if (!s.empty() && s.back() == '\n') s.pop_back();
  return s;
}

TrialParams Params() {
  TrialParams p;
  p.map = "office";
  p.source = "corner";
  p.n = 12;
  p.k = 5;
  p.algorithm = "hcpso";
  p.comm_range = TrialParams::kGlobal;
  p.pm = false;
  p.seed = 18446744073709551615ull;  // the largest seed
  return p;
}

TrialResult Result1() {
  TrialResult r;
  r.idleness = 107.25;
  r.max_idleness = 250.5;
  r.node_idleness = {1.5, 2.25, 3};
  r.onset = 450;
  r.found = true;
  r.found_step = 763;
  r.ttf = 313;
  r.found_by = "searcher";
  r.search_steps = 4000;
  r.robot_role_switches.assign(12, 0);
  r.robot_search_steps = {800, 800, 800, 800, 800, 0, 0, 0, 0, 0, 0, 0};
  return r;
}

// An outcome of roles = give-up: robots 0 and 6 changed roles.
TrialParams GiveUpParams() {
  TrialParams p = Params();
  p.roles = "give-up";
  p.give_up_after = 20;
  return p;
}
TrialResult GiveUpResult() {
  TrialResult r = Result1();
  r.role_switches = 5;
  r.robot_role_switches = {3, 0, 0, 0, 0, 0, 2, 0, 0, 0, 0, 0};
  r.robot_search_steps = {700, 800, 800, 800, 800, 0, 100, 0, 0, 0, 0, 0};
  return r;
}

// A minimal CSV with the twelve analysis columns.
const std::string kHeader = "map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found\n";

Result<std::vector<TrialRow>> Parse(const std::string& text) { return ParseTrialCsv(text, "t.csv"); }

std::string Error(const std::string& text) {
  Result<std::vector<TrialRow>> r = Parse(text);
  EXPECT_FALSE(r.ok()) << text;
  return r.ok() ? "" : r.status().message();
}

// --- writing ---------------------------------------------------------------

// A map content hash (any 64 hex digits do here).
const std::string kSha = "9f86d081884c7d659a2feaa0c55ad015a3bf4f1b2b0b822cd15d6c15b0f00a08";

TEST(TrialCsvTest, HeaderStartsWithTheAnalysisColumns) {
  const std::string header = TrialCsvHeader();
  EXPECT_EQ(header.rfind("map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found,", 0), 0u)
      << header;
  ASSERT_EQ(header.back(), '\n');
  EXPECT_EQ(std::count(header.begin(), header.end(), '\n'), 1);
}

TEST(TrialCsvTest, HeaderHasEveryParameterAndOutcomeOnce) {
  const std::vector<std::string> cols = SplitCsv(Chomp(TrialCsvHeader()));
  const std::set<std::string> unique(cols.begin(), cols.end());
  EXPECT_EQ(unique.size(), cols.size()) << "a column appears twice";
  const std::set<std::string> analysis(std::begin(kAnalysis), std::end(kAnalysis));
  // Every trial parameter is a column (those among the analysis columns
  // exactly once, at the front).
  // The late parameters (model choices made after the layout) are not columns: at
  // their defaults they leave the table as it was (docs/SWEEPS.md).
  std::size_t params_elsewhere = 0;
  for (const ParamInfo& info : TrialParamInfo()) {
    if (IsLateTrialParam(info.name)) {
      // ... but for the role policy's, columns at the end (checked below).
      const std::string name = info.name;
      const bool role_param = name == "roles" || name == "give_up_after" || name.rfind("recruit_", 0) == 0 ||
                              name.rfind("threshold_", 0) == 0 || name.rfind("stimulus_", 0) == 0 ||
                              name == "role_period";
      if (!role_param) {
        EXPECT_FALSE(unique.count(info.name)) << info.name;
      }
      continue;
    }
    EXPECT_TRUE(unique.count(info.name)) << info.name;
    if (!analysis.count(info.name)) ++params_elsewhere;
  }
  // The outcomes of TrialResult beyond idleness, ttf and found.
  const std::vector<std::string> outcomes = {"onset", "found_step", "found_by", "max_idleness", "search_steps"};
  for (const std::string& o : outcomes) EXPECT_TRUE(unique.count(o)) << o;
  // node_idleness, then the map's hash, then patrolling_sim's metrics: the
  // columns added later come last, so readers that take columns by
  // position up to node_idleness or map_sha256 still work.
  // Then the role policy, its parameters (late parameters, but columns
  // here at the end) and its outcomes.
  const std::vector<std::string> tail = {"node_idleness", "map_sha256", "visit_idleness", "visit_idleness_worst",
                                         "visit_idleness_sd", "visit_idleness_max", "interference",
                                         "roles", "give_up_after", "recruit_rssi", "recruit_cap",
                                         "threshold_signal", "threshold_idleness", "stimulus_rssi_from",
                                         "stimulus_idleness_from", "threshold_learning", "role_period",
                                         "role_switches", "robot_role_switches", "robot_search_steps"};
  ASSERT_GE(cols.size(), tail.size());
  EXPECT_EQ(std::vector<std::string>(cols.end() - tail.size(), cols.end()), tail);
  // Every late parameter of the role policies is among them.
  for (const ParamInfo& info : TrialParamInfo()) {
    const std::string name = info.name;
    const bool role_param = name == "roles" || name == "give_up_after" || name.rfind("recruit_", 0) == 0 ||
                            name.rfind("threshold_", 0) == 0 || name.rfind("stimulus_", 0) == 0 ||
                            name == "role_period";
    if (role_param) {
      EXPECT_TRUE(std::find(tail.begin(), tail.end(), name) != tail.end()) << name;
    }
  }
  // Nothing else but the trial index.
  EXPECT_TRUE(unique.count("index"));
  EXPECT_EQ(cols.size(), 12 + params_elsewhere + outcomes.size() + 1 /*index*/ + tail.size());
}

TEST(TrialCsvTest, LineHasTheHeaderFieldsAndItsValues) {
  const TrialParams p = Params();
  const TrialResult r = Result1();
  const std::vector<std::string> cols = SplitCsv(Chomp(TrialCsvHeader()));
  const std::vector<std::string> fields = SplitCsv(Chomp(TrialCsvLine(42, p, 3, r, kSha)));
  ASSERT_EQ(fields.size(), cols.size());
  auto at = [&](const std::string& c) {
    const auto it = std::find(cols.begin(), cols.end(), c);
    EXPECT_NE(it, cols.end()) << c;
    return it == cols.end() ? std::string("?") : fields[it - cols.begin()];
  };
  EXPECT_EQ(at("map"), "office");
  EXPECT_EQ(at("n"), "12");
  EXPECT_EQ(at("k"), "5");
  EXPECT_EQ(at("algorithm"), "hcpso");
  EXPECT_EQ(at("comm_range"), "global");
  EXPECT_EQ(at("pm"), "false");
  EXPECT_EQ(at("source"), "corner");
  EXPECT_EQ(at("repeat"), "3");
  EXPECT_EQ(at("seed"), "18446744073709551615");
  EXPECT_EQ(at("idleness"), "107.25");
  EXPECT_EQ(at("ttf"), "313");
  EXPECT_EQ(at("found"), "true");
  EXPECT_EQ(at("index"), "42");
  EXPECT_EQ(at("onset"), "450");
  EXPECT_EQ(at("found_step"), "763");
  EXPECT_EQ(at("found_by"), "searcher");
  EXPECT_EQ(at("max_idleness"), "250.5");
  EXPECT_EQ(at("search_steps"), "4000");
  EXPECT_EQ(at("steps"), "2000");
  EXPECT_EQ(at("g2"), "100");
  EXPECT_EQ(at("node_idleness"), "1.5;2.25;3");
  EXPECT_EQ(at("map_sha256"), kSha);
  EXPECT_EQ(at("roles"), "static");
  EXPECT_EQ(at("give_up_after"), "300");
  EXPECT_EQ(at("role_period"), "10");
  EXPECT_EQ(at("role_switches"), "0");
  EXPECT_EQ(at("robot_role_switches"), "0;0;0;0;0;0;0;0;0;0;0;0");
  EXPECT_EQ(at("robot_search_steps"), "800;800;800;800;800;0;0;0;0;0;0;0");

  // Under give-up: the policy, its parameters and each robot's switches.
  const std::vector<std::string> g = SplitCsv(Chomp(TrialCsvLine(42, GiveUpParams(), 3, GiveUpResult(), kSha)));
  ASSERT_EQ(g.size(), cols.size());
  auto at_g = [&](const std::string& c) { return g[std::find(cols.begin(), cols.end(), c) - cols.begin()]; };
  EXPECT_EQ(at_g("roles"), "give-up");
  EXPECT_EQ(at_g("give_up_after"), "20");
  EXPECT_EQ(at_g("recruit_rssi"), "-50");
  EXPECT_EQ(at_g("role_switches"), "5");
  EXPECT_EQ(at_g("robot_role_switches"), "3;0;0;0;0;0;2;0;0;0;0;0");
  EXPECT_EQ(at_g("robot_search_steps"), "700;800;800;800;800;0;100;0;0;0;0;0");
  // Every field before the role columns is as under static.
  const std::size_t roles_at = std::find(cols.begin(), cols.end(), "roles") - cols.begin();
  for (std::size_t i = 0; i < roles_at; ++i) EXPECT_EQ(g[i], fields[i]) << cols[i];

  // Not found: the found step is empty, the field count unchanged.
  TrialResult miss = r;
  miss.found = false;
  miss.found_step = -1;
  miss.found_by = "";
  const std::vector<std::string> f2 = SplitCsv(Chomp(TrialCsvLine(0, p, 0, miss, kSha)));
  EXPECT_EQ(f2.size(), cols.size());
}

TEST(TrialCsvTest, LineRoundTripsThroughTheReader) {
  const TrialParams p = Params();
  const TrialResult r = Result1();
  TrialParams q = p;
  q.comm_range = 2.5;
  q.pm = true;
  q.k = 0;
  TrialResult miss = r;
  miss.found = false;
  miss.found_step = -1;
  miss.found_by = "";
  miss.ttf = 1550;
  const std::string csv = TrialCsvHeader() + TrialCsvLine(0, p, 3, r, kSha) + TrialCsvLine(1, q, 0, miss, "");
  Result<std::vector<TrialRow>> rows = Parse(csv);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 2u);
  const TrialRow want[2] = {MakeTrialRow(p, 3, r), MakeTrialRow(q, 0, miss)};
  for (int i = 0; i < 2; ++i) {
    SCOPED_TRACE(i);
    const TrialRow& got = rows.value()[i];
    EXPECT_EQ(got.map, want[i].map);
    EXPECT_EQ(got.n, want[i].n);
    EXPECT_EQ(got.k, want[i].k);
    EXPECT_EQ(got.algorithm, want[i].algorithm);
    EXPECT_EQ(got.comm_range, want[i].comm_range);
    EXPECT_EQ(got.pm, want[i].pm);
    EXPECT_EQ(got.source, want[i].source);
    EXPECT_EQ(got.repeat, want[i].repeat);
    EXPECT_EQ(got.seed, want[i].seed);
    EXPECT_EQ(got.idleness, want[i].idleness);
    EXPECT_EQ(got.ttf, want[i].ttf);
    EXPECT_EQ(got.found, want[i].found);
  }
  EXPECT_EQ(rows.value()[0].comm_range, "global");
  EXPECT_FALSE(rows.value()[0].pm);
  EXPECT_TRUE(rows.value()[0].found);
  EXPECT_EQ(rows.value()[1].comm_range, "2.5");
  EXPECT_TRUE(rows.value()[1].pm);
  EXPECT_FALSE(rows.value()[1].found);
  EXPECT_EQ(rows.value()[1].ttf, 1550);
  EXPECT_EQ(rows.value()[0].map_sha256, kSha);
  EXPECT_EQ(rows.value()[1].map_sha256, "");
  EXPECT_EQ(rows.value()[0].roles, "static");
  EXPECT_EQ(rows.value()[0].role_config, "");
  EXPECT_EQ(rows.value()[0].role_switches, 0);
}

TEST(TrialCsvTest, RolesRoundTripThroughTheReader) {
  TrialParams p = GiveUpParams();
  TrialParams q = Params();
  q.roles = "recruit";
  q.recruit_rssi = -61.5;
  q.recruit_cap = 2;
  const std::string csv = TrialCsvHeader() + TrialCsvLine(0, p, 0, GiveUpResult(), kSha) +
                          TrialCsvLine(1, q, 0, GiveUpResult(), kSha);
  Result<std::vector<TrialRow>> rows = Parse(csv);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 2u);
  const TrialRow want[2] = {MakeTrialRow(p, 0, GiveUpResult()), MakeTrialRow(q, 0, GiveUpResult())};
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(rows.value()[i].roles, want[i].roles) << i;
    EXPECT_EQ(rows.value()[i].role_config, want[i].role_config) << i;
    EXPECT_EQ(rows.value()[i].role_switches, 5) << i;
  }
  EXPECT_EQ(rows.value()[0].role_config, "give_up_after=20");
  EXPECT_EQ(rows.value()[1].role_config, "recruit_rssi=-61.5;recruit_cap=2");
}

// A table written before the role columns, or with them left empty, reads
// as static with no switch.
TEST(TrialCsvTest, MissingOrEmptyRoleColumnsReadAsStatic) {
  Result<std::vector<TrialRow>> old = Parse(kHeader + "office,12,5,hcpso,global,false,corner,3,7,107.25,313,true\n");
  ASSERT_TRUE(old.ok()) << old.status().message();
  EXPECT_EQ(old->at(0).roles, "static");
  EXPECT_EQ(old->at(0).role_config, "");
  EXPECT_EQ(old->at(0).role_switches, 0);
  const std::string with_roles = "map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found,"
                                 "roles,give_up_after,role_switches\n";
  Result<std::vector<TrialRow>> empty = Parse(with_roles + "office,12,5,hcpso,global,false,corner,3,7,1,3,true,,,\n");
  ASSERT_TRUE(empty.ok()) << empty.status().message();
  EXPECT_EQ(empty->at(0).roles, "static");
  EXPECT_EQ(empty->at(0).role_switches, 0);
  // give-up without its parameter: its default.
  Result<std::vector<TrialRow>> bare = Parse(with_roles + "office,12,5,hcpso,global,false,corner,3,7,1,3,true,give-up,,4\n");
  ASSERT_TRUE(bare.ok()) << bare.status().message();
  EXPECT_EQ(bare->at(0).roles, "give-up");
  EXPECT_EQ(bare->at(0).role_config, "give_up_after=300");
  EXPECT_EQ(bare->at(0).role_switches, 4);
  // Bad values name their column.
  EXPECT_TRUE(Contains(Error(with_roles + "office,12,5,hcpso,global,false,corner,3,7,1,3,true,sometimes,,0\n"),
                       "t.csv:2: column 'roles': 'sometimes' is not a role policy (static, give-up"));
  EXPECT_TRUE(Contains(Error(with_roles + "office,12,5,hcpso,global,false,corner,3,7,1,3,true,give-up,soon,0\n"),
                       "t.csv:2: column 'give_up_after': "));
  EXPECT_TRUE(Contains(Error(with_roles + "office,12,5,hcpso,global,false,corner,3,7,1,3,true,give-up,20,-1\n"),
                       "t.csv:2: column 'role_switches': '-1' is not a whole number >= 0"));
}

TEST(TrialCsvTest, SourceGivenAsCoordinatesSurvivesTheCsv) {
  // A source may be "X,Y" in metres (TrialParams::source); its comma must not
  // split the field.
  TrialParams p = Params();
  p.source = "1.5,2";
  const std::string line = TrialCsvLine(0, p, 0, Result1(), kSha);
  EXPECT_EQ(SplitCsv(Chomp(line)).size(), SplitCsv(Chomp(TrialCsvHeader())).size()) << line;
  Result<std::vector<TrialRow>> rows = Parse(TrialCsvHeader() + line);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ(rows.value()[0].source, "1.5,2");
}

// --- reading ---------------------------------------------------------------

TEST(TrialCsvTest, ReadsColumnsInAnyOrderWithExtraColumns) {
  const std::string csv =
      "found,extra,ttf,idleness,seed,repeat,source,pm,comm_range,algorithm,k,n,map,notes\n"
      "false,x,12,3.5,99,2,open,true,8,ecoli,6,12,cumberland,hello\n";
  Result<std::vector<TrialRow>> rows = Parse(csv);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 1u);
  const TrialRow& r = rows.value()[0];
  EXPECT_EQ(r.map, "cumberland");
  EXPECT_EQ(r.n, 12);
  EXPECT_EQ(r.k, 6);
  EXPECT_EQ(r.algorithm, "ecoli");
  EXPECT_EQ(r.comm_range, "8");
  EXPECT_TRUE(r.pm);
  EXPECT_EQ(r.source, "open");
  EXPECT_EQ(r.repeat, 2);
  EXPECT_EQ(r.seed, 99u);
  EXPECT_EQ(r.idleness, 3.5);
  EXPECT_EQ(r.ttf, 12);
  EXPECT_FALSE(r.found);
}

TEST(TrialCsvTest, ReadsPandasStyleValues) {
  // pandas writes booleans as True/False, integer columns holding NaN
  // elsewhere as floats ("107.0"), and quotes fields that contain commas.
  const std::string csv = kHeader +
                          "cumberland,6.0,2.0,pso,4.0,True,\"3.5,1\",1.0,7,12.5,107.0,False\n"
                          "cumberland,6,2,pso,4,False,\"say \"\"hi\"\"\",0,8,13,108,True\n";
  Result<std::vector<TrialRow>> rows = Parse(csv);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 2u);
  const TrialRow& a = rows.value()[0];
  EXPECT_EQ(a.n, 6);
  EXPECT_EQ(a.k, 2);
  EXPECT_TRUE(a.pm);
  EXPECT_EQ(a.source, "3.5,1");
  EXPECT_EQ(a.repeat, 1);
  EXPECT_EQ(a.ttf, 107);
  EXPECT_FALSE(a.found);
  const TrialRow& b = rows.value()[1];
  EXPECT_FALSE(b.pm);
  EXPECT_EQ(b.source, "say \"hi\"");
  EXPECT_TRUE(b.found);
  // "4.0" and "4" are the same range, one spelling for grouping.
  EXPECT_EQ(a.comm_range, b.comm_range);
  EXPECT_EQ(a.comm_range, "4");
}

TEST(TrialCsvTest, SkipsBlankLinesAndReadsCrLf) {
  const std::string csv = "map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found\r\n"
                          "\r\n"
                          "m,6,0,pso,1.5,true,s,0,1,1,1,true\r\n"
                          "\n"
                          "m,6,6,pso,global,false,s,0,2,2,2,false\r\n"
                          "\n";
  Result<std::vector<TrialRow>> rows = Parse(csv);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ(rows.value()[0].comm_range, "1.5");
  EXPECT_EQ(rows.value()[0].found, true);
  EXPECT_EQ(rows.value()[1].k, 6);
  EXPECT_EQ(rows.value()[1].comm_range, "global");
}

TEST(TrialCsvTest, HeaderOnlyIsAnEmptyTable) {
  Result<std::vector<TrialRow>> rows = Parse(kHeader);
  ASSERT_TRUE(rows.ok()) << rows.status().message();
  EXPECT_TRUE(rows->empty());
}

// --- errors ------------------------------------------------------------------

TEST(TrialCsvTest, BadValueNamesLineAndColumn) {
  const std::string csv = kHeader +
                          "m,6,0,pso,4,true,s,0,1,1,1,true\n"
                          "m,6,0,pso,4,true,s,0,1,1,soon,true\n";
  const std::string e = Error(csv);
  EXPECT_TRUE(Contains(e, "t.csv:3:"));
  EXPECT_TRUE(Contains(e, "column 'ttf'"));
  EXPECT_TRUE(Contains(e, "soon"));
  // A blank line still counts as a line.
  const std::string e2 = Error(kHeader + "\nm,6,0,pso,4,true,s,0,1,1,-3,true\n");
  EXPECT_TRUE(Contains(e2, "t.csv:3:"));
  EXPECT_TRUE(Contains(e2, "column 'ttf'"));
  EXPECT_TRUE(Contains(Error(kHeader + "m,6,0,pso,4,true,s,0,1,1,1.5,true\n"), "column 'ttf'"));
}

TEST(TrialCsvTest, OtherBadValues) {
  struct Case {
    const char* line;
    const char* column;
  } cases[] = {
      {"m,6,7,pso,4,true,s,0,1,1,1,true", "k"},  // k > n
      {"m,6,-1,pso,4,true,s,0,1,1,1,true", "k"},
      {"m,0,0,pso,4,true,s,0,1,1,1,true", "n"},
      {"m,six,0,pso,4,true,s,0,1,1,1,true", "n"},
      {",6,0,pso,4,true,s,0,1,1,1,true", "map"},
      {"m,6,0,,4,true,s,0,1,1,1,true", "algorithm"},
      {"m,6,0,pso,0,true,s,0,1,1,1,true", "comm_range"},
      {"m,6,0,pso,-4,true,s,0,1,1,1,true", "comm_range"},
      {"m,6,0,pso,far,true,s,0,1,1,1,true", "comm_range"},
      {"m,6,0,pso,4,yes,s,0,1,1,1,true", "pm"},
      {"m,6,0,pso,4,true,s,-1,1,1,1,true", "repeat"},
      {"m,6,0,pso,4,true,s,0,-1,1,1,true", "seed"},
      {"m,6,0,pso,4,true,s,0,1,-2,1,true", "idleness"},
      {"m,6,0,pso,4,true,s,0,1,nan,1,true", "idleness"},
      {"m,6,0,pso,4,true,s,0,1,1,1,maybe", "found"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.line);
    const std::string e = Error(kHeader + c.line + "\n");
    EXPECT_TRUE(Contains(e, "t.csv:2:"));
    EXPECT_TRUE(Contains(e, std::string("column '") + c.column + "'"));
  }
}

TEST(TrialCsvTest, MissingColumnsAreListed) {
  const std::string e = Error("map,n,k,algorithm,comm_range,pm,source,repeat,seed,found\nm,6,0,pso,4,true,s,0,1,true\n");
  EXPECT_TRUE(Contains(e, "t.csv:1:"));
  EXPECT_TRUE(Contains(e, "idleness"));
  EXPECT_TRUE(Contains(e, "ttf"));
  EXPECT_FALSE(Contains(e, "algorithm"));  // present columns are not listed
}

TEST(TrialCsvTest, WrongFieldCount) {
  const std::string e = Error(kHeader + "m,6,0,pso,4,true,s,0,1,1,1,true\nm,6,0,pso,4,true\n");
  EXPECT_TRUE(Contains(e, "t.csv:3:"));
  EXPECT_TRUE(Contains(e, "6 fields"));
  EXPECT_TRUE(Contains(e, "12"));
  EXPECT_TRUE(Contains(Error(kHeader + "m,6,0,pso,4,true,s,0,1,1,1,true,extra\n"), "t.csv:2:"));
}

TEST(TrialCsvTest, DuplicateHeaderColumn) {
  const std::string e = Error("map,n,k,algorithm,comm_range,pm,source,repeat,seed,idleness,ttf,found,k\n");
  EXPECT_TRUE(Contains(e, "t.csv:1:"));
  EXPECT_TRUE(Contains(e, "'k'"));
}

TEST(TrialCsvTest, EmptyFile) {
  EXPECT_TRUE(Contains(Error(""), "t.csv"));
  EXPECT_TRUE(Contains(Error(""), "empty"));
  EXPECT_TRUE(Contains(Error("\n"), "empty"));
}

TEST(TrialCsvTest, UnterminatedQuote) {
  const std::string e = Error(kHeader + "m,6,0,pso,4,true,\"open,0,1,1,1,true\n");
  EXPECT_TRUE(Contains(e, "t.csv:2:"));
  EXPECT_TRUE(Contains(e, "unterminated"));
}

// An outcome must be one the trial's parameters allow: no idleness above
// the trial's steps, the onset in its window, at most n × steps robot-steps
// of search, and, when the caller knows the map, one idleness per node.
TEST(FindOutcomeFaultTest, OutcomesBeyondWhatTheParametersAllowNameTheirField) {
  const TrialParams p = Params();  // 2,000 steps, onset 400..600, n = 12
  EXPECT_FALSE(FindOutcomeFault(Result1(), p, 3).has_value());
  EXPECT_FALSE(FindOutcomeFault(Result1(), p).has_value());  // the node count unknown
  struct Case {
    const char* field;
    std::function<void(TrialResult&)> spoil;
    int nodes;
  };
  const std::vector<Case> cases = {
      {"idleness", [](TrialResult& r) { r.idleness = r.max_idleness = 1e308; }, 3},
      {"max_idleness", [](TrialResult& r) { r.max_idleness = 2000.5; }, 3},
      {"onset", [](TrialResult& r) { r.onset = 399; r.ttf = r.found_step - 399; }, 3},
      {"onset", [](TrialResult& r) { r.onset = 601; r.ttf = r.found_step - 601; }, 3},
      {"search_steps", [](TrialResult& r) { r.search_steps = 2147483647; }, 3},
      {"node_idleness", [](TrialResult&) {}, 4},
      {"node_idleness", [](TrialResult& r) { r.node_idleness.assign(kMaxTrialNodes + 1, 1); }, -1},
      {"node_idleness", [](TrialResult& r) { r.node_idleness[1] = 2001; }, 3},
      // Roles: static never switches; each robot has its own count and
      // search time, adding up to the trial's.
      {"role_switches", [](TrialResult& r) { r.role_switches = 1; r.robot_role_switches[0] = 1; }, 3},
      {"role_switches", [](TrialResult& r) { r.role_switches = -1; }, 3},
      {"robot_role_switches", [](TrialResult& r) { r.robot_role_switches[3] = 1; }, 3},
      {"robot_role_switches", [](TrialResult& r) { r.robot_role_switches.pop_back(); }, 3},
      {"robot_role_switches", [](TrialResult& r) { r.robot_role_switches.clear(); }, 3},
      {"robot_search_steps", [](TrialResult& r) { r.robot_search_steps[0] = 801; }, 3},
      {"robot_search_steps", [](TrialResult& r) { r.robot_search_steps.push_back(0); }, 3},
      {"robot_search_steps", [](TrialResult& r) { r.search_steps = 4200; }, 3},  // the robots' sum to 4000
      {"robot_search_steps", [](TrialResult& r) {
         r.search_steps = 6000;
         r.robot_search_steps[0] = 2800;  // beyond the trial's 2,000 steps
       }, 3},
  };
  for (const Case& c : cases) {
    TrialResult r = Result1();
    c.spoil(r);
    const std::optional<OutcomeFault> f = FindOutcomeFault(r, p, c.nodes);
    ASSERT_TRUE(f.has_value()) << c.field;
    EXPECT_EQ(f->field, c.field);
  }
}

TEST(FindOutcomeFaultTest, RoleSwitchesOfAnAdaptivePolicyAreBoundedAndAddUp) {
  const TrialParams p = GiveUpParams();
  EXPECT_FALSE(FindOutcomeFault(GiveUpResult(), p, 3).has_value());
  // The same outcome is not one static can have.
  const std::optional<OutcomeFault> as_static = FindOutcomeFault(GiveUpResult(), Params(), 3);
  ASSERT_TRUE(as_static.has_value());
  EXPECT_EQ(as_static->field, "role_switches");
  TrialResult r = GiveUpResult();
  r.role_switches = 6;  // the robots' say 5
  std::optional<OutcomeFault> f = FindOutcomeFault(r, p, 3);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->field, "robot_role_switches");
  EXPECT_TRUE(Contains(f->why, "sums to 5, not role_switches = 6"));
  r = GiveUpResult();
  r.role_switches = 12 * 2000 + 1;  // more than once a robot-step
  f = FindOutcomeFault(r, p, 3);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->field, "role_switches");
  r = GiveUpResult();
  r.robot_role_switches[0] = 2001;
  r.robot_role_switches[6] = -1996;  // sums to 5, one robot beyond the steps
  f = FindOutcomeFault(r, p, 3);
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->field, "robot_role_switches");
}

}  // namespace
}  // namespace vigil

namespace vigil {
namespace {

// TrialCsvReal writes with std::to_chars; the tables it writes must stay
// byte for byte what printf's "%.10g" wrote before (and what every stored
// table holds).
TEST(TrialCsvRealTest, WritesExactlyWhatPrintfWrites) {
  auto printf10 = [](double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return std::string(buf);
  };
  std::vector<double> values = {0.0, -0.0, 1.0, -1.0, 0.1, 1.5, 2.25, 1e-300, 4.9e-324, 1e300, 123456789012.0,
                                1234567890.0, 0.000123456789012, 99999.999995, 1e10, 1e-5, 0.0001,
                                std::numeric_limits<double>::max(), std::numeric_limits<double>::infinity(),
                                -std::numeric_limits<double>::infinity()};
  std::uint64_t x = 0x9E3779B97F4A7C15ull;  // splitmix64: a fixed, portable sequence of bit patterns
  for (int i = 0; i < 20000; ++i) {
    x += 0x9E3779B97F4A7C15ull;
    std::uint64_t z = x;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    double d = 0;
    std::memcpy(&d, &z, sizeof d);
    if (std::isfinite(d)) values.push_back(d);
    values.push_back(static_cast<double>(z % 100000000) / 1e4);  // idleness-like values
  }
  for (double v : values) ASSERT_EQ(TrialCsvReal(v), printf10(v)) << "bits of a value that differs";
}

}  // namespace
}  // namespace vigil
