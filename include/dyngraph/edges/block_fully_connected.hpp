#pragma once
/// \file
/// Fully connected edges inside each block of rows, never across blocks (ProgD's agent->agent edges: every
/// ordered pair of the agents of one (scenario, mode) block of a batch), optionally only within a radius.

#include <optional>
#include <string_view>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/edges/radius_options.hpp"
#include "dyngraph/edges/row_blocks.hpp"

namespace dyngraph {

/// Every edge s -> d with s and d in the same block of `blocks` (rows of `coords`, N x 2, metres), s != d
/// unless SelfLoops::included, and, when `radius_m` is given, distance(s, d) <= *radius_m (inclusive, under
/// `metric`). num_src = num_dst = N; distances in metres under `metric`. Returns a new list sorted by
/// (dst, src): sum over blocks of n_b^2 - n_b edges without a radius (n_b^2 with self loops).
/// Throws InputError if `blocks` does not partition the N rows, on a non-finite coordinate, or on a negative
/// or non-finite radius. O(sum of n_b^2). Pure; safe to call concurrently.
inline EdgeList block_fully_connected_edges(const Coordinates& coords, const RowBlocks& blocks,
                                            std::optional<double> radius_m = std::nullopt,
                                            SelfLoops self_loops = SelfLoops::excluded, Metric metric = Metric::l2) {
  constexpr std::string_view builder = "block_fully_connected_edges";
  const Index n = coords.rows();
  detail::check_row_blocks(builder, blocks, n);
  if (radius_m) detail::check_length(builder, "radius_m", *radius_m);
  detail::check_finite_coordinates(builder, "coords", coords);
  const double* p = coords.data();
  detail::EdgeListBuilder out(n, n, metric, std::nullopt);
  for (Index b = 0; b < blocks.num_blocks(); ++b) {
    const Index first = blocks.offsets[static_cast<std::size_t>(b)];
    const Index last = blocks.offsets[static_cast<std::size_t>(b) + 1];
    for (Index d = first; d < last; ++d) {
      for (Index s = first; s < last; ++s) {
        if (s == d && self_loops == SelfLoops::excluded) continue;
        const double dist = distance(metric, p[2 * s], p[2 * s + 1], p[2 * d], p[2 * d + 1]);
        if (!radius_m || within_radius(dist, *radius_m, Boundary::inclusive)) out.add(s, dist);
      }
      out.finish_destination(d);
    }
  }
  return out.take();
}

}  // namespace dyngraph
