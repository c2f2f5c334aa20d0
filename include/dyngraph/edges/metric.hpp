#pragma once
/// \file
/// Distance metrics of the edge builders. Every distance is in metres (never squared).

#include <cmath>
#include <string_view>

namespace dyngraph {

/// The distance an edge builder measures between two points (x, y in metres).
enum class Metric {
  l2,  ///< Euclidean distance sqrt(dx^2 + dy^2), metres.
  l1,  ///< Manhattan distance |dx| + |dy|, metres (ProgD's lane->agent threshold).
};

/// "l2" or "l1".
inline std::string_view metric_name(Metric m) { return m == Metric::l2 ? "l2" : "l1"; }

/// Distance in metres between (ax, ay) and (bx, by) under `m`. Every builder, brute force or accelerated, computes
/// distances through this one function, so their results compare bit for bit.
inline double distance(Metric m, double ax, double ay, double bx, double by) {
  const double dx = bx - ax;
  const double dy = by - ay;
  if (m == Metric::l1) return std::abs(dx) + std::abs(dy);
  return std::sqrt(dx * dx + dy * dy);
}

}  // namespace dyngraph
