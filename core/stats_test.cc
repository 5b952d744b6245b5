#include "core/stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <vector>

// Reference values below are worked out by hand (the working is in the
// comments) or computed in the test by a method independent of stats.cc:
// brute-force enumeration, the classic two-dimensional counting recursion,
// exact integer binomials, or the textbook formulas with std::erfc.

namespace vigil {
namespace {

// Uniform in [0, 1) from 53 bits of the engine (no std::*_distribution).
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Two-sided normal p for a z computed in the test: 2 (1 - Phi(|z|)).
double TwoSidedNormalP(double z) { return std::min(1.0, std::erfc(std::abs(z) / std::sqrt(2.0))); }

// U1 by its definition: pairs with the first value larger, ties count 1/2.
double CountU1(const std::vector<double>& x, const std::vector<double>& y) {
  double u = 0;
  for (double xi : x)
    for (double yj : y) u += xi > yj ? 1.0 : (xi == yj ? 0.5 : 0.0);
  return u;
}

// Continuity-corrected z without ties, from the textbook formulas.
double NoTieZ(double u1, double n1, double n2) {
  const double mean = n1 * n2 / 2;
  const double sigma = std::sqrt(n1 * n2 * (n1 + n2 + 1) / 12);
  const double d = u1 - mean;
  if (std::abs(d) < 0.5) return 0;
  return (d > 0 ? d - 0.5 : d + 0.5) / sigma;
}

// A first sample with U1 = sum(below) against second = {1, ..., n2}: the
// i-th first value lies just above `below[i]` of the second sample's values.
// The offsets i/1000 keep the first sample free of ties.
std::vector<double> FirstWithCounts(const std::vector<int>& below) {
  std::vector<double> first;
  for (std::size_t i = 0; i < below.size(); ++i)
    first.push_back(below[i] + 0.25 + static_cast<double>(i) / 1000.0);
  return first;
}
std::vector<double> OneTo(int n) {
  std::vector<double> v;
  for (int i = 1; i <= n; ++i) v.push_back(i);
  return v;
}

// Exact null distribution of U1 by the classic recursion (Mann & Whitney
// 1947): f(m, n, u) = f(m - 1, n, u - n) + f(m, n - 1, u), with
// f(0, n, 0) = f(m, 0, 0) = 1, kept two layers in m at a time. Returns the
// two-sided p for U1 = u1.
double RecursionExactP(int n1, int n2, int u1) {
  // layer[n][u] = f(m, n, u) for the current m.
  std::vector<std::vector<long double>> prev(n2 + 1), cur(n2 + 1);
  for (int n = 0; n <= n2; ++n) prev[n] = {1.0L};  // m = 0
  for (int m = 1; m <= n1; ++m) {
    cur[0] = {1.0L};
    for (int n = 1; n <= n2; ++n) {
      cur[n].assign(m * n + 1, 0.0L);
      for (int u = 0; u <= m * n; ++u) {
        long double v = 0;
        if (u - n >= 0 && u - n <= (m - 1) * n) v += prev[n][u - n];
        if (u <= m * (n - 1)) v += cur[n - 1][u];
        cur[n][u] = v;
      }
    }
    std::swap(prev, cur);
  }
  const auto& f = prev[n2];
  long double total = 0, le = 0, ge = 0;
  for (int u = 0; u <= n1 * n2; ++u) {
    total += f[u];
    if (u <= u1) le += f[u];
    if (u >= u1) ge += f[u];
  }
  return std::min(1.0, static_cast<double>(2 * std::min(le, ge) / total));
}

// ---------------------------------------------------------------- Mann-Whitney

TEST(MannWhitneyTest, CompleteSeparationSmall) {
  // Every first value is below every second value: U1 = 0, U2 = 9. Of the
  // C(6, 3) = 20 equally likely arrangements exactly one has U = 0 and one
  // has U = 9, so p = 2 * 1/20 = 0.1; r = 2*0/9 - 1 = -1.
  const std::vector<double> first = {1, 2, 3}, second = {4, 5, 6};
  const auto r = MannWhitneyU(first, second);
  EXPECT_EQ(r.n1, 3);
  EXPECT_EQ(r.n2, 3);
  EXPECT_DOUBLE_EQ(r.u1, 0);
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.z, 0);
  EXPECT_NEAR(r.p, 0.1, 1e-14);
  EXPECT_DOUBLE_EQ(r.rank_biserial, -1);

