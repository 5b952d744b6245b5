#include "core/analysis.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <iterator>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "core/analysis_test_tables.h"
#include "core/stats.h"

namespace vigil {
namespace {

using D = Distribution;

// --- distributions (paper Table 2) -----------------------------------------

TEST(DistributionTest, PaperTable2) {
  struct Case {
    int n;
    std::vector<int> all_patrol, patrol_skew, half, search_skew, all_search;
  };
  const Case cases[] = {
      {6, {0}, {1, 2}, {3}, {4, 5}, {6}},
      {12, {0}, {1, 2, 3, 4, 5}, {6}, {7, 8, 9, 10, 11}, {12}},
      {20, {0}, {1, 2, 3, 4, 5, 6, 7, 8, 9}, {10}, {11, 12, 13, 14, 15, 16, 17, 18, 19}, {20}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.n);
    int covered = 0;
    auto check = [&](const std::vector<int>& ks, D want) {
      for (int k : ks) {
        EXPECT_EQ(DistributionOf(k, c.n), want) << "k = " << k;
        ++covered;
      }
    };
    check(c.all_patrol, D::kAllPatrol);
    check(c.patrol_skew, D::kPatrolSkew);
    check(c.half, D::kHalf);
    check(c.search_skew, D::kSearchSkew);
    check(c.all_search, D::kAllSearch);
    EXPECT_EQ(covered, c.n + 1);
  }
}

TEST(DistributionTest, OddNHasNoHalf) {
  // N = 7: N/2 = 3.5, so k = 3 is below it and k = 4 above.
  EXPECT_EQ(DistributionOf(0, 7), D::kAllPatrol);
  EXPECT_EQ(DistributionOf(1, 7), D::kPatrolSkew);
  EXPECT_EQ(DistributionOf(3, 7), D::kPatrolSkew);
  EXPECT_EQ(DistributionOf(4, 7), D::kSearchSkew);
  EXPECT_EQ(DistributionOf(6, 7), D::kSearchSkew);
  EXPECT_EQ(DistributionOf(7, 7), D::kAllSearch);
  for (int n : {1, 3, 5, 7, 9, 11}) {
    for (int k = 0; k <= n; ++k) EXPECT_NE(DistributionOf(k, n), D::kHalf) << k << " of " << n;
  }
  // N = 1: only the two homogeneous teams; N = 2: k = 1 is 50/50.
  EXPECT_EQ(DistributionOf(0, 1), D::kAllPatrol);
  EXPECT_EQ(DistributionOf(1, 1), D::kAllSearch);
  EXPECT_EQ(DistributionOf(1, 2), D::kHalf);
}

TEST(DistributionTest, Names) {
  EXPECT_STREQ(DistributionName(D::kAllPatrol), "All Patrol");
  EXPECT_STREQ(DistributionName(D::kPatrolSkew), "Patrol Skew");
  EXPECT_STREQ(DistributionName(D::kHalf), "50/50");
  EXPECT_STREQ(DistributionName(D::kSearchSkew), "Search Skew");
  EXPECT_STREQ(DistributionName(D::kAllSearch), "All Search");
}

// --- normalisation and the Pareto front ------------------------------------

TEST(AnalysisTest, MinMaxNormalise) {
  EXPECT_EQ(MinMaxNormalise(10, 10, 20), 0.0);
  EXPECT_EQ(MinMaxNormalise(20, 10, 20), 1.0);
  EXPECT_EQ(MinMaxNormalise(15, 10, 20), 0.5);
  EXPECT_EQ(MinMaxNormalise(-1, -2, 2), 0.25);
  EXPECT_EQ(MinMaxNormalise(5, 5, 5), 0.0);  // all equal: 0, not NaN
}

Front Pareto(const std::vector<double>& x, const std::vector<double>& y) { return ParetoFront(x, y); }

TEST(ParetoTest, DominatedPointsAreNotOnTheFront) {
  // (0.6, 0.6) is dominated by (0.5, 0.5); (2, 2) by everything.
  const Front f = Pareto({0, 1, 0.5, 0.6, 2}, {1, 0, 0.5, 0.6, 2});
  EXPECT_EQ(f.on_front, (std::vector<bool>{true, true, true, false, false}));
  EXPECT_EQ(f.knee, 2);  // |(0.5, 0.5)| = 0.71 < 1
}

TEST(ParetoTest, EqualOnOneAxisAndBetterOnTheOtherDominates) {
  EXPECT_EQ(Pareto({0.5, 0.5}, {0.4, 0.2}).on_front, (std::vector<bool>{false, true}));
  EXPECT_EQ(Pareto({0.4, 0.2}, {0.5, 0.5}).on_front, (std::vector<bool>{false, true}));
}

TEST(ParetoTest, DuplicatesOfAFrontPointAreBothOnTheFront) {
  const Front f = Pareto({0.3, 1, 0.3}, {0.3, 0, 0.3});
  EXPECT_EQ(f.on_front, (std::vector<bool>{true, true, true}));
  EXPECT_EQ(f.knee, 0);  // equally near: the lowest index
  // Duplicates of a dominated point stay dominated.
  EXPECT_EQ(Pareto({0.1, 0.5, 0.5}, {0.1, 0.5, 0.5}).on_front, (std::vector<bool>{true, false, false}));
}

TEST(ParetoTest, SinglePointAndNoPoints) {
  const Front one = Pareto({0.7}, {0.9});
  EXPECT_EQ(one.on_front, (std::vector<bool>{true}));
  EXPECT_EQ(one.knee, 0);
  const Front none = Pareto({}, {});
  EXPECT_TRUE(none.on_front.empty());
  EXPECT_EQ(none.knee, -1);
}

TEST(ParetoTest, KneeIsTheEuclideanNearestFrontPoint) {
  // Sum of coordinates would pick (0, 0.9) (0.9 < 1.0); the distance picks
  // (0.5, 0.5) (0.707 < 0.9).
  EXPECT_EQ(Pareto({0, 0.5}, {0.9, 0.5}).knee, 1);
  // The largest coordinate would pick (0.45, 0.45); the distance picks
  // (0.6, 0.1) (0.608 < 0.636).
  EXPECT_EQ(Pareto({0.45, 0.6}, {0.45, 0.1}).knee, 1);
  // Ties go to the lowest index, whichever order.
  EXPECT_EQ(Pareto({0, 1}, {1, 0}).knee, 0);
  EXPECT_EQ(Pareto({1, 0}, {0, 1}).knee, 0);
  // A dominated point is never the knee, however near: none is nearer than
  // the point dominating it, so check the knee is on the front.
  const Front f = Pareto({0.2, 0.2, 0.9}, {0.3, 0.2, 0});
  EXPECT_EQ(f.on_front, (std::vector<bool>{false, true, true}));
  EXPECT_EQ(f.knee, 1);
}

TEST(ParetoTest, RandomPointsMatchTheDefinition) {
  std::mt19937_64 rng(42);
  auto unit = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 30);
    std::vector<double> x(n), y(n);
    for (int i = 0; i < n; ++i) {
      // Coarse values, so ties and duplicates happen.
      x[i] = std::floor(unit() * 8) / 8;
      y[i] = std::floor(unit() * 8) / 8;
    }
    const Front f = Pareto(x, y);
    ASSERT_EQ(f.on_front.size(), static_cast<std::size_t>(n));
    double best = INFINITY;
    int knee = -1;
    for (int i = 0; i < n; ++i) {
      bool dominated = false;
      for (int j = 0; j < n; ++j) {
        dominated |= x[j] <= x[i] && y[j] <= y[i] && (x[j] < x[i] || y[j] < y[i]);
      }
      EXPECT_EQ(f.on_front[i], !dominated) << trial << " point " << i;
      const double d = x[i] * x[i] + y[i] * y[i];
      if (!dominated && d < best) {
        best = d;
        knee = i;
      }
    }
    EXPECT_EQ(f.knee, knee) << trial;
  }
}

