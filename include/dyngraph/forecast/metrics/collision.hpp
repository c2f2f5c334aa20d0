#pragma once
/// \file
/// The INTERACTION circle collision model: a vehicle box (centre, yaw, length, width) becomes 2, 3 or 5 circle
/// centres on its heading axis, and two vehicles collide when any pair of their centres is closer than
/// (w1 + w2) / sqrt(3.8). Metres and radians. Pure functions, thread safe.

#include "dyngraph/util/compiled_functions.hpp"
#include <array>
#include <cmath>

namespace dyngraph::forecast {

/// A vehicle pose and footprint at one instant. Metres, radians.
struct VehiclePose {
  double x = 0, y = 0, yaw = 0;
  double length = 0, width = 0;
};

/// Up to 5 circle centres of one vehicle; `count` of `centres` are used.
struct CircleCentres {
  std::array<std::array<double, 2>, 5> centres{};
  int count = 0;
};

/// Circle centres along the heading with d = (length - width) / 2: at +-d when length < 4 m; at 0 and +-d when
/// 4 <= length < 8 m; at 0, +-d and +-d/2 when length >= 8 m.
DYNGRAPH_DECL CircleCentres circle_centres(const VehiclePose& v)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double d = (v.length - v.width) / 2.0;
  const double c = std::cos(v.yaw), s = std::sin(v.yaw);
  CircleCentres out;
  auto add = [&](double offset) { out.centres[static_cast<std::size_t>(out.count++)] = {v.x + offset * c, v.y + offset * s}; };
  if (v.length >= 4.0) add(0.0);
  add(-d);
  add(d);
  if (v.length >= 8.0) {
    add(-d / 2.0);
    add(d / 2.0);
  }
  return out;
}
#else
;
#endif

/// Centre distance (metres) below which two vehicles of widths w1, w2 collide: (w1 + w2) / sqrt(3.8).
/// Two 1.8 m wide cars: 1.846760 m.
inline double collision_threshold(double width1, double width2) { return (width1 + width2) / std::sqrt(3.8); }

/// True if the two vehicles collide: some pair of circle centres is strictly closer than collision_threshold.
DYNGRAPH_DECL bool vehicles_collide(const VehiclePose& a, const VehiclePose& b)
#if DYNGRAPH_FUNCTION_BODIES
{
  const CircleCentres ca = circle_centres(a), cb = circle_centres(b);
  const double thr = collision_threshold(a.width, b.width);
  const double thr_squared = thr * thr;
  for (int i = 0; i < ca.count; ++i)
    for (int j = 0; j < cb.count; ++j) {
      const double dx = ca.centres[static_cast<std::size_t>(i)][0] - cb.centres[static_cast<std::size_t>(j)][0];
      const double dy = ca.centres[static_cast<std::size_t>(i)][1] - cb.centres[static_cast<std::size_t>(j)][1];
      if (dx * dx + dy * dy < thr_squared) return true;
    }
  return false;
}
#else
;
#endif

}  // namespace dyngraph::forecast
