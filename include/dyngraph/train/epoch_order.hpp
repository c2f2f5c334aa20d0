#pragma once
/// \file
/// The order in which an epoch visits the samples: a Fisher-Yates shuffle of 0..n-1 driven by a 64-bit
/// mt19937 seeded from (seed, epoch). Written out (not std::shuffle, whose algorithm the standard leaves open),
/// so an order depends only on its inputs: a resumed run recomputes the order of the epoch it stopped in
/// instead of storing generator state. Pure function, thread-safe.

#include <cstdint>
#include <numeric>
#include <random>
#include <vector>

#include "dyngraph/util/types.hpp"

namespace dyngraph::train {

/// SplitMix64 finaliser: a well-mixed 64-bit value from two inputs (seeds of epochs and batch slots).
inline std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a + 0x9E3779B97F4A7C15ull * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// The permutation of 0..n-1 that epoch `epoch` (0-based) of a run with `seed` visits.
inline std::vector<Index> epoch_order(std::uint64_t seed, std::int64_t epoch, Index n) {
  std::vector<Index> order(static_cast<std::size_t>(n));
  std::iota(order.begin(), order.end(), Index{0});
  std::mt19937_64 rng(mix_seed(seed, static_cast<std::uint64_t>(epoch)));
  for (Index i = n - 1; i > 0; --i) {
    const auto j = static_cast<Index>(rng() % static_cast<std::uint64_t>(i + 1));
    std::swap(order[static_cast<std::size_t>(i)], order[static_cast<std::size_t>(j)]);
  }
  return order;
}

}  // namespace dyngraph::train