// --- Analyze on a hand-built table ---------------------------------------------

const ParetoPoint* FindPoint(const AnalysisReport& r, bool pm, const std::string& algorithm, D d) {
  for (const ParetoPoint& p : r.points) {
    if (p.pm == pm && p.algorithm == algorithm && p.distribution == d) return &p;
  }
  return nullptr;
}

TEST(AnalysisTest, GroupsAreMinMaxPerMapAndN) {
  const AnalysisReport r = HandReport();
  EXPECT_EQ(r.trials, 16);
  ASSERT_EQ(r.groups.size(), 2u);
  EXPECT_EQ(r.groups[0].map, "a");
  EXPECT_EQ(r.groups[0].n, 6);
  EXPECT_EQ(r.groups[0].trials, 7);
  EXPECT_EQ(r.groups[0].idleness_min, 10);
  EXPECT_EQ(r.groups[0].idleness_max, 20);
  EXPECT_EQ(r.groups[0].ttf_min, 100);
  EXPECT_EQ(r.groups[0].ttf_max, 300);
  EXPECT_EQ(r.groups[1].map, "b");
  EXPECT_EQ(r.groups[1].n, 12);
  EXPECT_EQ(r.groups[1].trials, 9);
  EXPECT_EQ(r.groups[1].idleness_min, 100);
  EXPECT_EQ(r.groups[1].idleness_max, 300);
  EXPECT_EQ(r.groups[1].ttf_min, 0);
  EXPECT_EQ(r.groups[1].ttf_max, 1000);
}

TEST(AnalysisTest, SameMapDifferentNAreSeparateGroups) {
  const std::vector<TrialRow> rows = {Row("m", 6, 0, "pso", true, 10, 10), Row("m", 6, 6, "pso", true, 20, 20),
                                      Row("m", 12, 0, "pso", true, 1000, 1000),
                                      Row("m", 12, 12, "pso", true, 2000, 2000)};
  AnalysisOptions o;
  o.bootstrap = 0;
  const AnalysisReport r = Analyze(rows, o);
  ASSERT_EQ(r.groups.size(), 2u);
  // Within each group k = 0 is best (0) and k = N worst (1).
  const ParetoPoint* ap = FindPoint(r, true, "pso", D::kAllPatrol);
  const ParetoPoint* as = FindPoint(r, true, "pso", D::kAllSearch);
  ASSERT_TRUE(ap && as);
  EXPECT_EQ(ap->median_idleness, 0.0);
  EXPECT_EQ(ap->median_ttf, 0.0);
  EXPECT_EQ(as->median_idleness, 1.0);
  EXPECT_EQ(as->median_ttf, 1.0);
}

// Trials under a role policy are left out of the paper's analysis: with
// them in, an adaptive k = 6 trial would be pooled into All Search and
// stretch the group's range.
TEST(AnalysisTest, TrialsUnderARolePolicyAreLeftOutAndCounted) {
  std::vector<TrialRow> rows = {Row("m", 6, 0, "pso", true, 10, 10), Row("m", 6, 6, "pso", true, 20, 20)};
  TrialRow adaptive = Row("m", 6, 6, "pso", true, 5000, 5000);
  adaptive.roles = "give-up";
  adaptive.role_config = "give_up_after=300";
  rows.push_back(adaptive);
  for (AnalysisUnit unit : {AnalysisUnit::kTrial, AnalysisUnit::kConfiguration}) {
    AnalysisOptions o;
    o.bootstrap = 0;
    o.unit = unit;
    const AnalysisReport r = Analyze(rows, o);
    EXPECT_EQ(r.trials, 2);
    EXPECT_EQ(r.adaptive_trials, 1);
    ASSERT_EQ(r.groups.size(), 1u);
    EXPECT_EQ(r.groups[0].trials, 2);
    EXPECT_EQ(r.groups[0].idleness_max, 20);
    const ParetoPoint* as = FindPoint(r, true, "pso", D::kAllSearch);
    ASSERT_TRUE(as);
    EXPECT_EQ(as->trials, 1);
  }
  const std::vector<ConfigurationPoint> points = ConfigurationPoints(rows, AnalysisUnit::kTrial, Aggregate::kMedian);
  ASSERT_EQ(points.size(), 2u);
  const std::vector<TrialRow> fixed(rows.begin(), rows.begin() + 2);
  EXPECT_EQ(Analyze(fixed).adaptive_trials, 0);
}

TEST(AnalysisTest, PointsAreSortedPmTrueFirstThenAlgorithmThenDistribution) {
  const AnalysisReport r = HandReport();
  ASSERT_EQ(r.points.size(), 7u);
  const struct {
    bool pm;
    const char* algorithm;
    D d;
    int trials;
  } want[] = {{true, "ecoli", D::kHalf, 2},       {true, "ecoli", D::kAllSearch, 2},
              {true, "pso", D::kAllPatrol, 3},    {true, "pso", D::kPatrolSkew, 4},
              {true, "pso", D::kAllSearch, 3},    {false, "pso", D::kAllPatrol, 1},
              {false, "pso", D::kAllSearch, 1}};
  for (int i = 0; i < 7; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(r.points[i].pm, want[i].pm);
    EXPECT_EQ(r.points[i].algorithm, want[i].algorithm);
    EXPECT_EQ(r.points[i].distribution, want[i].d);
    EXPECT_EQ(r.points[i].trials, want[i].trials);
  }
}

