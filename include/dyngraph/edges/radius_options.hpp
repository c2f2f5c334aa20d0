#pragma once
/// \file
/// RadiusOptions: the settings shared by the radius builders (brute force, grid, candidate-restricted), and the
/// boundary rule they all apply through within_radius.

#include <optional>

#include "dyngraph/edges/metric.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Whether a point exactly on the radius is a neighbour.
enum class Boundary {
  inclusive,  ///< distance <= radius (the default)
  strict,     ///< distance < radius (ProgD's d < eps); a radius of 0 then gives no edges
};

/// An edge src -> dst exists iff distance(src, dst) is within `radius` under `boundary`, the distance computed
/// in metres under `metric`.
struct RadiusOptions {
  double radius = 0.0;                  ///< Metres, finite, >= 0. Not squared, for either metric.
  Metric metric = Metric::l2;
  /// None (the default): every source within the radius is kept. k: each destination keeps its k closest
  /// sources (ties: lower source index); the others are counted in EdgeList::dropped_edges.
  std::optional<Index> max_neighbors = std::nullopt;
  Boundary boundary = Boundary::inclusive;
};

/// The boundary rule of every radius builder: distance_m <= radius_m (inclusive) or < radius_m (strict).
inline bool within_radius(double distance_m, double radius_m, Boundary boundary) {
  return boundary == Boundary::strict ? distance_m < radius_m : distance_m <= radius_m;
}

}  // namespace dyngraph