  const auto s = MannWhitneyU(second, first);
  EXPECT_DOUBLE_EQ(s.u1, 9);
  EXPECT_NEAR(s.p, 0.1, 1e-14);
  EXPECT_DOUBLE_EQ(s.rank_biserial, 1);
}

TEST(MannWhitneyTest, SciPyDocsExample) {
  // SciPy's mannwhitneyu documentation example (males vs females), there
  // reported as U1 = 17, p = 0.1111 (exact, two-sided).
  // Pooled order: 11f 12f 16m 17f 19m 20f 22m 24m 29m, so the males' ranks
  // are 3 5 7 8 9, R1 = 32 and U1 = 32 - 5*6/2 = 17; U2 = 20 - 17 = 3.
  // P(U <= 3) with n1 = 5, n2 = 4 counts partitions of u <= 3 into at most
  // 5 parts no larger than 4: u=0: 1, u=1: 1, u=2: 2 (2, 1+1),
  // u=3: 3 (3, 2+1, 1+1+1): 7 of C(9, 4) = 126 arrangements.
  // p = 2 * 7/126 = 1/9. r = 2*17/20 - 1 = 0.7.
  const std::vector<double> males = {19, 22, 16, 29, 24}, females = {20, 11, 17, 12};
  const auto r = MannWhitneyU(males, females);
  EXPECT_DOUBLE_EQ(r.u1, 17);
  EXPECT_TRUE(r.exact);
  EXPECT_NEAR(r.p, 1.0 / 9.0, 1e-14);
  EXPECT_NEAR(r.rank_biserial, 0.7, 1e-14);
}

TEST(MannWhitneyTest, SingleValueSample) {
  // {5} vs {1, 2, 3}: 5 beats all three, U1 = 3 = n1 n2. Arrangements: the
  // single first value takes one of 4 positions, U in {0, 1, 2, 3} each
  // with probability 1/4, so p = 2 * 1/4 = 0.5 and r = 1.
  const std::vector<double> first = {5}, second = {1, 2, 3};
  const auto r = MannWhitneyU(first, second);
  EXPECT_DOUBLE_EQ(r.u1, 3);
  EXPECT_TRUE(r.exact);
  EXPECT_NEAR(r.p, 0.5, 1e-14);
  EXPECT_DOUBLE_EQ(r.rank_biserial, 1);

  // {2} vs {1, 3}: U1 = 1 = the mean; both tails are 2/3, p clamps to 1.
  const std::vector<double> mid = {2}, around = {1, 3};
  const auto m = MannWhitneyU(mid, around);
  EXPECT_DOUBLE_EQ(m.u1, 1);
  EXPECT_DOUBLE_EQ(m.p, 1);
  EXPECT_DOUBLE_EQ(m.rank_biserial, 0);

  // One value each: U1 is 0 or 1, each with probability 1/2: p = 1.
  const std::vector<double> one = {1}, two = {2};
  EXPECT_DOUBLE_EQ(MannWhitneyU(one, two).p, 1);
  EXPECT_DOUBLE_EQ(MannWhitneyU(one, two).u1, 0);
}

TEST(MannWhitneyTest, EmptySample) {
  const std::vector<double> none, some = {1, 2, 3};
  for (const auto& r : {MannWhitneyU(none, some), MannWhitneyU(some, none), MannWhitneyU(none, none)}) {
    EXPECT_DOUBLE_EQ(r.p, 1);
    EXPECT_DOUBLE_EQ(r.rank_biserial, 0);
    EXPECT_DOUBLE_EQ(r.u1, 0);
    EXPECT_DOUBLE_EQ(r.z, 0);
  }
  EXPECT_EQ(MannWhitneyU(none, some).n1, 0);
  EXPECT_EQ(MannWhitneyU(none, some).n2, 3);
  EXPECT_EQ(MannWhitneyU(some, none).n1, 3);
  EXPECT_EQ(MannWhitneyU(some, none).n2, 0);
}

TEST(MannWhitneyTest, AllValuesEqual) {
  // Every value shares the mid-rank 3, R1 = 9, U1 = 9 - 6 = 3 = n1 n2 / 2;
  // the tie-corrected variance is 0, so p = 1 and z = 0 by definition.
  const std::vector<double> first = {2, 2, 2}, second = {2, 2};
  const auto r = MannWhitneyU(first, second);
  EXPECT_DOUBLE_EQ(r.u1, 3);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.z, 0);
  EXPECT_DOUBLE_EQ(r.p, 1);
  EXPECT_DOUBLE_EQ(r.rank_biserial, 0);
}