TEST(AnalysisTest, MediansOfNormalisedValues) {
  const AnalysisReport r = HandReport();
  const struct {
    bool pm;
    const char* algorithm;
    D d;
    double idle, ttf;
  } want[] = {{true, "pso", D::kAllPatrol, 0.1, 0.9},   {true, "pso", D::kPatrolSkew, 0.25, 0.25},
              {true, "pso", D::kAllSearch, 0.9, 0.1},   {true, "ecoli", D::kHalf, 0.5, 0.5},
              {true, "ecoli", D::kAllSearch, 0.75, 0},  {false, "pso", D::kAllPatrol, 0, 1},
              {false, "pso", D::kAllSearch, 1, 0}};
  for (const auto& w : want) {
    SCOPED_TRACE(std::string(w.algorithm) + " " + DistributionName(w.d));
    const ParetoPoint* p = FindPoint(r, w.pm, w.algorithm, w.d);
    ASSERT_NE(p, nullptr);
    EXPECT_DOUBLE_EQ(p->median_idleness, w.idle);
    EXPECT_DOUBLE_EQ(p->median_ttf, w.ttf);
  }
}

TEST(AnalysisTest, FrontAndKneeFlags) {
  const AnalysisReport r = HandReport();
  const struct {
    bool pm;
    const char* algorithm;
    D d;
    bool front, knee, alg_front, alg_knee;
  } want[] = {
      {true, "ecoli", D::kHalf, false, false, true, true},
      {true, "ecoli", D::kAllSearch, true, false, true, false},
      {true, "pso", D::kAllPatrol, true, false, true, false},
      {true, "pso", D::kPatrolSkew, true, true, true, true},
      {true, "pso", D::kAllSearch, false, false, true, false},
      {false, "pso", D::kAllPatrol, true, true, true, true},
      {false, "pso", D::kAllSearch, true, false, true, false},
  };
  for (const auto& w : want) {
    SCOPED_TRACE(std::string(w.pm ? "pm " : "no pm ") + w.algorithm + " " + DistributionName(w.d));
    const ParetoPoint* p = FindPoint(r, w.pm, w.algorithm, w.d);
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(p->on_front, w.front);
    EXPECT_EQ(p->knee, w.knee);
    EXPECT_EQ(p->on_algorithm_front, w.alg_front);
    EXPECT_EQ(p->algorithm_knee, w.alg_knee);
    // Without a bootstrap the rates stay 0.
    EXPECT_EQ(p->front_rate, 0);
    EXPECT_EQ(p->knee_rate, 0);
  }
}

TEST(AnalysisTest, EmptyTable) {
  const AnalysisReport r = Analyze({}, AnalysisOptions{});
  EXPECT_EQ(r.trials, 0);
  EXPECT_TRUE(r.groups.empty());
  EXPECT_TRUE(r.points.empty());
  EXPECT_TRUE(r.rank_tests.empty());
  EXPECT_TRUE(r.success.empty());
  EXPECT_TRUE(r.success_tests.empty());
}

// --- bootstrap ---------------------------------------------------------------

TEST(AnalysisTest, BootstrapOfConstantCellsIsExact) {
  // Every ecoli cell and every PM = false cell has identical trials, so every
  // resample reproduces its medians: its per-algorithm rates are 0 or 1
  // exactly, as are the PM = false rates (the tie goes to All Patrol every
  // time).
  const AnalysisReport r = HandReport(300, 9);
  const ParetoPoint* half = FindPoint(r, true, "ecoli", D::kHalf);
  const ParetoPoint* eas = FindPoint(r, true, "ecoli", D::kAllSearch);
  const ParetoPoint* qap = FindPoint(r, false, "pso", D::kAllPatrol);
  const ParetoPoint* qas = FindPoint(r, false, "pso", D::kAllSearch);
  ASSERT_TRUE(half && eas && qap && qas);
  EXPECT_EQ(half->algorithm_front_rate, 1.0);
  EXPECT_EQ(half->algorithm_knee_rate, 1.0);
  EXPECT_EQ(eas->algorithm_front_rate, 1.0);
  EXPECT_EQ(eas->algorithm_knee_rate, 0.0);
  EXPECT_EQ(qap->front_rate, 1.0);
  EXPECT_EQ(qap->knee_rate, 1.0);
  EXPECT_EQ(qas->front_rate, 1.0);
  EXPECT_EQ(qas->knee_rate, 0.0);
  // ecoli 50/50 (0.5, 0.5) could only reach the front if pso Patrol Skew's
  // resampled median left (<= 0.5, <= 0.5); its four values are all inside,
  // so never.
  EXPECT_EQ(half->front_rate, 0.0);
  EXPECT_EQ(r.bootstrap, 300);
  EXPECT_EQ(r.seed, 9u);
}

TEST(AnalysisTest, DominatingCellIsAlwaysTheKnee) {
  // One group; All Patrol trials are all (min, min) -> normalised (0, 0), the
  // other cells all (max, max) -> (1, 1). Any resample keeps All Patrol at
  // (0, 0), dominating everything.
  std::vector<TrialRow> rows;
  for (int i = 0; i < 5; ++i) {
    rows.push_back(Row("m", 6, 0, "pso", true, 1, 1));
    rows.push_back(Row("m", 6, 3, "pso", true, 2, 2));
    rows.push_back(Row("m", 6, 6, "pso", true, 2, 2));
  }
  AnalysisOptions o;
  o.bootstrap = 200;
  o.threads = 2;
  const AnalysisReport r = Analyze(rows, o);
  ASSERT_EQ(r.points.size(), 3u);
  for (const ParetoPoint& p : r.points) {
    SCOPED_TRACE(DistributionName(p.distribution));
    const double want = p.distribution == D::kAllPatrol ? 1.0 : 0.0;
    EXPECT_EQ(p.front_rate, want);
    EXPECT_EQ(p.knee_rate, want);
    EXPECT_EQ(p.algorithm_front_rate, want);
    EXPECT_EQ(p.algorithm_knee_rate, want);
    EXPECT_EQ(p.knee, want == 1.0);
  }
}

