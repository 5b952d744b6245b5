#include "core/stats.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <numeric>
#include <utility>
#include <vector>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/special_functions/binomial.hpp>
#include <boost/math/special_functions/gamma.hpp>

namespace vigil {
namespace {

// Ranks of the pooled sample, reduced to what the test needs.
struct RankSummary {
  double rank_sum_first = 0;  // R1, mid-ranks for ties
  double tie_term = 0;        // sum over tie groups of t^3 - t
  bool has_ties = false;
  bool all_tied = false;      // one tie group holding every value
};

RankSummary RankPooled(std::span<const double> first, std::span<const double> second) {
  // (value, from the first sample); sorting is O(n log n).
  std::vector<std::pair<double, bool>> pooled;
  pooled.reserve(first.size() + second.size());
  for (double v : first) {
    assert(!std::isnan(v) && "MannWhitneyU: NaN has no rank");
    pooled.emplace_back(v, true);
  }
  for (double v : second) {
    assert(!std::isnan(v) && "MannWhitneyU: NaN has no rank");
    pooled.emplace_back(v, false);
  }
  std::sort(pooled.begin(), pooled.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });

  RankSummary s;
  const std::size_t n = pooled.size();
  std::size_t i = 0;
  while (i < n) {
    std::size_t j = i + 1;
    while (j < n && pooled[j].first == pooled[i].first) ++j;
    // Positions i .. j-1 (0-based) share the mid-rank of ranks i+1 .. j.
    const double t = static_cast<double>(j - i);
    const double mid_rank = (static_cast<double>(i + 1) + static_cast<double>(j)) / 2.0;
    std::size_t in_first = 0;
    for (std::size_t k = i; k < j; ++k) in_first += pooled[k].second ? 1 : 0;
    s.rank_sum_first += mid_rank * static_cast<double>(in_first);
    if (j - i > 1) {
      s.has_ties = true;
      s.tie_term += t * t * t - t;
      if (i == 0 && j == n) s.all_tied = true;
    }
    i = j;
  }
  return s;
}

// P(U <= k) under H0 (no ties), for k <= n1 n2 / 2.
//
// The number of arrangements of n1 + n2 distinct values with U1 = u is the
// coefficient of q^u in the Gaussian binomial coefficient
//   [n1 + n2 choose n1]_q = prod_{i=1..n1} (1 - q^(n2+i)) / (1 - q^i)
// (U1 counts the pairs in which the first sample's value is larger, i.e. a
// partition of u into at most n1 parts of size at most n2). The product is
// built one factor at a time, keeping only the coefficients 0..k: after each
// full step the polynomial is again a Gaussian binomial with non-negative
// coefficients, and in the lower half of the final distribution every
// intermediate magnitude is bounded by the final coefficient, so the
// floating-point counts stay accurate to a few ulps times the number of
// steps. Cost O(n1 k) <= O(n1^2 n2 / 2).
double ExactLowerTail(int n1, int n2, std::int64_t k) {
  assert(k >= 0 && k <= static_cast<std::int64_t>(n1) * n2);
  std::vector<long double> c(static_cast<std::size_t>(k) + 1, 0.0L);
  c[0] = 1.0L;
  for (int i = 1; i <= n1; ++i) {
    const std::int64_t m = static_cast<std::int64_t>(n2) + i;
    for (std::int64_t u = k; u >= m; --u) c[u] -= c[u - m];  // * (1 - q^m)
    for (std::int64_t u = i; u <= k; ++u) c[u] += c[u - i];  // / (1 - q^i)
  }
  long double count = 0.0L;
  for (long double v : c) count += v;
  const long double total = boost::math::binomial_coefficient<long double>(
      static_cast<unsigned>(n1 + n2), static_cast<unsigned>(n1));
  return static_cast<double>(count / total);
}

// log C(n, k) through Boost's lgamma.
double LogChoose(std::int64_t n, std::int64_t k) {
  return boost::math::lgamma(static_cast<double>(n) + 1.0) -
         boost::math::lgamma(static_cast<double>(k) + 1.0) -
         boost::math::lgamma(static_cast<double>(n - k) + 1.0);
}

}  // namespace

