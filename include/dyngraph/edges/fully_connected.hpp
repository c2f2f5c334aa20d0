#pragma once
/// \file
/// Fully connected edges over a subset of one node set (ProgD's agent->agent edges over the interesting agents).

#include <algorithm>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"

namespace dyngraph {

/// Every edge s -> d with s, d in `subset` (row indices of `coords`, N x 2, metres; any order, each at most
/// once), s != d unless SelfLoops::included. num_src = num_dst = N; distances in metres under `metric`.
/// Returns a new list sorted by (dst, src): |subset|^2 - |subset| edges (|subset|^2 with self loops).
/// Throws InputError on an index outside [0, N), a repeated index, or a non-finite coordinate of a member.
inline EdgeList fully_connected_edges(const Coordinates& coords, std::span<const Index> subset,
                                      SelfLoops self_loops = SelfLoops::excluded, Metric metric = Metric::l2) {
  constexpr std::string_view builder = "fully_connected_edges";
  const Index n = coords.rows();
  std::vector<Index> members(subset.begin(), subset.end());
  for (std::size_t k = 0; k < members.size(); ++k) {
    if (members[k] < 0 || members[k] >= n) {
      detail::argument_error(builder, "subset[" + std::to_string(k) + "]",
                             "is " + std::to_string(members[k]) + "; expected a node index in [0, " + std::to_string(n) + ")");
    }
  }
  std::sort(members.begin(), members.end());
  const auto repeat = std::adjacent_find(members.begin(), members.end());
  if (repeat != members.end()) {
    detail::argument_error(builder, "subset", "lists node " + std::to_string(*repeat) + " twice; expected unique indices");
  }
  const double* p = coords.data();
  for (const Index m : members) {
    if (!std::isfinite(p[2 * m]) || !std::isfinite(p[2 * m + 1])) {
      detail::argument_error(builder, "coords row " + std::to_string(m),
                             "is (" + std::to_string(p[2 * m]) + ", " + std::to_string(p[2 * m + 1]) +
                                 "); expected finite coordinates in metres");
    }
  }
  detail::EdgeListBuilder out(n, n, metric, std::nullopt);
  for (const Index d : members) {
    for (const Index s : members) {
      if (s == d && self_loops == SelfLoops::excluded) continue;
      out.add(s, distance(metric, p[2 * s], p[2 * s + 1], p[2 * d], p[2 * d + 1]));
    }
    out.finish_destination(d);
  }
  return out.take();
}

}  // namespace dyngraph