// Many cells with noisy, overlapping values: knee and front vary by resample.
std::vector<TrialRow> NoisyRows() {
  std::mt19937_64 rng(7);
  auto unit = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53; };
  std::vector<TrialRow> rows;
  for (bool pm : {true, false}) {
    for (const char* alg : {"pso", "ecoli"}) {
      for (int k : {0, 2, 3, 4, 6}) {
        for (int i = 0; i < 9; ++i) {
          // Idleness grows and TTF falls with k, with noise wider than the
          // trend, so neighbouring cells overlap.
          rows.push_back(Row("m", 6, k, alg, pm, 10 + k + 8 * unit(), 600 - 40 * k + 300 * unit(), unit() < 0.5));
        }
      }
    }
  }
  return rows;
}

AnalysisReport NoisyReport(std::uint64_t seed, int threads, int bootstrap = 400) {
  const std::vector<TrialRow> rows = NoisyRows();
  AnalysisOptions o;
  o.bootstrap = bootstrap;
  o.seed = seed;
  o.threads = threads;
  return Analyze(rows, o);
}

std::vector<double> Rates(const AnalysisReport& r) {
  std::vector<double> v;
  for (const ParetoPoint& p : r.points) {
    v.insert(v.end(), {p.front_rate, p.knee_rate, p.algorithm_front_rate, p.algorithm_knee_rate});
  }
  return v;
}

TEST(AnalysisTest, BootstrapIsReproducibleAndThreadCountIndependent) {
  const AnalysisReport a = NoisyReport(1, 1);
  ASSERT_EQ(a.points.size(), 20u);
  // A borderline point exists, so the rates are not trivially 0 or 1.
  bool borderline = false;
  for (const ParetoPoint& p : a.points) borderline |= p.knee_rate > 0 && p.knee_rate < 1;
  ASSERT_TRUE(borderline);

  EXPECT_EQ(Rates(NoisyReport(1, 1)), Rates(a));
  EXPECT_EQ(Rates(NoisyReport(1, 3)), Rates(a));
  EXPECT_EQ(Rates(NoisyReport(1, 0)), Rates(a));
  EXPECT_NE(Rates(NoisyReport(2, 1)), Rates(a));
}

TEST(AnalysisTest, BootstrapRatesAreFrequencies) {
  const AnalysisReport r = NoisyReport(3, 2);
  std::map<bool, double> knee_sum;
  std::map<std::pair<bool, std::string>, double> alg_knee_sum;
  for (const ParetoPoint& p : r.points) {
    for (double v : {p.front_rate, p.knee_rate, p.algorithm_front_rate, p.algorithm_knee_rate}) {
      EXPECT_GE(v, 0.0);
      EXPECT_LE(v, 1.0);
      // Counts out of 400 resamples.
      EXPECT_DOUBLE_EQ(v * 400, std::round(v * 400));
    }
    EXPECT_LE(p.knee_rate, p.front_rate);  // a knee is on its front
    EXPECT_LE(p.algorithm_knee_rate, p.algorithm_front_rate);
    // A point on the front over all algorithms is on its algorithm's front.
    EXPECT_LE(p.front_rate, p.algorithm_front_rate);
    knee_sum[p.pm] += p.knee_rate;
    alg_knee_sum[{p.pm, p.algorithm}] += p.algorithm_knee_rate;
  }
  // Exactly one knee per front per resample.
  ASSERT_EQ(knee_sum.size(), 2u);
  for (const auto& [pm, s] : knee_sum) EXPECT_NEAR(s, 1.0, 1e-12) << pm;
  ASSERT_EQ(alg_knee_sum.size(), 4u);
  for (const auto& [key, s] : alg_knee_sum) EXPECT_NEAR(s, 1.0, 1e-12) << key.second;
  // The point estimates do not depend on the bootstrap.
  const AnalysisReport none = NoisyReport(3, 2, 0);
  ASSERT_EQ(none.points.size(), r.points.size());
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    EXPECT_EQ(none.points[i].median_idleness, r.points[i].median_idleness);
    EXPECT_EQ(none.points[i].median_ttf, r.points[i].median_ttf);
    EXPECT_EQ(none.points[i].on_front, r.points[i].on_front);
    EXPECT_EQ(none.points[i].knee, r.points[i].knee);
  }
}

// --- rank tests ----------------------------------------------------------------

const RankTest* FindRank(const AnalysisReport& r, bool pm, const std::string& alg, const std::string& metric,
                         D g1, D g2) {
  for (const RankTest& t : r.rank_tests) {
    if (t.pm == pm && t.algorithm == alg && t.metric == metric && t.group1 == g1 && t.group2 == g2) return &t;
  }
  return nullptr;
}

