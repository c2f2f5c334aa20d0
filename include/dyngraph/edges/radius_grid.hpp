#pragma once
/// \file
/// Accelerated radius edges over a UniformGrid with cells about one radius wide: each destination visits only
/// the sources of the cells its radius box meets. Results are identical to radius_edges_brute_force (same
/// distance function, same boundary rule, same order, same cap), in expected O(Ns + Nd + E) at bounded density.

#include <cmath>
#include <string_view>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/edges/radius_options.hpp"
#include "dyngraph/edges/uniform_grid.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph {

namespace detail {

// Queries `grid` (built over the sources, any cell size) for every destination. Arguments already checked.
DYNGRAPH_DECL EdgeList radius_grid_query(const UniformGrid& grid, const Coordinates& dst_coords, const RadiusOptions& options,
                                  bool skip_self)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double r = options.radius;
  const Metric metric = options.metric;
  const Index nd = dst_coords.rows();
  const double* q = dst_coords.data();
  EdgeListBuilder out(grid.size(), nd, metric, options.max_neighbors);
  for (Index d = 0; d < nd; ++d) {
    const double qx = q[2 * d];
    const double qy = q[2 * d + 1];
    // Both metrics' balls lie inside the square of half-side r. The pad covers the rounding of qx - r and of
    // the distance itself, so the box never misses a source the exact test accepts.
    const double half = r + 1e-9 * (std::abs(qx) + std::abs(qy) + r);
    grid.for_each_in_box(qx - half, qy - half, qx + half, qy + half, [&](Index i, double x, double y) {
      if (skip_self && i == d) return;
      const double dist = distance(metric, x, y, qx, qy);
      if (within_radius(dist, r, options.boundary)) out.add(i, dist);
    });
    out.finish_destination(d);
  }
  return out.take();
}
#else
;
#endif

inline EdgeList radius_grid_impl(std::string_view builder, const Coordinates& src_coords,
                                 const Coordinates& dst_coords, const RadiusOptions& options, bool skip_self) {
  check_length(builder, "radius", options.radius);
  check_max_neighbors(builder, options.max_neighbors);
  check_finite_coordinates(builder, "src_coords", src_coords);
  check_finite_coordinates(builder, "dst_coords", dst_coords);
  return radius_grid_query(UniformGrid(src_coords, options.radius), dst_coords, options, skip_self);
}

}  // namespace detail

/// Edges src -> dst for every source row of `src_coords` (Ns x 2, metres) within `options.radius` of a
/// destination row of `dst_coords` (Nd x 2, metres); boundary rule and cap as in RadiusOptions. Returns a new
/// list sorted by (dst, src), equal to radius_edges_brute_force. Throws InputError like the brute force.
/// Pure function; safe to call concurrently.
inline EdgeList radius_edges(const Coordinates& src_coords, const Coordinates& dst_coords,
                             const RadiusOptions& options) {
  return detail::radius_grid_impl("radius_edges", src_coords, dst_coords, options, false);
}

/// The same with a prebuilt grid over the sources (row i of the grid's points is source i): reuse one grid
/// across calls while the sources do not move (lane nodes of a scenario, queried once per snapshot). Any cell
/// size gives the same result; about one radius is fastest. The grid must outlive the call only.
inline EdgeList radius_edges(const UniformGrid& sources, const Coordinates& dst_coords, const RadiusOptions& options) {
  constexpr std::string_view builder = "radius_edges";
  detail::check_length(builder, "radius", options.radius);
  detail::check_max_neighbors(builder, options.max_neighbors);
  detail::check_finite_coordinates(builder, "dst_coords", dst_coords);
  return detail::radius_grid_query(sources, dst_coords, options, false);
}

/// One-set case: edges between the rows of `coords` (N x 2, metres); the edge d -> d only with
/// SelfLoops::included (distance 0).
inline EdgeList radius_edges(const Coordinates& coords, const RadiusOptions& options,
                             SelfLoops self_loops = SelfLoops::excluded) {
  return detail::radius_grid_impl("radius_edges", coords, coords, options, self_loops == SelfLoops::excluded);
}

}  // namespace dyngraph
