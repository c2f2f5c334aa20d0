#pragma once
/// \file
/// Brute-force radius edges: every (source, destination) pair is tested. O(num_src * num_dst); the reference
/// the accelerated builders are tested against.

#include <string_view>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/edges/radius_options.hpp"

namespace dyngraph {

namespace detail {

inline EdgeList radius_brute_force_impl(std::string_view builder, const Coordinates& src_coords,
                                        const Coordinates& dst_coords, const RadiusOptions& options,
                                        bool skip_self) {
  check_length(builder, "radius", options.radius);
  check_max_neighbors(builder, options.max_neighbors);
  check_finite_coordinates(builder, "src_coords", src_coords);
  check_finite_coordinates(builder, "dst_coords", dst_coords);
  const Index ns = src_coords.rows();
  const Index nd = dst_coords.rows();
  const double* s = src_coords.data();
  const double* q = dst_coords.data();
  EdgeListBuilder out(ns, nd, options.metric, options.max_neighbors);
  for (Index d = 0; d < nd; ++d) {
    const double qx = q[2 * d];
    const double qy = q[2 * d + 1];
    for (Index i = 0; i < ns; ++i) {
      if (skip_self && i == d) continue;
      const double dist = distance(options.metric, s[2 * i], s[2 * i + 1], qx, qy);
      if (within_radius(dist, options.radius, options.boundary)) out.add(i, dist);
    }
    out.finish_destination(d);
  }
  return out.take();
}

}  // namespace detail

/// Edges src -> dst for every source row of `src_coords` (Ns x 2, metres) within `options.radius` of a
/// destination row of `dst_coords` (Nd x 2, metres); boundary rule and cap as in RadiusOptions. Returns a new
/// list sorted by (dst, src).
/// Throws InputError on a non-finite coordinate, a negative or non-finite radius, or a negative cap.
/// Pure function; safe to call concurrently.
inline EdgeList radius_edges_brute_force(const Coordinates& src_coords, const Coordinates& dst_coords,
                                         const RadiusOptions& options) {
  return detail::radius_brute_force_impl("radius_edges_brute_force", src_coords, dst_coords, options, false);
}

/// One-set case: edges between the rows of `coords` (N x 2, metres), the edge d -> d only with
/// SelfLoops::included (its distance is 0).
inline EdgeList radius_edges_brute_force(const Coordinates& coords, const RadiusOptions& options,
                                         SelfLoops self_loops = SelfLoops::excluded) {
  return detail::radius_brute_force_impl("radius_edges_brute_force", coords, coords, options,
                                         self_loops == SelfLoops::excluded);
}

}  // namespace dyngraph