TEST(AnalysisTest, RankTestsBetweenDistributionsWithinPmAndAlgorithm) {
  const AnalysisReport r = HandReport();
  // pso, PM true: 3 distributions -> 3 pairs x 2 metrics = 6; ecoli PM true:
  // 1 pair x 2 = 2; pso PM false: 2. Never across algorithms or PM.
  EXPECT_EQ(r.rank_tests.size(), 10u);
  int pso_true = 0;
  for (const RankTest& t : r.rank_tests) {
    EXPECT_TRUE(t.metric == "idleness" || t.metric == "ttf") << t.metric;
    EXPECT_LT(static_cast<int>(t.group1), static_cast<int>(t.group2));
    pso_true += t.pm && t.algorithm == "pso";
  }
  EXPECT_EQ(pso_true, 6);

  // The normalised values of the pso PM true cells (see HandRows).
  const std::vector<double> ap_idle = {0, 0.1, 0.2}, ap_ttf = {1, 0.9, 0.7};
  const std::vector<double> ps_idle = {0.25, 0.25, 0.5, 0}, ps_ttf = {0.5, 0.25, 0.25, 0};
  const std::vector<double> as_idle = {1, 0.8, 0.9}, as_ttf = {0, 0.1, 0.2};
  const struct {
    D g1, g2;
    const char* metric;
    const std::vector<double>& x;
    const std::vector<double>& y;
  } cases[] = {
      {D::kAllPatrol, D::kPatrolSkew, "idleness", ap_idle, ps_idle},
      {D::kAllPatrol, D::kPatrolSkew, "ttf", ap_ttf, ps_ttf},
      {D::kAllPatrol, D::kAllSearch, "idleness", ap_idle, as_idle},
      {D::kAllPatrol, D::kAllSearch, "ttf", ap_ttf, as_ttf},
      {D::kPatrolSkew, D::kAllSearch, "idleness", ps_idle, as_idle},
      {D::kPatrolSkew, D::kAllSearch, "ttf", ps_ttf, as_ttf},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(std::string(DistributionName(c.g1)) + " vs " + DistributionName(c.g2) + " " + c.metric);
    const RankTest* t = FindRank(r, true, "pso", c.metric, c.g1, c.g2);
    ASSERT_NE(t, nullptr);
    EXPECT_EQ(t->result.n1, static_cast<int>(c.x.size()));
    EXPECT_EQ(t->result.n2, static_cast<int>(c.y.size()));
    const MannWhitneyResult want = MannWhitneyU(c.x, c.y);
    EXPECT_DOUBLE_EQ(t->result.u1, want.u1);
    EXPECT_DOUBLE_EQ(t->result.p, want.p);
    EXPECT_DOUBLE_EQ(t->result.rank_biserial, want.rank_biserial);
  }
  // By hand: All Patrol idleness {0, 0.1, 0.2} vs Patrol Skew {0.25, 0.25,
  // 0.5, 0}: first larger in 0.1 > 0, 0.2 > 0, and 0 = 0 counts 1/2: U1 = 2.5.
  EXPECT_DOUBLE_EQ(FindRank(r, true, "pso", "idleness", D::kAllPatrol, D::kPatrolSkew)->result.u1, 2.5);
  // All Patrol idleness is below every All Search value: U1 = 0, r = -1;
  // its TTF above every one: U1 = 9 = n1 n2, r = +1.
  const RankTest* idle = FindRank(r, true, "pso", "idleness", D::kAllPatrol, D::kAllSearch);
  EXPECT_EQ(idle->result.u1, 0);
  EXPECT_EQ(idle->result.rank_biserial, -1);
  const RankTest* ttf = FindRank(r, true, "pso", "ttf", D::kAllPatrol, D::kAllSearch);
  EXPECT_EQ(ttf->result.u1, 9);
  EXPECT_EQ(ttf->result.rank_biserial, 1);
  // The medians are the points' medians.
  EXPECT_DOUBLE_EQ(idle->median1, 0.1);
  EXPECT_DOUBLE_EQ(idle->median2, 0.9);
  EXPECT_DOUBLE_EQ(ttf->median1, 0.9);
  EXPECT_DOUBLE_EQ(ttf->median2, 0.1);
  // ecoli's only pair, and PM false's.
  ASSERT_NE(FindRank(r, true, "ecoli", "ttf", D::kHalf, D::kAllSearch), nullptr);
  const RankTest* q = FindRank(r, false, "pso", "idleness", D::kAllPatrol, D::kAllSearch);
  ASSERT_NE(q, nullptr);
  EXPECT_EQ(q->result.n1, 1);
  EXPECT_EQ(q->result.n2, 1);
}

TEST(AnalysisTest, RankTestsWithinEachCommunicationRange) {
  const AnalysisReport r = HandReport();
  // Pairs within (PM, algorithm, range): pso PM true has 3 distributions at
  // 2.5 m and 3 at global (3 + 3 pairs), ecoli PM true 2 at 2.5 m (1), pso PM
  // false 2 at 2.5 m (1): 8 pairs x 2 metrics.
  ASSERT_EQ(r.range_rank_tests.size(), 16u);
  auto find = [&](bool pm, const std::string& range, const std::string& metric, D g1, D g2) -> const RankTest* {
    for (const RankTest& t : r.range_rank_tests) {
      if (t.pm == pm && t.algorithm == "pso" && t.comm_range == range && t.metric == metric && t.group1 == g1 &&
          t.group2 == g2) {
        return &t;
      }
    }
    return nullptr;
  };
  // 2.5 m: All Patrol idleness {0 (r1), 0.1 (r2)} vs Patrol Skew {0.25 (r4),
  // 0.25 (r5), 0 (r7)}: 0 = 0 counts 1/2, 0.1 > 0 counts 1: U1 = 1.5.
  const RankTest* a = find(true, "2.5", "idleness", D::kAllPatrol, D::kPatrolSkew);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->result.n1, 2);
  EXPECT_EQ(a->result.n2, 3);
  EXPECT_DOUBLE_EQ(a->result.u1, 1.5);
  EXPECT_DOUBLE_EQ(a->median1, 0.05);
  EXPECT_DOUBLE_EQ(a->median2, 0.25);
  // Global: one trial each, All Patrol r3 (0.2, 0.7) vs Patrol Skew r6
  // (0.5, 0.25): TTF first larger, U1 = 1 = n1 n2.
  const RankTest* g = find(true, "global", "ttf", D::kAllPatrol, D::kPatrolSkew);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->result.n1, 1);
  EXPECT_EQ(g->result.u1, 1);
  // Sorted: PM true first, ranges numerically with global after 2.5.
  EXPECT_TRUE(r.range_rank_tests.front().pm);
  EXPECT_FALSE(r.range_rank_tests.back().pm);
  EXPECT_LT(a - r.range_rank_tests.data(), g - r.range_rank_tests.data());
  // The pooled tests carry no range.
  for (const RankTest& t : r.rank_tests) EXPECT_EQ(t.comm_range, "");
}

// --- success rates and Fisher's test -------------------------------------------

const SuccessRate* FindRate(const AnalysisReport& r, bool pm, const std::string& alg, D d, const std::string& range) {
  for (const SuccessRate& s : r.success) {
    if (s.pm == pm && s.algorithm == alg && s.distribution == d && s.comm_range == range) return &s;
  }
  return nullptr;
}

