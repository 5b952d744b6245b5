// Rng: the one source of randomness in a trial, reproducible bit for bit.
//
// std::*_distribution output is implementation-defined, so vigil derives
// every number itself from a 64-bit engine: xoshiro256** (Blackman & Vigna),
// seeded through SplitMix64. A trial splits its seed into independent
// streams (setup, patrol, search) with DeriveSeed, so that drawing one more
// number in one part of the model never shifts the numbers of another.
#pragma once

#include <cstdint>

namespace vigil {

// SplitMix64's finaliser: a good 64-bit mix; used to derive seeds.
constexpr std::uint64_t Mix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// A seed for stream `stream` of a trial seeded with `seed`.
constexpr std::uint64_t DeriveSeed(std::uint64_t seed, std::uint64_t stream) {
  return Mix64(Mix64(seed) ^ Mix64(stream + 0x632be59bd9b4e019ULL));
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) {
    // SplitMix64's output sequence fills the state, as xoshiro's authors advise.
    std::uint64_t x = seed;
    for (auto& s : s_) {
      s = Mix64(x);
      x += 0x9e3779b97f4a7c15ULL;
    }
  }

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

  // Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }

  // Uniform integer in [0, n), n > 0, without modulo bias (Lemire 2019).
  std::uint64_t Below(std::uint64_t n) {
    __uint128_t m = static_cast<__uint128_t>(Next()) * n;
    std::uint64_t low = static_cast<std::uint64_t>(m);
    if (low < n) {
      const std::uint64_t threshold = -n % n;
      while (low < threshold) {
        m = static_cast<__uint128_t>(Next()) * n;
        low = static_cast<std::uint64_t>(m);
      }
    }
    return static_cast<std::uint64_t>(m >> 64);
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace vigil