TEST(MannWhitneyTest, TiesUseCorrectedNormalApproximation) {
  // {1,2,2,3} vs {2,3,3,4}. Pooled: 1a | 2a 2a 2b | 3a 3b 3b | 4b.
  // Mid-ranks: 1 -> 1, the three 2s -> (2+3+4)/3 = 3, the three 3s -> 6,
  // 4 -> 8. R1 = 1 + 3 + 3 + 6 = 13, U1 = 13 - 4*5/2 = 3; n1 n2 = 16,
  // mean 8. Tie groups of 3 and 3: sum(t^3 - t) = 24 + 24 = 48.
  // sigma^2 = 16/12 * (9 - 48/(8*7)) = 4/3 * 57/7 = 76/7.
  // z = (3 - 8 + 0.5) / sqrt(76/7) = -4.5 / 3.29502... = -1.36570...
  // p = 2 Phi(-1.3657) = 0.1720...; r = 2*3/16 - 1 = -0.625.
  const std::vector<double> first = {1, 2, 2, 3}, second = {2, 3, 3, 4};
  const auto r = MannWhitneyU(first, second);
  const double z = -4.5 / std::sqrt(76.0 / 7.0);
  EXPECT_DOUBLE_EQ(r.u1, 3);
  EXPECT_FALSE(r.exact);
  EXPECT_NEAR(r.z, z, 1e-12);
  EXPECT_NEAR(r.z, -1.36570, 1e-5);
  EXPECT_NEAR(r.p, TwoSidedNormalP(z), 1e-12);
  EXPECT_NEAR(r.p, 0.1720, 5e-4);
  EXPECT_DOUBLE_EQ(r.rank_biserial, -0.625);

  // Swapped: U1' = 13, z' = +1.3657, same p.
  const auto s = MannWhitneyU(second, first);
  EXPECT_DOUBLE_EQ(s.u1, 13);
  EXPECT_NEAR(s.z, -z, 1e-12);
  EXPECT_NEAR(s.p, r.p, 1e-14);
  EXPECT_DOUBLE_EQ(s.rank_biserial, 0.625);
}

TEST(MannWhitneyTest, ContinuityCorrectionStopsAtTheMean) {
  // {1,2} vs {2,3}: mid-ranks 1, 2.5, 2.5, 4; R1 = 3.5, U1 = 0.5, mean 2.
  // |U1 - mean| = 1.5, z = -1 / sigma with sigma^2 = 4/12 * (5 - 6/12) = 1.5.
  const std::vector<double> a = {1, 2}, b = {2, 3};
  const auto r = MannWhitneyU(a, b);
  EXPECT_DOUBLE_EQ(r.u1, 0.5);
  EXPECT_NEAR(r.z, -1.0 / std::sqrt(1.5), 1e-12);
  EXPECT_NEAR(r.p, TwoSidedNormalP(-1.0 / std::sqrt(1.5)), 1e-12);

  // {1,2,3} vs {2,2,2}: the four 2s hold ranks 2..5, mid-rank 3.5; 3 has
  // rank 6. R1 = 1 + 3.5 + 6 = 10.5, U1 = 10.5 - 6 = 4.5 = n1 n2 / 2: no
  // correction past the mean, z = 0 and p = 1.
  const std::vector<double> c = {1, 2, 3}, d = {2, 2, 2};
  const auto m = MannWhitneyU(c, d);
  EXPECT_DOUBLE_EQ(m.u1, 4.5);
  EXPECT_FALSE(m.exact);
  EXPECT_DOUBLE_EQ(m.z, 0);
  EXPECT_DOUBLE_EQ(m.p, 1);
}