TEST(AnalysisTest, SuccessRatesPerAlgorithmDistributionPmAndRange) {
  const AnalysisReport r = HandReport();
  const struct {
    bool pm;
    const char* alg;
    D d;
    const char* range;
    int trials, found;
  } want[] = {
      {true, "ecoli", D::kHalf, "2.5", 2, 2},       // r11 r12
      {true, "ecoli", D::kAllSearch, "2.5", 2, 1},  // r13 r14
      {true, "pso", D::kAllPatrol, "2.5", 2, 1},    // r1 r2
      {true, "pso", D::kPatrolSkew, "2.5", 3, 2},   // r4 r5 r7
      {true, "pso", D::kAllSearch, "2.5", 2, 0},    // r8 r9
      {true, "pso", D::kAllPatrol, "global", 1, 1}, // r3
      {true, "pso", D::kPatrolSkew, "global", 1, 1},// r6
      {true, "pso", D::kAllSearch, "global", 1, 1}, // r10
      {false, "pso", D::kAllPatrol, "2.5", 1, 0},   // r15
      {false, "pso", D::kAllSearch, "2.5", 1, 1},   // r16
  };
  EXPECT_EQ(r.success.size(), std::size(want));
  for (const auto& w : want) {
    SCOPED_TRACE(std::string(w.alg) + " " + DistributionName(w.d) + " " + w.range);
    const SuccessRate* s = FindRate(r, w.pm, w.alg, w.d, w.range);
    ASSERT_NE(s, nullptr);
    EXPECT_EQ(s->trials, w.trials);
    EXPECT_EQ(s->found, w.found);
    EXPECT_DOUBLE_EQ(s->rate(), static_cast<double>(w.found) / w.trials);
  }
  EXPECT_EQ(SuccessRate{}.rate(), 0.0);
}

TEST(AnalysisTest, FisherTestsOnlyWithinPmAlgorithmAndRange) {
  const AnalysisReport r = HandReport();
  // ecoli 2.5: 1 pair; pso 2.5: 3 pairs; pso global: 3 pairs; PM false pso
  // 2.5: 1 pair.
  EXPECT_EQ(r.success_tests.size(), 8u);
  for (const SuccessTest& t : r.success_tests) {
    SCOPED_TRACE(t.algorithm + " " + t.comm_range + " " + DistributionName(t.group1) + " vs " +
                 DistributionName(t.group2));
    const SuccessRate* a = FindRate(r, t.pm, t.algorithm, t.group1, t.comm_range);
    const SuccessRate* b = FindRate(r, t.pm, t.algorithm, t.group2, t.comm_range);
    ASSERT_TRUE(a && b);
    EXPECT_NE(t.group1, t.group2);
    EXPECT_EQ(t.result.a, a->found);
    EXPECT_EQ(t.result.b, a->trials - a->found);
    EXPECT_EQ(t.result.c, b->found);
    EXPECT_EQ(t.result.d, b->trials - b->found);
    const FisherResult want = FisherExact(a->found, a->trials - a->found, b->found, b->trials - b->found);
    EXPECT_EQ(t.result.p, want.p);
  }
  auto find = [&](bool pm, const std::string& alg, const std::string& range, D g1, D g2) -> const SuccessTest* {
    for (const SuccessTest& t : r.success_tests) {
      if (t.pm == pm && t.algorithm == alg && t.comm_range == range && t.group1 == g1 && t.group2 == g2) return &t;
    }
    return nullptr;
  };
  // pso 2.5, All Patrol (1 of 2) vs Patrol Skew (2 of 3): OR = (1 x 1) / (1 x 2).
  const SuccessTest* t = find(true, "pso", "2.5", D::kAllPatrol, D::kPatrolSkew);
  ASSERT_NE(t, nullptr);
  EXPECT_DOUBLE_EQ(t->result.odds_ratio, 0.5);
  // pso 2.5, All Patrol (1 of 2) vs All Search (0 of 2): OR = 2 / 0 = inf;
  // margins 2, 2 and 1 success: both tables have probability 1/2, so p = 1.
  t = find(true, "pso", "2.5", D::kAllPatrol, D::kAllSearch);
  ASSERT_NE(t, nullptr);
  EXPECT_TRUE(std::isinf(t->result.odds_ratio));
  EXPECT_DOUBLE_EQ(t->result.p, 1.0);
  EXPECT_NE(find(true, "pso", "global", D::kPatrolSkew, D::kAllSearch), nullptr);
  EXPECT_NE(find(false, "pso", "2.5", D::kAllPatrol, D::kAllSearch), nullptr);
  EXPECT_NE(find(true, "ecoli", "2.5", D::kHalf, D::kAllSearch), nullptr);
}

TEST(ConfigurationPointsTest, MediansOfRepeatsNormalisedWithinTheGroup) {
  // Two configurations of one (map, N) differing only in k, three repeats
  // each, and one of another group that must not change their range.
  std::vector<TrialRow> rows;
  for (double v : {10.0, 30.0, 20.0}) rows.push_back(Row("m", 4, 1, "pso", true, v, v * 2));
  for (double v : {50.0, 40.0, 60.0}) rows.push_back(Row("m", 4, 3, "pso", true, v, v * 2));
  rows.push_back(Row("other", 6, 3, "pso", false, 1000, 1000));
  for (int i = 0; i < 3; ++i) rows[i].repeat = rows[i + 3].repeat = i;

  const std::vector<ConfigurationPoint> c = ConfigurationPoints(rows);
  ASSERT_EQ(c.size(), 3u);
  // PM true first; then by map, n, k.
  EXPECT_TRUE(c[0].pm);
  EXPECT_EQ(c[0].k, 1);
  EXPECT_EQ(c[1].k, 3);
  EXPECT_FALSE(c[2].pm);
  EXPECT_EQ(c[0].trials, 3);
  EXPECT_EQ(c[0].distribution, D::kPatrolSkew);
  EXPECT_EQ(c[1].distribution, D::kSearchSkew);
  // Group "m"/4 spans idleness 10..60: medians 20 and 50 normalise to 0.2, 0.8.
  EXPECT_DOUBLE_EQ(c[0].median_idleness, 0.2);
  EXPECT_DOUBLE_EQ(c[1].median_idleness, 0.8);
  EXPECT_DOUBLE_EQ(c[0].median_ttf, 0.2);
  // A group of one trial normalises to 0.
  EXPECT_DOUBLE_EQ(c[2].median_idleness, 0.0);
}

TEST(ConfigurationPointsTest, CommRangesOrderNumericallyWithGlobalLast) {
  std::vector<TrialRow> rows;
  for (const char* r : {"global", "8", "1.5"}) rows.push_back(Row("m", 4, 2, "pso", true, 1, 1, false, r));
  const std::vector<ConfigurationPoint> c = ConfigurationPoints(rows);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_EQ(c[0].comm_range, "1.5");
  EXPECT_EQ(c[1].comm_range, "8");
  EXPECT_EQ(c[2].comm_range, "global");
}

// --- the configuration unit ------------------------------------------------------

