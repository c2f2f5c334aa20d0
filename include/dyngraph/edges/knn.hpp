#pragma once
/// \file
/// k-nearest edges: each destination receives edges from its k closest sources. Exact, brute force,
/// O(Ns * Nd); for large sets prefer radius_edges with max_neighbors = k (the k closest within a radius).

#include <string>
#include <string_view>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/edges/edge_list.hpp"

namespace dyngraph {

struct KnnOptions {
  Index k = 1;                 ///< Neighbours per destination, >= 0. Fewer sources than k: all of them.
  Metric metric = Metric::l2;
};

namespace detail {

inline EdgeList knn_impl(const Coordinates& src_coords, const Coordinates& dst_coords, const KnnOptions& options,
                         bool skip_self) {
  constexpr std::string_view builder = "knn_edges";
  if (options.k < 0) argument_error(builder, "k", "is " + std::to_string(options.k) + "; expected k >= 0");
  check_finite_coordinates(builder, "src_coords", src_coords);
  check_finite_coordinates(builder, "dst_coords", dst_coords);
  const Index ns = src_coords.rows();
  const Index nd = dst_coords.rows();
  const double* s = src_coords.data();
  const double* q = dst_coords.data();
  // The cap of EdgeListBuilder is exactly "closest k, ties by lower index"; here it is the rule, not a loss.
  EdgeListBuilder out(ns, nd, options.metric, options.k);
  for (Index d = 0; d < nd; ++d) {
    for (Index i = 0; i < ns; ++i) {
      if (skip_self && i == d) continue;
      out.add(i, distance(options.metric, s[2 * i], s[2 * i + 1], q[2 * d], q[2 * d + 1]));
    }
    out.finish_destination(d);
  }
  EdgeList list = out.take();
  list.dropped_edges = 0;
  list.capped_destinations = 0;
  return list;
}

}  // namespace detail

/// For each destination row of `dst_coords` (Nd x 2, metres), edges from its `options.k` closest rows of
/// `src_coords` (Ns x 2, metres); equal distances are broken by the lower source index. Returns a new list
/// sorted by (dst, src) with distances in metres; dropped_edges is 0 (choosing k is the rule, not a cap).
/// Throws InputError on k < 0 or a non-finite coordinate. Pure; safe to call concurrently.
inline EdgeList knn_edges(const Coordinates& src_coords, const Coordinates& dst_coords, const KnnOptions& options) {
  return detail::knn_impl(src_coords, dst_coords, options, false);
}

/// One-set case over the rows of `coords` (N x 2, metres); a node is its own neighbour (distance 0) only with
/// SelfLoops::included.
inline EdgeList knn_edges(const Coordinates& coords, const KnnOptions& options,
                          SelfLoops self_loops = SelfLoops::excluded) {
  return detail::knn_impl(coords, coords, options, self_loops == SelfLoops::excluded);
}

}  // namespace dyngraph