TEST(MannWhitneyTest, ExactMatchesBruteForceEnumeration) {
  // For small samples, enumerate every assignment of the pooled ranks
  // 1..n to the first sample (all C(n, n1) subsets) and count U directly.
  std::mt19937_64 rng(20260101);
  const int sizes[][2] = {{1, 9}, {2, 2}, {3, 7}, {4, 4}, {6, 6}, {8, 5}, {5, 8}, {7, 7}};
  for (const auto& sz : sizes) {
    const int n1 = sz[0], n2 = sz[1], n = n1 + n2;
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<double> x, y;
      for (int i = 0; i < n1; ++i) x.push_back(Uniform(rng) + 0.1 * trial);
      for (int i = 0; i < n2; ++i) y.push_back(Uniform(rng));
      const double u1 = CountU1(x, y);
      long double le = 0, ge = 0, total = 0;
      for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
        if (std::popcount(mask) != n1) continue;
        int rank_sum = 0;
        for (int k = 0; k < n; ++k)
          if (mask & (1u << k)) rank_sum += k + 1;
        const double u = rank_sum - n1 * (n1 + 1) / 2;
        total += 1;
        if (u <= u1) le += 1;
        if (u >= u1) ge += 1;
      }
      const double p = std::min(1.0, static_cast<double>(2 * std::min(le, ge) / total));
      const auto r = MannWhitneyU(x, y);
      SCOPED_TRACE(testing::Message() << "n1=" << n1 << " n2=" << n2 << " U1=" << u1);
      EXPECT_TRUE(r.exact);
      EXPECT_DOUBLE_EQ(r.u1, u1);
      EXPECT_NEAR(r.p, p, 1e-13 * std::max(p, 1e-3));
    }
  }
}

TEST(MannWhitneyTest, ExactMatchesPublishedCriticalValues) {
  // Published tables of critical values of U (two-sided; the largest U
  // that is significant): n1 = n2 = 10:
  // alpha = 0.05 -> U <= 23, alpha = 0.01 -> U <= 16; n1 = n2 = 20:
  // alpha = 0.05 -> 127, alpha = 0.01 -> 105. So p(Ucrit) <= alpha < p(Ucrit + 1).
  struct Case {
    int n;
    int ucrit;
    double alpha;
  };
  for (const Case& c : {Case{10, 23, 0.05}, Case{10, 16, 0.01}, Case{20, 127, 0.05},
                        Case{20, 105, 0.01}}) {
    SCOPED_TRACE(testing::Message() << "n=" << c.n << " Ucrit=" << c.ucrit);
    const auto second = OneTo(c.n);
    for (int u : {c.ucrit, c.ucrit + 1}) {
      // Spread u over the first sample: full counts of n, then the rest.
      std::vector<int> below(c.n, 0);
      int left = u;
      for (int i = 0; i < c.n && left > 0; ++i) {
        below[i] = std::min(left, c.n);
        left -= below[i];
      }
      const auto first = FirstWithCounts(below);
      const auto r = MannWhitneyU(first, second);
      ASSERT_DOUBLE_EQ(r.u1, u);
      ASSERT_TRUE(r.exact);
      if (u == c.ucrit) {
        EXPECT_LE(r.p, c.alpha);
      } else {
        EXPECT_GT(r.p, c.alpha);
      }
    }
  }
}

