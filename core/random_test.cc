#include "core/random.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

namespace vigil {
namespace {

constexpr std::uint64_t kGolden = 0x9e3779b97f4a7c15ULL;

// xoshiro256** transcribed from Blackman & Vigna's reference
// (xoshiro256starstar.c), with the state set directly. It is checked below
// against the published output for the state {1, 2, 3, 4} before it is used
// as the oracle for Rng.
class RefXoshiro {
 public:
  explicit RefXoshiro(std::array<std::uint64_t, 4> s) : s_(s) {}
  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::array<std::uint64_t, 4> s_;
};

TEST(RandomTest, Mix64IsSplitMix64) {
  // Published outputs of Vigna's splitmix64.c (as quoted by rand_xoshiro's
  // `reference` test): the state x is advanced by the golden gamma before
  // each mix, so output i is Mix64(x + i * gamma).
  const std::uint64_t seed = 1477776061723855037ULL;
  const std::uint64_t expected[] = {1985237415132408290ULL, 2979275885539914483ULL,
                                    13511426838097143398ULL, 8488337342461049707ULL,
                                    15141737807933549159ULL};
  for (int i = 0; i < 5; ++i) EXPECT_EQ(Mix64(seed + i * kGolden), expected[i]) << i;
  // Seed 0, the other commonly quoted reference stream.
  EXPECT_EQ(Mix64(0), 0xE220A8397B1DCDAFULL);
  EXPECT_EQ(Mix64(kGolden), 0x6E789E6AA1B965F4ULL);
  EXPECT_EQ(Mix64(2 * kGolden), 0x06C45D188009454FULL);
}

TEST(RandomTest, ReferenceXoshiroMatchesPublishedVector) {
  RefXoshiro ref({1, 2, 3, 4});
  const std::uint64_t expected[] = {11520ULL,
                                    0ULL,
                                    1509978240ULL,
                                    1215971899390074240ULL,
                                    1216172134540287360ULL,
                                    607988272756665600ULL,
                                    16172922978634559625ULL,
                                    8476171486693032832ULL,
                                    10595114339597558777ULL,
                                    2904607092377533576ULL};
  for (std::uint64_t e : expected) EXPECT_EQ(ref.Next(), e);
}

TEST(RandomTest, RngIsXoshiro256StarStarSeededBySplitMix64) {
  // The state is the first four SplitMix64 outputs of the seed, which for
  // this seed are the published values above.
  const std::uint64_t seed = 1477776061723855037ULL;
  RefXoshiro ref({1985237415132408290ULL, 2979275885539914483ULL, 13511426838097143398ULL,
                  8488337342461049707ULL});
  Rng rng(seed);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(rng.Next(), ref.Next()) << "draw " << i;
}

TEST(RandomTest, SameSeedSameSequence) {
  for (std::uint64_t seed : {0ULL, 1ULL, 42ULL, 0xffffffffffffffffULL}) {
    Rng a(seed), b(seed);
    for (int i = 0; i < 1000; ++i) ASSERT_EQ(a.Next(), b.Next()) << "seed " << seed << " draw " << i;
    // A copy continues the same stream.
    Rng c = a;
    for (int i = 0; i < 10; ++i) ASSERT_EQ(a.Next(), c.Next());
  }
}

TEST(RandomTest, DifferentSeedsDiffer) {
  // The first outputs of 1000 consecutive seeds are all distinct (a
  // collision among 1000 64-bit values has probability ~3e-14).
  std::set<std::uint64_t> firsts;
  for (std::uint64_t seed = 0; seed < 1000; ++seed) firsts.insert(Rng(seed).Next());
  EXPECT_EQ(firsts.size(), 1000u);

  // Neighbouring seeds give unrelated sequences, not shifted copies.
  Rng a(1), b(2);
  std::vector<std::uint64_t> va, vb;
  for (int i = 0; i < 100; ++i) {
    va.push_back(a.Next());
    vb.push_back(b.Next());
  }
  std::set<std::uint64_t> common(va.begin(), va.end());
  int shared = 0;
  for (std::uint64_t v : vb) shared += common.count(v) ? 1 : 0;
  EXPECT_EQ(shared, 0);
}

TEST(RandomTest, DeriveSeedGivesDistinctStreams) {
  std::set<std::uint64_t> seeds;
  for (std::uint64_t seed = 0; seed < 1000; ++seed) {
    for (std::uint64_t stream = 1; stream <= 3; ++stream) {
      const std::uint64_t d = DeriveSeed(seed, stream);
      EXPECT_NE(d, seed);
      seeds.insert(d);
    }
  }
  EXPECT_EQ(seeds.size(), 3000u);  // no two (seed, stream) pairs share a stream seed

  // The streams of one seed are unrelated sequences.
  Rng s1(DeriveSeed(7, 1)), s2(DeriveSeed(7, 2)), s3(DeriveSeed(7, 3));
  int equal = 0;
  for (int i = 0; i < 100; ++i) {
    const std::uint64_t a = s1.Next(), b = s2.Next(), c = s3.Next();
    equal += (a == b) + (b == c) + (a == c);
  }
  EXPECT_EQ(equal, 0);
  // Pure: the same inputs always derive the same seed.
  static_assert(DeriveSeed(7, 2) == DeriveSeed(7, 2));
  EXPECT_EQ(DeriveSeed(7, 2), DeriveSeed(7, 2));
  EXPECT_NE(DeriveSeed(7, 2), DeriveSeed(2, 7));
}

TEST(RandomTest, UniformIsTheTop53BitsInZeroOne) {
  Rng rng(123), copy(123);
  double sum = 0;
  double lo = 1, hi = 0;
  const int n = 100000;
  for (int i = 0; i < n; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    // Exactly the top 53 bits of the next 64-bit output, scaled by 2^-53.
    ASSERT_EQ(u, static_cast<double>(copy.Next() >> 11) / 9007199254740992.0);
    sum += u;
    lo = std::min(lo, u);
    hi = std::max(hi, u);
  }
  // The mean of n U[0,1) draws has standard deviation 1/sqrt(12 n) ~ 0.0009.
  EXPECT_NEAR(sum / n, 0.5, 0.005);
  EXPECT_LT(lo, 0.001);
  EXPECT_GT(hi, 0.999);
}

// Pearson's chi-square statistic of `draws` Below(n) draws against uniform.
double ChiSquare(Rng& rng, std::uint64_t n, int draws) {
  std::vector<int> count(n, 0);
  for (int i = 0; i < draws; ++i) {
    const std::uint64_t v = rng.Below(n);
    EXPECT_LT(v, n);
    if (v < n) ++count[v];
  }
  const double expect = static_cast<double>(draws) / n;
  double chi2 = 0;
  for (int c : count) chi2 += (c - expect) * (c - expect) / expect;
  return chi2;
}

TEST(RandomTest, BelowOneIsAlwaysZero) {
  Rng rng(5);
  for (int i = 0; i < 1000; ++i) ASSERT_EQ(rng.Below(1), 0u);
}

TEST(RandomTest, BelowIsInRangeAndRoughlyUniform) {
  Rng rng(99);
  // Chi-square with n-1 degrees of freedom has mean n-1 and standard
  // deviation sqrt(2(n-1)); the bounds are about 6 standard deviations up,
  // loose enough never to fail by chance, tight enough for any real bias
  // (for example "always even" or "never n-1").
  struct Case {
    std::uint64_t n;
    double bound;
  };
  for (const Case c : {Case{2, 30}, Case{3, 35}, Case{7, 45}, Case{10, 50}, Case{16, 60},
                       Case{100, 200}, Case{1000, 1300}}) {
    const double chi2 = ChiSquare(rng, c.n, 100000);
    EXPECT_LT(chi2, c.bound) << "n = " << c.n;
  }
}

TEST(RandomTest, BelowHugeNonPowerOfTwoIsUnbiased) {
  // n = 2^63 + 1: a plain modulo would map the upper half of the outputs
  // back onto [0, 2^63 - 1), so only a quarter of draws would land in the
  // upper half [n/2, n). Unbiased draws land there half the time.
  const std::uint64_t n = (1ULL << 63) + 1;
  Rng rng(2024);
  int upper = 0;
  const int draws = 20000;
  for (int i = 0; i < draws; ++i) {
    const std::uint64_t v = rng.Below(n);
    ASSERT_LT(v, n);
    upper += v >= n / 2 ? 1 : 0;
  }
  EXPECT_NEAR(static_cast<double>(upper) / draws, 0.5, 0.02);
}

TEST(RandomTest, BelowIsReproducible) {
  Rng a(77), b(77);
  for (std::uint64_t n = 1; n < 500; ++n) ASSERT_EQ(a.Below(n), b.Below(n));
}

}  // namespace
}  // namespace vigil
