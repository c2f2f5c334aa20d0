#pragma once
/// \file
/// Angles in radians.

#include <cmath>
#include <numbers>

namespace dyngraph {

/// `a` (radians) wrapped to (-pi, pi]. NaN and infinities are returned unchanged.
inline double wrap_angle(double a) {
  if (!std::isfinite(a)) return a;
  double w = std::remainder(a, 2 * std::numbers::pi);  // [-pi, pi]
  if (w <= -std::numbers::pi) w += 2 * std::numbers::pi;
  return w;
}

}  // namespace dyngraph