TEST(MannWhitneyTest, ExactMatchesCountingRecursionUpToTheLimit) {
  // The classic 2-D recursion, independent of stats.cc's q-binomial
  // product, at the largest exact size and an unbalanced one.
  struct Case {
    int n1, n2;
    int bias;  // added to each count (capped at n2): pushes U1 up
  };
  std::mt19937_64 rng(7);
  for (const Case& c : {Case{50, 50, 0}, Case{50, 50, 6}, Case{50, 50, 25}, Case{50, 7, 1},
                        Case{3, 50, 10}, Case{17, 31, 3}}) {
    std::vector<int> below;
    for (int i = 0; i < c.n1; ++i)
      below.push_back(std::min<int>(c.n2, static_cast<int>(rng() % (c.n2 + 1)) + c.bias));
    const auto first = FirstWithCounts(below);
    const auto second = OneTo(c.n2);
    const auto r = MannWhitneyU(first, second);
    int u1 = 0;
    for (int b : below) u1 += b;
    SCOPED_TRACE(testing::Message() << "n1=" << c.n1 << " n2=" << c.n2 << " U1=" << u1);
    ASSERT_DOUBLE_EQ(r.u1, u1);
    ASSERT_TRUE(r.exact);
    const double p = RecursionExactP(c.n1, c.n2, u1);
    EXPECT_NEAR(r.p, p, 1e-12 * p);
  }
  // C(100, 50) = 100891344545564193334812497256 (about 1.0089e29).
  const auto sep = MannWhitneyU(FirstWithCounts(std::vector<int>(50, 0)), OneTo(50));
  EXPECT_NEAR(sep.p, 2 / 1.00891344545564193334812497256e29, 1e-12 * 2 / 1.0089e29);
}

TEST(MannWhitneyTest, ExactLimitIsInclusive) {
  std::mt19937_64 rng(99);
  std::vector<double> x50, x51, y50;
  for (int i = 0; i < 50; ++i) x50.push_back(Uniform(rng));
  x51 = x50;
  x51.push_back(Uniform(rng));
  for (int i = 0; i < 50; ++i) y50.push_back(Uniform(rng) + 0.2);
  EXPECT_TRUE(MannWhitneyU(x50, y50).exact);
  EXPECT_FALSE(MannWhitneyU(x51, y50).exact);
  EXPECT_FALSE(MannWhitneyU(y50, x51).exact);
  EXPECT_NE(MannWhitneyU(x51, y50).z, 0);
}

TEST(MannWhitneyTest, ExactAndNormalAgreeAtFiftyEach) {
  std::mt19937_64 rng(4242);
  for (double shift : {0.0, 0.05, 0.1, 0.15, 0.2}) {
    std::vector<double> x, y;
    for (int i = 0; i < 50; ++i) x.push_back(Uniform(rng));
    for (int i = 0; i < 50; ++i) y.push_back(Uniform(rng) + shift);
    const auto r = MannWhitneyU(x, y);
    ASSERT_TRUE(r.exact);
    const double u1 = CountU1(x, y);
    EXPECT_DOUBLE_EQ(r.u1, u1);
    EXPECT_NEAR(r.p, TwoSidedNormalP(NoTieZ(u1, 50, 50)), 0.01) << "shift " << shift;
  }
}

TEST(MannWhitneyTest, LargeSamplesNormalApproximationAndSymmetry) {
  std::mt19937_64 rng(12345);
  std::vector<double> x, y;
  for (int i = 0; i < 200; ++i) x.push_back(Uniform(rng));
  for (int i = 0; i < 200; ++i) y.push_back(Uniform(rng) + 0.1);
  const double u1 = CountU1(x, y);
  const double z = NoTieZ(u1, 200, 200);
  const auto r = MannWhitneyU(x, y);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.u1, u1);
  EXPECT_NEAR(r.z, z, 1e-12);
  EXPECT_LT(r.z, 0);  // the second sample was shifted up
  EXPECT_NEAR(r.p, TwoSidedNormalP(z), 1e-12);
  EXPECT_NEAR(r.rank_biserial, 2 * u1 / 40000 - 1, 1e-15);

  const auto s = MannWhitneyU(y, x);
  EXPECT_DOUBLE_EQ(s.u1, 40000 - r.u1);
  EXPECT_NEAR(s.z, -r.z, 1e-12);
  EXPECT_NEAR(s.rank_biserial, -r.rank_biserial, 1e-15);
  EXPECT_NEAR(s.p, r.p, 1e-15);
}

