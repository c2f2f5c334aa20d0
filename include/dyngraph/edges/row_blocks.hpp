#pragma once
/// \file
/// RowBlocks: a partition of the rows 0..N-1 of one node set into consecutive blocks (the agents of one
/// (scenario, mode) pair in a batch), the input of block_fully_connected_edges.

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Block b is rows [offsets[b], offsets[b+1]). offsets has num_blocks() + 1 entries, starts at 0, never
/// decreases and ends at the number of rows; an empty block is allowed. An empty RowBlocks (no offsets) has
/// zero blocks and partitions zero rows. Batch::node_offsets<T>() has this form.
struct RowBlocks {
  std::vector<Index> offsets;

  Index num_blocks() const { return offsets.empty() ? 0 : static_cast<Index>(offsets.size()) - 1; }

  /// Consecutive blocks of the given sizes (each >= 0): offsets 0, s0, s0 + s1, ...
  static RowBlocks from_sizes(std::span<const Index> sizes) {
    RowBlocks blocks{.offsets = {0}};
    for (const Index s : sizes) blocks.offsets.push_back(blocks.offsets.back() + s);
    return blocks;
  }
};

namespace detail {

/// Throws InputError unless `blocks` partitions exactly `num_rows` rows (see RowBlocks). O(num_blocks).
inline void check_row_blocks(std::string_view builder, const RowBlocks& blocks, Index num_rows) {
  const std::vector<Index>& off = blocks.offsets;
  if (off.empty()) {
    if (num_rows == 0) return;
    argument_error(builder, "blocks.offsets", "is empty; expected at least {0, " + std::to_string(num_rows) + "}");
  }
  if (off.front() != 0) argument_error(builder, "blocks.offsets[0]", "is " + std::to_string(off.front()) + "; expected 0");
  for (std::size_t b = 1; b < off.size(); ++b) {
    if (off[b] < off[b - 1]) {
      argument_error(builder, "blocks.offsets[" + std::to_string(b) + "]",
                     "is " + std::to_string(off[b]) + ", smaller than the previous offset " +
                         std::to_string(off[b - 1]) + "; expected non-decreasing offsets");
    }
  }
  if (off.back() != num_rows) {
    argument_error(builder, "blocks.offsets[" + std::to_string(off.size() - 1) + "]",
                   "is " + std::to_string(off.back()) + "; expected the number of rows, " + std::to_string(num_rows));
  }
}

}  // namespace detail
}  // namespace dyngraph
