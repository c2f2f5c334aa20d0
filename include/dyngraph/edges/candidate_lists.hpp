#pragma once
/// \file
/// CandidateLists: one list of source indices per destination, in CSR form (offsets + indices). Input of the
/// candidate-restricted radius builder; the road-graph DFS (dyngraph/bgl/road_graph.hpp) produces them.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// List i is indices[offsets[i] .. offsets[i+1]). offsets has num_lists() + 1 entries, starts at 0, never
/// decreases and ends at indices.size(). An empty CandidateLists (no offsets) has zero lists.
struct CandidateLists {
  std::vector<Index> offsets;
  std::vector<Index> indices;

  Index num_lists() const { return offsets.empty() ? 0 : static_cast<Index>(offsets.size()) - 1; }
  /// The candidates of list i (a view into `indices`, valid while this object lives and is not modified).
  std::span<const Index> list(Index i) const {
    const auto first = static_cast<std::size_t>(offsets[static_cast<std::size_t>(i)]);
    const auto last = static_cast<std::size_t>(offsets[static_cast<std::size_t>(i) + 1]);
    return std::span<const Index>(indices).subspan(first, last - first);
  }
};

namespace detail {

/// Throws InputError unless (offsets, indices) are `num_lists` well-formed CSR lists whose entries lie in
/// [0, num_items) and are unique within each list.
inline void check_candidate_lists(std::string_view builder, std::span<const Index> offsets,
                                  std::span<const Index> indices, Index num_lists, Index num_items) {
  if (static_cast<Index>(offsets.size()) != num_lists + 1) {
    argument_error(builder, "candidate_offsets",
                   "has " + std::to_string(offsets.size()) + " entries; expected " + std::to_string(num_lists + 1) +
                       " (one per destination, plus one)");
  }
  if (offsets[0] != 0) argument_error(builder, "candidate_offsets[0]", "is " + std::to_string(offsets[0]) + "; expected 0");
  for (Index i = 0; i < num_lists; ++i) {
    if (offsets[static_cast<std::size_t>(i) + 1] < offsets[static_cast<std::size_t>(i)]) {
      argument_error(builder, "candidate_offsets[" + std::to_string(i + 1) + "]",
                     "is " + std::to_string(offsets[static_cast<std::size_t>(i) + 1]) +
                         ", smaller than the previous offset; expected non-decreasing offsets");
    }
  }
  if (offsets.back() != static_cast<Index>(indices.size())) {
    argument_error(builder, "candidate_offsets[" + std::to_string(num_lists) + "]",
                   "is " + std::to_string(offsets.back()) + "; expected the number of candidate indices, " +
                       std::to_string(indices.size()));
  }
  // Sorted lists (the DFS output) prove uniqueness by strict increase; others are checked with a marker array.
  std::vector<Index> last_seen;
  for (Index i = 0; i < num_lists; ++i) {
    const Index first = offsets[static_cast<std::size_t>(i)];
    const Index last = offsets[static_cast<std::size_t>(i) + 1];
    bool increasing = true;
    for (Index k = first; k < last; ++k) {
      const Index s = indices[static_cast<std::size_t>(k)];
      if (s < 0 || s >= num_items) {
        argument_error(builder, "candidate_indices[" + std::to_string(k) + "]",
                       "is " + std::to_string(s) + " (list " + std::to_string(i) + "); expected a source index in [0, " +
                           std::to_string(num_items) + ")");
      }
      if (k > first && s <= indices[static_cast<std::size_t>(k) - 1]) increasing = false;
    }
    if (increasing) continue;
    if (last_seen.empty()) last_seen.assign(static_cast<std::size_t>(num_items), -1);
    for (Index k = first; k < last; ++k) {
      const Index s = indices[static_cast<std::size_t>(k)];
      if (last_seen[static_cast<std::size_t>(s)] == i) {
        argument_error(builder, "candidate_indices[" + std::to_string(k) + "]",
                       "repeats source " + std::to_string(s) + " in list " + std::to_string(i) +
                           "; expected each candidate at most once per list");
      }
      last_seen[static_cast<std::size_t>(s)] = i;
    }
  }
}

}  // namespace detail
}  // namespace dyngraph