MannWhitneyResult MannWhitneyU(std::span<const double> first, std::span<const double> second) {
  MannWhitneyResult r;
  r.n1 = static_cast<int>(first.size());
  r.n2 = static_cast<int>(second.size());
  if (first.empty() || second.empty()) return r;  // p = 1, r = 0, U1 = 0

  const RankSummary ranks = RankPooled(first, second);
  const double n1 = r.n1, n2 = r.n2, n = n1 + n2;
  const double n1n2 = n1 * n2;
  r.u1 = ranks.rank_sum_first - n1 * (n1 + 1.0) / 2.0;
  r.rank_biserial = 2.0 * r.u1 / n1n2 - 1.0;

  if (!ranks.has_ties && r.n1 <= kExactLimit && r.n2 <= kExactLimit) {
    // Without ties U1 is an integer; the distribution is symmetric about
    // n1 n2 / 2, so the smaller tail is the lower tail at min(U1, U2).
    const auto u1 = static_cast<std::int64_t>(std::llround(r.u1));
    const auto u2 = static_cast<std::int64_t>(r.n1) * r.n2 - u1;
    r.exact = true;
    r.z = 0;
    r.p = std::min(1.0, 2.0 * ExactLowerTail(r.n1, r.n2, std::min(u1, u2)));
    return r;
  }

  const double mean = n1n2 / 2.0;
  const double variance = n1n2 / 12.0 * ((n + 1.0) - ranks.tie_term / (n * (n - 1.0)));
  if (ranks.all_tied || !(variance > 0)) {
    r.z = 0;
    r.p = 1;
    return r;
  }
  const double diff = r.u1 - mean;
  // Continuity correction of 0.5 towards the mean; none past it.
  const double corrected = std::abs(diff) < 0.5 ? 0.0 : diff - std::copysign(0.5, diff);
  r.z = corrected / std::sqrt(variance);
  const boost::math::normal_distribution<double> standard_normal;
  r.p = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(standard_normal, std::abs(r.z))));
  return r;
}

FisherResult FisherExact(std::int64_t a, std::int64_t b, std::int64_t c, std::int64_t d) {
  assert(a >= 0 && b >= 0 && c >= 0 && d >= 0 && "FisherExact: negative count");
  FisherResult r;
  r.a = a;
  r.b = b;
  r.c = c;
  r.d = d;

  // Sample odds ratio (a d) / (b c), in floating point to avoid overflow.
  const double ad = static_cast<double>(a) * static_cast<double>(d);
  const double bc = static_cast<double>(b) * static_cast<double>(c);
  if (bc > 0) {
    r.odds_ratio = ad / bc;
  } else if (ad > 0) {
    r.odds_ratio = std::numeric_limits<double>::infinity();
  } else {
    r.odds_ratio = std::numeric_limits<double>::quiet_NaN();
  }

  // With the margins fixed, a alone determines the table; a is
  // hypergeometric: P(a) = C(r1, a) C(r2, c1 - a) / C(N, c1).
  const std::int64_t r1 = a + b, r2 = c + d, c1 = a + c;
  const std::int64_t lo = std::max<std::int64_t>(0, c1 - r2);
  const std::int64_t hi = std::min(r1, c1);
  if (lo == hi) {  // one table only (includes the all-zero table)
    r.p = 1;
    return r;
  }
  // As R's fisher.test: log densities, scaled by the largest, so neither
  // the normalisation nor an underflowing tail matters; then the sum of
  // the tables no more likely than the observed one, with relative
  // tolerance 1e-7 so that ties in probability are counted despite
  // rounding. The constant -log C(N, c1) cancels in the ratio.
  std::vector<double> log_density(static_cast<std::size_t>(hi - lo + 1));
  double max_log = -std::numeric_limits<double>::infinity();
  for (std::int64_t x = lo; x <= hi; ++x) {
    const double l = LogChoose(r1, x) + LogChoose(r2, c1 - x);
    log_density[static_cast<std::size_t>(x - lo)] = l;
    max_log = std::max(max_log, l);
  }
  constexpr double kRelErr = 1 + 1e-7;
  const double observed = std::exp(log_density[static_cast<std::size_t>(a - lo)] - max_log);
  double sum_all = 0, sum_extreme = 0;
  for (double l : log_density) {
    const double w = std::exp(l - max_log);
    sum_all += w;
    if (w <= observed * kRelErr) sum_extreme += w;
  }
  r.p = std::min(1.0, sum_extreme / sum_all);
  return r;
}

double MedianInPlace(std::span<double> values) {
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t half = values.size() / 2;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(half);
  std::nth_element(values.begin(), mid, values.end());
  if (values.size() % 2 == 1) return *mid;
  // Even count: the lower middle value is the largest of the lower half.
  return std::midpoint(*std::max_element(values.begin(), mid), *mid);
}

void RankValues(const std::vector<double>& v, std::vector<double>& sorted, std::vector<std::uint32_t>& rank) {
  std::vector<std::uint32_t> order(v.size());
  std::iota(order.begin(), order.end(), 0u);
  std::stable_sort(order.begin(), order.end(), [&](auto a, auto b) { return v[a] < v[b]; });
  sorted.resize(v.size());
  rank.resize(v.size());
  for (std::size_t r = 0; r < order.size(); ++r) {
    sorted[r] = v[order[r]];
    rank[order[r]] = static_cast<std::uint32_t>(r);
  }
}

// The median of a resample given how many times each rank was drawn.
double MedianFromCounts(const std::vector<std::uint32_t>& counts, const std::vector<double>& sorted) {
  const std::size_t m = sorted.size();
  const std::size_t lo = (m - 1) / 2, hi = m / 2;  // 0-based positions of the middle
  std::size_t seen = 0;
  double a = 0;
  bool have_a = false;
  for (std::size_t r = 0; r < m; ++r) {
    seen += counts[r];
    if (!have_a && seen > lo) {
      a = sorted[r];
      have_a = true;
    }
    if (seen > hi) return (a + sorted[r]) / 2;
  }
  return a;
}

}  // namespace vigil