TEST(MannWhitneyTest, LargeTiedSamplesMatchHistogramFormulas) {
  // 20,000 values each drawn from 0..9 (heavy ties), at the size the
  // analysis uses. U1, the tie term and z follow from the two histograms.
  std::mt19937_64 rng(31337);
  constexpr int kN = 20000;
  std::vector<double> x, y;
  std::vector<double> hx(10, 0), hy(10, 0);
  for (int i = 0; i < kN; ++i) {
    const int v = static_cast<int>(rng() % 10);
    x.push_back(v);
    hx[v] += 1;
  }
  for (int i = 0; i < kN; ++i) {
    const int v = static_cast<int>((rng() % 10 + (rng() % 7 == 0 ? 1 : 0)) % 10);
    y.push_back(v);
    hy[v] += 1;
  }
  double u1 = 0, tie_term = 0;
  for (int a = 0; a < 10; ++a) {
    for (int b = 0; b < a; ++b) u1 += hx[a] * hy[b];
    u1 += 0.5 * hx[a] * hy[a];
    const double t = hx[a] + hy[a];
    tie_term += t * t * t - t;
  }
  const double n1 = kN, n2 = kN, n = n1 + n2;
  const double sigma = std::sqrt(n1 * n2 / 12 * ((n + 1) - tie_term / (n * (n - 1))));
  const double d = u1 - n1 * n2 / 2;
  const double z = std::abs(d) < 0.5 ? 0 : (d - std::copysign(0.5, d)) / sigma;

  const auto r = MannWhitneyU(x, y);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.u1, u1);
  EXPECT_NEAR(r.z, z, 1e-9 * std::max(1.0, std::abs(z)));
  EXPECT_NEAR(r.p, TwoSidedNormalP(z), 1e-9);
  EXPECT_NEAR(r.rank_biserial, 2 * u1 / (n1 * n2) - 1, 1e-15);
}

// ---------------------------------------------------------------- Fisher

TEST(FisherTest, LadyTastingTea) {
  // Fisher's tea-tasting experiment, [[3,1],[1,3]]: margins 4/4/4/4, N = 8.
  // P(a) = C(4,a) C(4,4-a) / C(8,4) = 1, 16, 36, 16, 1 (/70) for a = 0..4.
  // Tables no more likely than a = 3 (16/70): a = 0, 1, 3, 4, so p =
  // 34/70 = 0.485714...; odds ratio (3*3)/(1*1) = 9.
  const auto r = FisherExact(3, 1, 1, 3);
  EXPECT_NEAR(r.p, 34.0 / 70.0, 1e-12);
  EXPECT_NEAR(r.p, 0.4857, 1e-4);
  EXPECT_DOUBLE_EQ(r.odds_ratio, 9);
  EXPECT_EQ(r.a, 3);
  EXPECT_EQ(r.b, 1);
  EXPECT_EQ(r.c, 1);
  EXPECT_EQ(r.d, 3);
}

TEST(FisherTest, WikipediaExampleWithTiedProbabilities) {
  // Wikipedia, "Fisher's exact test": [[1,9],[11,3]], p = 0.002759.
  // r1 = 10, r2 = 14, c1 = 12, N = 24, C(24,12) = 2704156.
  // a = 1: C(10,1) C(14,11) = 10*364 = 3640; a = 0: C(14,12) = 91;
  // a = 9: C(10,9) C(14,3) = 10*364 = 3640 (as likely as the observed
  // table: the 1e-7 tolerance must count it); a = 10: C(14,2) = 91;
  // a = 8: 45 * 1001 = 45045 (more likely). p = 7462/2704156.
  // Odds ratio (1*3)/(9*11) = 1/33.
  const auto r = FisherExact(1, 9, 11, 3);
  EXPECT_NEAR(r.p, 7462.0 / 2704156.0, 1e-15);
  EXPECT_NEAR(r.p, 0.002759, 5e-7);
  EXPECT_NEAR(r.odds_ratio, 1.0 / 33.0, 1e-15);
}

