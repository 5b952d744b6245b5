#include "report/adaptive_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace vigil {
namespace {

PairSample Sample(std::vector<std::pair<double, double>> pairs) {
  PairSample s;
  for (const auto& [i, t] : pairs) {
    s.idleness.push_back(i);
    s.ttf.push_back(t);
  }
  return s;
}

// A knee of one trial is the same in every resample. A candidate of three
// trials whose medians are always one of its trials dominates it only when
// at least two of its three draws are (0.4, 0.4): 3 (1/3)^2 (2/3) + (1/3)^3
// = 7/27. One of two trials (0.4, 0.4), (0.6, 0.6) dominates only when
// both draws are the first (1/4); one of each gives the knee's own medians
// (0.5, 0.5), which neither dominates nor is dominated, so it is on the
// front in 3/4 of the resamples.
TEST(AdaptiveStudyTest, DominanceRatesOfHandMadeSamplesMatchTheirKnownProbabilities) {
  const std::vector<PairSample> statics = {Sample({{0.3, 0.9}}), Sample({{0.5, 0.5}})};
  const std::vector<PairSample> candidates = {Sample({{0.4, 0.4}, {0.6, 0.6}, {0.7, 0.7}}),
                                              Sample({{0.4, 0.4}, {0.6, 0.6}}), Sample({{0.2, 0.2}}),
                                              Sample({{0.6, 0.95}})};
  const DominanceRates r = BootstrapDominance(statics, 1, candidates, 20000, 7, 2);
  ASSERT_EQ(r.dominance.size(), 4u);
  EXPECT_NEAR(r.dominance[0], 7.0 / 27, 0.01);
  EXPECT_NEAR(r.front[0], 7.0 / 27, 0.01);
  EXPECT_NEAR(r.dominance[1], 0.25, 0.01);
  EXPECT_NEAR(r.front[1], 0.75, 0.01);
  EXPECT_EQ(r.dominance[2], 1.0);
  EXPECT_EQ(r.front[2], 1.0);
  EXPECT_EQ(r.dominance[3], 0.0);  // dominated by both statics
  EXPECT_EQ(r.front[3], 0.0);
}

TEST(AdaptiveStudyTest, DominanceRatesDoNotDependOnThreadsAndNeedABootstrap) {
  const std::vector<PairSample> statics = {Sample({{0.5, 0.4}, {0.45, 0.6}, {0.55, 0.5}})};
  const std::vector<PairSample> candidates = {Sample({{0.4, 0.45}, {0.6, 0.5}, {0.5, 0.3}, {0.52, 0.55}})};
  const DominanceRates one = BootstrapDominance(statics, 0, candidates, 999, 3, 1);
  const DominanceRates three = BootstrapDominance(statics, 0, candidates, 999, 3, 3);
  EXPECT_EQ(one.dominance, three.dominance);
  EXPECT_EQ(one.front, three.front);
  EXPECT_GT(one.dominance[0], 0.0);
  EXPECT_LT(one.dominance[0], 1.0);
  const DominanceRates none = BootstrapDominance(statics, 0, candidates, 0, 3, 1);
  EXPECT_TRUE(std::isnan(none.dominance[0]));
  EXPECT_TRUE(std::isnan(none.front[0]));
}

TrialRow Row(int k, double idleness, double ttf, const std::string& roles = "static",
             const std::string& config = "", const std::string& range = "4", int switches = 0) {
  TrialRow r;
  r.map = "cumberland";
  r.n = 4;
  r.k = k;
  r.algorithm = "pso";
  r.comm_range = range;
  r.pm = true;
  r.source = "open";
  r.idleness = idleness;
  r.ttf = ttf;
  r.found = ttf < 1000;
  r.roles = roles;
  r.role_config = config;
  r.role_switches = switches;
  return r;
}

// Static: All Patrol (10, 1000), 50/50 (20, 100), All Search (40, 50) —
// normalised (0, 1), (0.33, 0.06), (1, 0.01): the knee is 50/50. give-up
// from 50/50 at (15, 60) dominates it; give-up from All Search at (25, 40)
// does not (more idleness).
std::vector<TrialRow> Table() {
  std::vector<TrialRow> rows;
  for (const std::string range : {"2.5", "global"}) {
    for (double d : {0.0, 0.5, 1.0}) {
      rows.push_back(Row(0, 10 + d, 1000, "static", "", range));
      rows.push_back(Row(2, 20 + d, 100 + d, "static", "", range));
      rows.push_back(Row(4, 40 - d, 50 + d, "static", "", range));
      rows.push_back(Row(2, 15 + d, 60 + d, "give-up", "give_up_after=300", range, 2));
      rows.push_back(Row(4, 25 + d, 40 + d, "give-up", "give_up_after=100", range, 4));
    }
  }
  return rows;
}

AdaptiveStudy Study(const std::vector<TrialRow>& rows, int bootstrap = 500) {
  AdaptiveStudyOptions o;
  o.bootstrap = bootstrap;
  o.threads = 2;
  o.source = "t.csv";
  return StudyAdaptive(rows, o);
}

const AdaptivePoint* Find(const AdaptiveStudy& st, const std::string& name) {
  for (const AdaptivePoint& p : st.points) {
    if (AdaptivePointName(p) == name) return &p;
  }
  return nullptr;
}

TEST(AdaptiveStudyTest, SetsEachAdaptivePointAgainstTheStaticKnee) {
  const std::vector<TrialRow> rows = Table();
  EXPECT_TRUE(HasAdaptiveStudy(rows));
  const AdaptiveStudy st = Study(rows);
  ASSERT_EQ(st.policies, std::vector<std::string>{"give-up"});
  ASSERT_EQ(st.points.size(), 5u);
  EXPECT_EQ(AdaptivePointName(st.points[0]), "PSO All Patrol");  // static first
  const AdaptivePoint* knee = Find(st, "PSO 50/50");
  ASSERT_NE(knee, nullptr);
  EXPECT_TRUE(knee->static_knee);
  EXPECT_TRUE(knee->on_static_front);
  const AdaptivePoint* good = Find(st, "give-up give_up_after=300, PSO from 50/50");
  const AdaptivePoint* bad = Find(st, "give-up give_up_after=100, PSO from All Search");
  ASSERT_NE(good, nullptr);
  ASSERT_NE(bad, nullptr);
  EXPECT_TRUE(good->dominates_knee);
  EXPECT_TRUE(good->beyond_front);
  EXPECT_EQ(good->dominance_rate, 1.0);
  EXPECT_EQ(good->trials, 6);
  EXPECT_EQ(good->label, "give-up give_up_after=300, PSO from 50/50");
  EXPECT_DOUBLE_EQ(good->mean_switches, 2.0);
  // Every trial of it lower than every trial of the knee on both: r = -1.
  EXPECT_DOUBLE_EQ(good->idleness_test.rank_biserial, -1.0);
  EXPECT_DOUBLE_EQ(good->ttf_test.rank_biserial, -1.0);
  EXPECT_LT(good->idleness_test.p, 0.01);
  EXPECT_FALSE(bad->dominates_knee);
  EXPECT_EQ(bad->dominance_rate, 0.0);
  EXPECT_TRUE(bad->beyond_front);  // the lowest TTF of all: it extends the front
  EXPECT_EQ(bad->front_rate, 1.0);
  EXPECT_DOUBLE_EQ(bad->idleness_test.rank_biserial, 1.0);

  ASSERT_EQ(st.best.size(), 1u);
  EXPECT_EQ(&st.points[st.best[0].point], good);
  EXPECT_EQ(&st.points[st.best[0].knee], knee);
  EXPECT_EQ(st.best[0].groups, 2);  // (cumberland, 4) at two ranges
  EXPECT_EQ(st.best[0].groups_dominated, 2);
  // One (map, N) slice and two range slices, ranges in numeric order.
  ASSERT_EQ(st.slices.size(), 3u);
  EXPECT_EQ(st.slices[0].map, "cumberland");
  EXPECT_EQ(st.slices[0].trials, 6);
  EXPECT_EQ(st.slices[0].knee_trials, 6);
  EXPECT_EQ(st.slices[1].comm_range, "2.5");
  EXPECT_EQ(st.slices[2].comm_range, "global");
  EXPECT_EQ(st.slices[1].trials, 3);
  // Success by range: PSO's static distributions but All Patrol (50/50,
  // All Search), then give-up's most successful PSO point, per range.
  ASSERT_EQ(st.success.size(), 6u);
  EXPECT_EQ(&st.points[st.success[0].point], knee);
  EXPECT_EQ(AdaptivePointName(st.points[st.success[2].point]), "PSO All Search");
  EXPECT_EQ(&st.points[st.success[4].point], good);
  EXPECT_EQ(st.success[0].comm_range, "2.5");
  EXPECT_EQ(st.success[0].trials, 3);
  EXPECT_EQ(st.success[0].found, 3);
}

TEST(AdaptiveStudyTest, NormalisesOverEveryTrialOfTheTable) {
  // An adaptive trial with a new idleness maximum moves every static
  // point's normalised idleness.
  std::vector<TrialRow> rows = Table();
  const double before = Find(Study(rows, 0), "PSO 50/50")->median_idleness;
  rows.push_back(Row(4, 100, 40, "give-up", "give_up_after=100"));
  const double after = Find(Study(rows, 0), "PSO 50/50")->median_idleness;
  EXPECT_NEAR(before, (20.5 - 10) / (40 - 10), 1e-12);
  EXPECT_NEAR(after, (20.5 - 10) / (100 - 10), 1e-12);
}

TEST(AdaptiveStudyTest, WithoutABootstrapTheBestPointIsTheObservedDominator) {
  const AdaptiveStudy st = Study(Table(), 0);
  ASSERT_EQ(st.best.size(), 1u);
  const AdaptivePoint& best = st.points[st.best[0].point];
  EXPECT_EQ(best.role_config, "give_up_after=300");
  EXPECT_TRUE(std::isnan(best.dominance_rate));
  const nlohmann::json j = nlohmann::json::parse(AdaptiveStudyJson(st));
  EXPECT_TRUE(j["points"][3]["dominance_rate"].is_null());
}

TEST(AdaptiveStudyTest, NeedsStaticTrialsAndAnotherPolicy) {
  std::vector<TrialRow> rows;
  for (double d : {0.0, 1.0}) rows.push_back(Row(2, 20 + d, 100));
  EXPECT_FALSE(HasAdaptiveStudy(rows));
  std::vector<TrialRow> adaptive_only;
  for (double d : {0.0, 1.0}) adaptive_only.push_back(Row(2, 20 + d, 100, "recruit", "recruit_rssi=-50;recruit_cap=4"));
  EXPECT_FALSE(HasAdaptiveStudy(adaptive_only));
  rows.insert(rows.end(), adaptive_only.begin(), adaptive_only.end());
  EXPECT_TRUE(HasAdaptiveStudy(rows));
  const AdaptiveStudy st = Study(rows, 0);
  EXPECT_EQ(AdaptivePointName(st.points[1]), "recruit recruit_rssi=-50 recruit_cap=4, PSO from 50/50");
  // The page's label keeps only the parameters that differ between the
  // policy's configurations: here none.
  EXPECT_EQ(st.points[1].label, "recruit, PSO from 50/50");
}

TEST(AdaptiveStudyTest, PageAndJsonHoldThePlotsAndTheTable) {
  std::vector<TrialRow> rows = Table();
  for (TrialRow r : Table()) {
    r.pm = false;
    rows.push_back(r);
  }
  rows.push_back(Row(2, 21, 100, "<script>", "x=1"));
  const AdaptiveStudy st = Study(rows, 200);
  const std::string page = BuildAdaptiveStudyPage(st);
  EXPECT_NE(page.find("id=\"adaptive-pm-true"), std::string::npos);
  EXPECT_NE(page.find("id=\"adaptive-pm-false"), std::string::npos);
  EXPECT_NE(page.find("id=\"adaptive-pm-true-zoom"), std::string::npos);
  EXPECT_NE(page.find("give-up give_up_after=300, PSO from 50/50"), std::string::npos);
  EXPECT_EQ(page.find("<script>"), std::string::npos);  // a policy name from the table stays text
  EXPECT_NE(page.find("&lt;script&gt;"), std::string::npos);
  EXPECT_EQ(page, BuildAdaptiveStudyPage(Study(rows, 200)));  // the same bytes every time
  const nlohmann::json j = nlohmann::json::parse(AdaptiveStudyJson(st));
  EXPECT_EQ(j["trials"], static_cast<int>(rows.size()));
  ASSERT_EQ(j["best"].size(), 3u);  // give-up per PM, <script> with PM true only
  EXPECT_EQ(j["best"][0]["roles"], "give-up");
  const int best = j["best"][0]["point"];
  EXPECT_EQ(j["points"][best]["role_config"], "give_up_after=300");
  EXPECT_EQ(j["points"][best]["dominance_rate"], 1.0);
  EXPECT_DOUBLE_EQ(j["points"][best]["idleness_test"]["rank_biserial"].get<double>(), -1.0);
}

}  // namespace
}  // namespace vigil