TEST(ConfigurationUnitTest, AggregateConfigurationsByHand) {
  const std::vector<TrialRow> rows = RepeatRows();
  const std::vector<TrialRow> med = AggregateConfigurations(rows, Aggregate::kMedian);
  ASSERT_EQ(med.size(), 5u);
  // Sorted by (map, n, k, algorithm, range, pm, source).
  const struct {
    int k;
    const char* source;
    int repeats;
    double idle_median, ttf_median, idle_mean, ttf_mean;
    bool found;
  } want[] = {
      {0, "open", 3, 11, 500, 17, 1400.0 / 3, false}, {0, "west", 1, 11, 450, 11, 450, false},
      {1, "open", 3, 14, 200, 22, 200, true},          {2, "open", 3, 13, 100, 14, 200, true},
      {6, "open", 3, 20, 30, 20, 30, false},
  };
  const std::vector<TrialRow> mean = AggregateConfigurations(rows, Aggregate::kMean);
  ASSERT_EQ(mean.size(), 5u);
  for (std::size_t i = 0; i < 5; ++i) {
    SCOPED_TRACE(i);
    EXPECT_EQ(med[i].k, want[i].k);
    EXPECT_EQ(med[i].source, want[i].source);
    EXPECT_EQ(med[i].repeat, want[i].repeats);  // how many trials it stands for
    EXPECT_EQ(med[i].seed, 0u);
    EXPECT_DOUBLE_EQ(med[i].idleness, want[i].idle_median);
    EXPECT_DOUBLE_EQ(med[i].ttf, want[i].ttf_median);
    EXPECT_DOUBLE_EQ(mean[i].idleness, want[i].idle_mean);
    EXPECT_DOUBLE_EQ(mean[i].ttf, want[i].ttf_mean);
    // Found by a majority of repeats, whichever the aggregate.
    EXPECT_EQ(med[i].found, want[i].found);
    EXPECT_EQ(mean[i].found, want[i].found);
  }
  // Exactly half is not a majority.
  std::vector<TrialRow> half = {Row("a", 6, 1, "pso", true, 1, 1, true), Row("a", 6, 1, "pso", true, 1, 1, false)};
  EXPECT_FALSE(AggregateConfigurations(half, Aggregate::kMedian)[0].found);
  EXPECT_TRUE(AggregateConfigurations({}, Aggregate::kMean).empty());
}

TEST(ConfigurationUnitTest, NormalisesMediansAndCountsConfigurations) {
  const AnalysisReport r = RepeatReport(Aggregate::kMedian);
  EXPECT_EQ(r.trials, 13);
  EXPECT_EQ(r.units, 5);
  EXPECT_EQ(r.unit, AnalysisUnit::kConfiguration);
  // Min-max over the configurations' medians (idleness 11..20, TTF 30..500),
  // not over the trials (10..40, 0..500).
  ASSERT_EQ(r.groups.size(), 1u);
  EXPECT_EQ(r.groups[0].trials, 13);
  EXPECT_EQ(r.groups[0].units, 5);
  EXPECT_EQ(r.groups[0].idleness_min, 11);
  EXPECT_EQ(r.groups[0].idleness_max, 20);
  EXPECT_EQ(r.groups[0].ttf_min, 30);
  EXPECT_EQ(r.groups[0].ttf_max, 500);
  // Normalised: C0 (0, 1), C0' (0, 42/47), C1 (1/3, 17/47), C2 (2/9, 7/47), C6 (1, 0).
  const ParetoPoint* ap = FindPoint(r, true, "pso", D::kAllPatrol);
  const ParetoPoint* ps = FindPoint(r, true, "pso", D::kPatrolSkew);
  const ParetoPoint* as = FindPoint(r, true, "pso", D::kAllSearch);
  ASSERT_TRUE(ap && ps && as);
  EXPECT_EQ(ap->units, 2);
  EXPECT_EQ(ap->trials, 4);
  EXPECT_DOUBLE_EQ(ap->median_idleness, 0);
  EXPECT_DOUBLE_EQ(ap->median_ttf, (1 + 42.0 / 47) / 2);
  EXPECT_EQ(ps->units, 2);
  EXPECT_EQ(ps->trials, 6);
  EXPECT_DOUBLE_EQ(ps->median_idleness, (1.0 / 3 + 2.0 / 9) / 2);
  EXPECT_DOUBLE_EQ(ps->median_ttf, 12.0 / 47);
  EXPECT_DOUBLE_EQ(as->median_idleness, 1);
  EXPECT_DOUBLE_EQ(as->median_ttf, 0);
  // Knee: Patrol Skew (0.278, 0.255) is nearer the origin than (0, 0.947)
  // or (1, 0).
  EXPECT_TRUE(ps->knee);

  // Mann-Whitney on configuration values: Patrol Skew idleness {1/3, 2/9}
  // against All Patrol {0, 0}: every pair has the first (All Patrol)
  // smaller, U1 = 0 of n1 n2 = 4.
  const RankTest* t = FindRank(r, true, "pso", "idleness", D::kAllPatrol, D::kPatrolSkew);
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->result.n1, 2);
  EXPECT_EQ(t->result.n2, 2);
  EXPECT_EQ(t->result.u1, 0);
  EXPECT_EQ(t->result.rank_biserial, -1);
  // TTF: All Patrol {1, 42/47} vs All Search {0}: U1 = 2 = n1 n2.
  const RankTest* q = FindRank(r, true, "pso", "ttf", D::kAllPatrol, D::kAllSearch);
  ASSERT_NE(q, nullptr);
  EXPECT_EQ(q->result.u1, 2);

  // Success and Fisher count configurations found by a majority: Patrol Skew
  // 2 of 2 (C1 2/3, C2 3/3), All Search 0 of 1 (C6 1/3).
  const SuccessRate* sps = FindRate(r, true, "pso", D::kPatrolSkew, "2.5");
  const SuccessRate* sas = FindRate(r, true, "pso", D::kAllSearch, "2.5");
  ASSERT_TRUE(sps && sas);
  EXPECT_EQ(sps->units, 2);
  EXPECT_EQ(sps->found, 2);
  EXPECT_EQ(sps->trials, 6);
  EXPECT_EQ(sas->units, 1);
  EXPECT_EQ(sas->found, 0);
  bool seen = false;
  for (const SuccessTest& f : r.success_tests) {
    if (f.group1 != D::kPatrolSkew || f.group2 != D::kAllSearch) continue;
    seen = true;
    EXPECT_EQ(f.result.a, 2);
    EXPECT_EQ(f.result.b, 0);
    EXPECT_EQ(f.result.c, 0);
    EXPECT_EQ(f.result.d, 1);
  }
  EXPECT_TRUE(seen);

  // The trial unit on the same rows counts trials: Patrol Skew 5 of 6 found.
  const AnalysisReport tr = Analyze(RepeatRows(), AnalysisOptions{.bootstrap = 0});
  EXPECT_EQ(tr.units, 13);
  EXPECT_EQ(FindRate(tr, true, "pso", D::kPatrolSkew, "2.5")->found, 5);
  EXPECT_EQ(tr.groups[0].idleness_min, 10);
  EXPECT_EQ(tr.groups[0].idleness_max, 40);
}