TEST(FisherTest, ZeroCells) {
  // [[3,0],[1,3]]: r1 = 3, r2 = 4, c1 = 4, C(7,4) = 35; a = 0..3:
  // C(3,a) C(4,4-a) = 1, 12, 18, 4. No more likely than a = 3 (4): a = 0, 3,
  // p = 5/35 = 1/7. b c = 0 < a d = 9: odds ratio +inf.
  const auto r = FisherExact(3, 0, 1, 3);
  EXPECT_NEAR(r.p, 1.0 / 7.0, 1e-14);
  EXPECT_TRUE(std::isinf(r.odds_ratio) && r.odds_ratio > 0);

  // a d = 0 < b c: odds ratio 0. [[0,5],[5,0]]: a = 0 and a = 5 each have
  // probability 1/C(10,5) = 1/252: p = 2/252.
  const auto z = FisherExact(0, 5, 5, 0);
  EXPECT_DOUBLE_EQ(z.odds_ratio, 0);
  EXPECT_NEAR(z.p, 2.0 / 252.0, 1e-15);
  const auto inf = FisherExact(5, 0, 0, 5);
  EXPECT_TRUE(std::isinf(inf.odds_ratio));
  EXPECT_NEAR(inf.p, 2.0 / 252.0, 1e-15);

  // a d = b c = 0: NaN. A zero column makes the table the only one: p = 1.
  const auto nan = FisherExact(0, 5, 0, 7);
  EXPECT_TRUE(std::isnan(nan.odds_ratio));
  EXPECT_DOUBLE_EQ(nan.p, 1);
  // A zero row too.
  const auto row = FisherExact(0, 0, 4, 7);
  EXPECT_TRUE(std::isnan(row.odds_ratio));
  EXPECT_DOUBLE_EQ(row.p, 1);
}

TEST(FisherTest, AllZeroTable) {
  const auto r = FisherExact(0, 0, 0, 0);
  EXPECT_DOUBLE_EQ(r.p, 1);
  EXPECT_TRUE(std::isnan(r.odds_ratio));
}

TEST(FisherTest, SymmetricUnderSwappingRowsColumnsAndTransposing) {
  struct T {
    std::int64_t a, b, c, d;
  };
  for (const T& t : {T{3, 1, 1, 3}, T{1, 9, 11, 3}, T{12, 5, 3, 14}, T{7, 2, 0, 9},
                     T{40, 60, 25, 75}}) {
    const auto r = FisherExact(t.a, t.b, t.c, t.d);
    const auto rows = FisherExact(t.c, t.d, t.a, t.b);
    const auto cols = FisherExact(t.b, t.a, t.d, t.c);
    const auto transposed = FisherExact(t.a, t.c, t.b, t.d);
    EXPECT_NEAR(rows.p, r.p, 1e-12 * r.p);
    EXPECT_NEAR(cols.p, r.p, 1e-12 * r.p);
    EXPECT_NEAR(transposed.p, r.p, 1e-12 * r.p);
    if (std::isfinite(r.odds_ratio) && r.odds_ratio > 0) {
      EXPECT_NEAR(rows.odds_ratio, 1 / r.odds_ratio, 1e-12 * rows.odds_ratio);
      EXPECT_NEAR(transposed.odds_ratio, r.odds_ratio, 1e-12 * r.odds_ratio);
    }
  }
}

// C(n, k) exactly for n <= 60 (C(60, 30) ~ 1.18e17 fits, and so does every
// intermediate product of the multiplicative formula).
std::uint64_t Choose(std::uint64_t n, std::uint64_t k) {
  if (k > n) return 0;
  k = std::min(k, n - k);
  std::uint64_t r = 1;
  for (std::uint64_t i = 1; i <= k; ++i) r = r * (n - k + i) / i;
  return r;
}

