#pragma once
/// \file
/// The random number generator of the synthetic traffic generator: xoshiro256** seeded through SplitMix64, with
/// its own uniform and normal transforms. The standard library's distributions are implementation-defined, so
/// they are not used: the same seed gives the same stream with any standard library.
/// Thread safety: an Rng is a value; share none between threads (give each its own stream via `derive`).

#include <cmath>
#include <cstdint>
#include <numbers>

#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast::synthetic {

/// SplitMix64 finaliser: a bijective 64-bit mix used for seeding and for deriving independent stream seeds.
inline std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Seed of a sub-stream: `derive(seed, a, b)` differs for every (a, b), so streams of different map kinds, splits
/// and runs never overlap in an obvious way and adding a kind does not change the others.
inline std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return mix_seed(mix_seed(mix_seed(seed) ^ a) + b);
}

/// xoshiro256** (Blackman and Vigna). Period 2^256 - 1.
class Rng {
public:
  explicit Rng(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (auto& w : state_) {
      x += 0x9E3779B97F4A7C15ull;
      w = mix_seed(x);
    }
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(state_[1] * 5, 7) * 9;
    const std::uint64_t t = state_[1] << 17;
    state_[2] ^= state_[0];
    state_[3] ^= state_[1];
    state_[1] ^= state_[2];
    state_[0] ^= state_[3];
    state_[2] ^= t;
    state_[3] = rotl(state_[3], 45);
    return result;
  }

  /// Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller, one value per call).
  double normal() {
    const double u1 = 1.0 - uniform();  // (0, 1]
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  /// Normal with this mean and standard deviation, clamped to [lo, hi].
  double normal(double mean, double stddev, double lo, double hi) {
    const double v = mean + stddev * normal();
    return v < lo ? lo : (v > hi ? hi : v);
  }
  /// True with probability p.
  bool bernoulli(double p) { return uniform() < p; }
  /// Uniform integer in [0, n); n > 0.
  Index below(Index n) {
    const auto i = static_cast<Index>(uniform() * static_cast<double>(n));
    return i < n ? i : n - 1;
  }
  /// Exponential with this rate (1 / mean), rate > 0.
  double exponential(double rate) { return -std::log(1.0 - uniform()) / rate; }

private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t state_[4];
};

}  // namespace dyngraph::forecast::synthetic