TEST(ConfigurationUnitTest, MeanAggregateNormalisesTheMeans) {
  const AnalysisReport r = RepeatReport(Aggregate::kMean);
  EXPECT_EQ(r.aggregate, Aggregate::kMean);
  // Means of idleness 11..22: Patrol Skew = C1 (1), C2 (3/11): median 7/11.
  EXPECT_EQ(r.groups[0].idleness_min, 11);
  EXPECT_EQ(r.groups[0].idleness_max, 22);
  EXPECT_DOUBLE_EQ(FindPoint(r, true, "pso", D::kPatrolSkew)->median_idleness, (1 + 3.0 / 11) / 2);
}

// Cells whose configurations all have the same median but whose repeats
// scatter: resampling configurations cannot move a cell's median, so the
// configuration bootstrap is exact, while resampling trials is not.
std::vector<TrialRow> ScatteredRepeats() {
  std::vector<TrialRow> rows;
  for (int k : {0, 3, 6}) {
    for (const char* source : {"s1", "s2", "s3", "s4"}) {
      // Idleness rises and TTF falls with k; the repeats' middle value is the
      // configuration's median, the outer two scatter widely.
      const double idle = 10 + 5 * k, ttf = 400 - 50 * k;
      const double spread[] = {-40, 0, 40};
      for (int i = 0; i < 3; ++i) {
        const double s = spread[(i + k + source[1]) % 3];
        TrialRow r = Row("m", 6, k, "pso", true, idle + s, ttf - 5 * s, true);
        r.source = source;
        r.repeat = i;
        rows.push_back(r);
      }
    }
  }
  return rows;
}

TEST(ConfigurationUnitTest, BootstrapResamplesConfigurationsReproducibly) {
  const std::vector<TrialRow> rows = ScatteredRepeats();
  auto run = [&](AnalysisUnit u, std::uint64_t seed, int threads) {
    AnalysisOptions o;
    o.unit = u;
    o.bootstrap = 500;
    o.seed = seed;
    o.threads = threads;
    return Analyze(rows, o);
  };
  const AnalysisReport c = run(AnalysisUnit::kConfiguration, 5, 1);
  ASSERT_EQ(c.points.size(), 3u);
  for (const ParetoPoint& p : c.points) {
    SCOPED_TRACE(DistributionName(p.distribution));
    EXPECT_EQ(p.units, 4);
    EXPECT_EQ(p.trials, 12);
    // Every resample reproduces the point estimate.
    EXPECT_EQ(p.knee_rate, p.knee ? 1.0 : 0.0);
    EXPECT_EQ(p.front_rate, p.on_front ? 1.0 : 0.0);
  }
  // Resampling trials does move the medians: some rate is strictly between.
  bool between = false;
  for (const ParetoPoint& p : run(AnalysisUnit::kTrial, 5, 1).points) {
    between |= (p.knee_rate > 0 && p.knee_rate < 1) || (p.front_rate > 0 && p.front_rate < 1);
  }
  EXPECT_TRUE(between);

  // Reproducible by seed, whatever the thread count, on data where the
  // configuration medians do scatter.
  const std::vector<TrialRow> noisy = NoisyRows();
  std::vector<TrialRow> repeated;
  for (std::size_t i = 0; i < noisy.size(); ++i) {
    TrialRow r = noisy[i];
    // 3 configurations of 3 repeats per cell. (Not "s" + to_string: GCC 12
    // flags that with a false -Wrestrict at -O3.)
    static const char* const kSources[] = {"s0", "s1", "s2"};
    r.source = kSources[i % 3];
    r.repeat = static_cast<int>(i / 3 % 3);
    repeated.push_back(r);
  }
  auto noisy_run = [&](std::uint64_t seed, int threads) {
    AnalysisOptions o;
    o.unit = AnalysisUnit::kConfiguration;
    o.bootstrap = 400;
    o.seed = seed;
    o.threads = threads;
    return Rates(Analyze(repeated, o));
  };
  const std::vector<double> a = noisy_run(1, 1);
  EXPECT_EQ(noisy_run(1, 3), a);
  EXPECT_NE(noisy_run(2, 1), a);
  bool borderline = false;
  for (double v : a) borderline |= v > 0 && v < 1;
  EXPECT_TRUE(borderline);
}

TEST(ConfigurationUnitTest, ConfigurationPointsAreTheAnalysedValues) {
  // RepeatRows' medians normalised over the configurations (idleness 11..20,
  // TTF 30..500), as the analysis normalises them; the trial unit's
  // extremes are the trials' (10..40, 0..500).
  const std::vector<ConfigurationPoint> c = ConfigurationPoints(RepeatRows(), AnalysisUnit::kConfiguration);
  ASSERT_EQ(c.size(), 5u);
  // Sorted by k, then source: C0 open, C0' west, C1, C2, C6.
  EXPECT_EQ(c[0].trials, 3);
  EXPECT_DOUBLE_EQ(c[0].median_ttf, 1);
  EXPECT_EQ(c[1].source, "west");
  EXPECT_EQ(c[1].trials, 1);
  EXPECT_DOUBLE_EQ(c[1].median_ttf, 42.0 / 47);
  EXPECT_DOUBLE_EQ(c[2].median_idleness, 1.0 / 3);
  EXPECT_DOUBLE_EQ(c[4].median_idleness, 1);
  const std::vector<ConfigurationPoint> t = ConfigurationPoints(RepeatRows());
  ASSERT_EQ(t.size(), 5u);
  EXPECT_DOUBLE_EQ(t[2].median_idleness, 4.0 / 30);  // (14 - 10) / (40 - 10)
  // Means: C1 (22 - 11) / (22 - 11) = 1.
  const std::vector<ConfigurationPoint> m =
      ConfigurationPoints(RepeatRows(), AnalysisUnit::kConfiguration, Aggregate::kMean);
  EXPECT_DOUBLE_EQ(m[2].median_idleness, 1);
}

}  // namespace
}  // namespace vigil