TEST(FisherTest, MatchesExactIntegerEnumeration) {
  // Random tables with N <= 60: the two-sided p from exact integer counts
  // C(r1, x) C(r2, c1 - x), whose sum over x is C(N, c1) (Vandermonde).
  std::mt19937_64 rng(2718);
  for (int trial = 0; trial < 400; ++trial) {
    const std::uint64_t a = rng() % 16, b = rng() % 16, c = rng() % 16, d = rng() % 16;
    const std::uint64_t r1 = a + b, r2 = c + d, c1 = a + c, n = r1 + r2;
    const std::uint64_t lo = c1 > r2 ? c1 - r2 : 0, hi = std::min(r1, c1);
    const std::uint64_t obs = Choose(r1, a) * Choose(r2, c);
    std::uint64_t extreme = 0;
    for (std::uint64_t x = lo; x <= hi; ++x) {
      const std::uint64_t w = Choose(r1, x) * Choose(r2, c1 - x);
      if (w <= obs) extreme += w;
    }
    const double p = static_cast<double>(extreme) / static_cast<double>(Choose(n, c1));
    const auto r = FisherExact(static_cast<std::int64_t>(a), static_cast<std::int64_t>(b),
                               static_cast<std::int64_t>(c), static_cast<std::int64_t>(d));
    SCOPED_TRACE(testing::Message() << "[[" << a << "," << b << "],[" << c << "," << d << "]]");
    EXPECT_NEAR(r.p, p, 1e-10 * p);
  }
}

TEST(FisherTest, LargeTables) {
  // Balanced margins with the observed table at the mode: every table is
  // no more likely, p = 1.
  EXPECT_NEAR(FisherExact(500, 500, 500, 500).p, 1.0, 1e-12);
  // Mirror tables have the same probability, hence the same p.
  const auto lo = FisherExact(510, 490, 490, 510), hi = FisherExact(490, 510, 510, 490);
  EXPECT_NEAR(lo.p, hi.p, 1e-10 * lo.p);
  EXPECT_GT(lo.p, 0.3);
  EXPECT_LT(lo.p, 0.4);  // z ~ 20/15.8 = 1.26 -> about 0.37 by the normal approximation
  // 99% vs 77% success over 10,000 trials each: overwhelming evidence.
  const auto big = FisherExact(9900, 100, 7700, 2300);
  EXPECT_LT(big.p, 1e-100);
  EXPECT_GE(big.p, 0);
  EXPECT_NEAR(big.odds_ratio, 9900.0 * 2300.0 / (100.0 * 7700.0), 1e-9);
}

// ---------------------------------------------------------------- Median

TEST(MedianTest, OddEvenSingleEmpty) {
  std::vector<double> odd = {5, 1, 4, 2, 3};
  EXPECT_DOUBLE_EQ(MedianInPlace(odd), 3);
  std::vector<double> even = {4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(MedianInPlace(even), 2.5);
  std::vector<double> even_ties = {7, 7, 1, 9};
  EXPECT_DOUBLE_EQ(MedianInPlace(even_ties), 7);
  std::vector<double> two = {-1, 2};
  EXPECT_DOUBLE_EQ(MedianInPlace(two), 0.5);
  std::vector<double> single = {42};
  EXPECT_DOUBLE_EQ(MedianInPlace(single), 42);
  std::vector<double> empty;
  EXPECT_TRUE(std::isnan(MedianInPlace(empty)));
}

TEST(MedianTest, ReordersButKeepsTheValues) {
  std::mt19937_64 rng(5);
  std::vector<double> v;
  for (int i = 0; i < 1001; ++i) v.push_back(Uniform(rng));
  std::vector<double> sorted = v;
  std::sort(sorted.begin(), sorted.end());
  const double m = MedianInPlace(v);
  EXPECT_DOUBLE_EQ(m, sorted[500]);
  std::sort(v.begin(), v.end());
  EXPECT_EQ(v, sorted);
  v.pop_back();  // 1000 values: mean of the 500th and 501st
  sorted.pop_back();
  std::reverse(v.begin(), v.end());
  EXPECT_DOUBLE_EQ(MedianInPlace(v), (sorted[499] + sorted[500]) / 2);
}

}  // namespace
}  // namespace vigil
