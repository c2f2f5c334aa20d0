#pragma once
/// \file
/// RadiusOptions: the settings shared by the radius builders (brute force, grid, candidate-restricted).

#include <optional>

#include "dyngraph/edges/metric.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Boundary rule: an edge src -> dst exists iff distance(src, dst) <= radius, the distance computed in metres
/// under `metric` (a point exactly on the radius is included).
struct RadiusOptions {
  double radius = 0.0;                  ///< Metres, finite, >= 0. Not squared, for either metric.
  Metric metric = Metric::l2;
  /// None (the default): every source within the radius is kept. k: each destination keeps its k closest
  /// sources (ties: lower source index); the others are counted in EdgeList::dropped_edges.
  std::optional<Index> max_neighbors = std::nullopt;
};

}  // namespace dyngraph
