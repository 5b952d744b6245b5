// Statistical tests of the paper's analysis (section 3; SPEC section 3,
// steps 6 and 7): Mann-Whitney U with the rank-biserial correlation, and
// Fisher's exact test on a 2x2 table. Distribution functions come from
// Boost.Math; nothing here writes its own special functions.
//
// Conventions (also in docs/STATISTICS.md):
//   - U is U1, the statistic of the FIRST sample: U1 = R1 - n1(n1+1)/2,
//     R1 the sum of the first sample's ranks (mid-ranks for ties). This is
//     SciPy's mannwhitneyu convention. U1 + U2 = n1 n2.
//   - The rank-biserial correlation is r = 2 U1 / (n1 n2) - 1, in [-1, 1]:
//     positive when values of the first sample tend to be LARGER.
//   - p is two-sided. Exact (the permutation distribution of U) when there
//     are no ties and n1, n2 <= kExactLimit; otherwise the normal
//     approximation with the tie-corrected variance and a continuity
//     correction of 0.5.
//   - Fisher's p is two-sided: the sum of the probabilities of all tables
//     with the same margins that are no more likely than the observed one
//     (with a relative tolerance of 1e-7, as R does). The odds ratio is the
//     sample odds ratio (a d) / (b c): +inf when b c = 0 < a d, NaN when
//     both are 0.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace vigil {

struct MannWhitneyResult {
  int n1 = 0, n2 = 0;
  double u1 = 0;           // U of the first sample
  double z = 0;            // normal-approximation z (0 when exact)
  double p = 1;            // two-sided
  double rank_biserial = 0;
  bool exact = false;      // p from the exact distribution
};

inline constexpr int kExactLimit = 50;

// Either sample may be empty: then n1 or n2 is 0, p = 1, r = 0.
MannWhitneyResult MannWhitneyU(std::span<const double> first, std::span<const double> second);

struct FisherResult {
  //            success  failure
  //   group 1     a        b
  //   group 2     c        d
  std::int64_t a = 0, b = 0, c = 0, d = 0;
  double odds_ratio = 0;
  double p = 1;  // two-sided
};

FisherResult FisherExact(std::int64_t a, std::int64_t b, std::int64_t c, std::int64_t d);

// Median of values (mean of the two middle values for an even count); NaN
// for none. Reorders `values`.
double MedianInPlace(std::span<double> values);

// For bootstrap medians without sorting each resample: `sorted` gets v in
// ascending order (stable: equal values keep their order) and rank[i] the
// position of v[i] in it. A resample is then a count per position, and
// MedianFromCounts its median (the mean of the two middle values for an
// even total). The counts must sum to sorted.size(), which must be > 0.
void RankValues(const std::vector<double>& v, std::vector<double>& sorted, std::vector<std::uint32_t>& rank);
double MedianFromCounts(const std::vector<std::uint32_t>& counts, const std::vector<double>& sorted);

}  // namespace vigil
