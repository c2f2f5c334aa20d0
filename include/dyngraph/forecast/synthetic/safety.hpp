#pragma once
/// \file
/// The INTERACTION collision model as the simulator enforces it (domain: INTERPRET calculate_collision.py):
/// a vehicle box (centre, yaw, length l, width w) becomes 2, 3 or 5 circle centres along its heading, spaced by
/// d = (l - w) / 2 (l < 4: +-d; 4 <= l < 8: 0, +-d; l >= 8: 0, +-d, +-d/2), and two vehicles collide when some
/// pair of centres is closer than (w1 + w2) / sqrt(3.8). Pedestrians and cyclists (no box) are points that must
/// keep `kWalkerClearance` from every circle centre beyond w / sqrt(3.8). Pure functions.

#include "dyngraph/util/compiled_functions.hpp"
#include <cmath>

namespace dyngraph::forecast::synthetic {

/// A pose with a box: centre (metres), yaw (radians), length and width (metres).
struct BoxPose {
  double x = 0, y = 0, yaw = 0, length = 4.5, width = 1.8;
};

/// Writes the circle centres of a box into cx, cy (room for 5); returns how many (2, 3 or 5).
DYNGRAPH_DECL int circle_centres(const BoxPose& b, double* cx, double* cy)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double d = (b.length - b.width) / 2;
  const double c = std::cos(b.yaw), s = std::sin(b.yaw);
  double offsets[5];
  int n = 0;
  if (b.length < 4.0) {
    offsets[n++] = -d;
    offsets[n++] = d;
  } else {
    offsets[n++] = 0.0;
    offsets[n++] = -d;
    offsets[n++] = d;
    if (b.length >= 8.0) {
      offsets[n++] = -d / 2;
      offsets[n++] = d / 2;
    }
  }
  for (int i = 0; i < n; ++i) {
    cx[i] = b.x + offsets[i] * c;
    cy[i] = b.y + offsets[i] * s;
  }
  return n;
}
#else
;
#endif

/// Distance between vehicle circle centres below which two vehicles collide: (w1 + w2) / sqrt(3.8).
inline double collision_threshold(double width1, double width2) { return (width1 + width2) / std::sqrt(3.8); }

/// True when the two boxes are within the collision threshold plus `margin` metres under the circle model.
DYNGRAPH_DECL bool boxes_conflict(const BoxPose& a, const BoxPose& b, double margin)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double reach = (a.length + b.length) / 2 + margin + 1.0;
  const double dx = a.x - b.x, dy = a.y - b.y;
  if (dx * dx + dy * dy > reach * reach) return false;
  double ax[5], ay[5], bx[5], by[5];
  const int na = circle_centres(a, ax, ay), nb = circle_centres(b, bx, by);
  const double thr = collision_threshold(a.width, b.width) + margin;
  const double thr_squared = thr * thr;
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) {
      const double ex = ax[i] - bx[j], ey = ay[i] - by[j];
      if (ex * ex + ey * ey < thr_squared) return true;
    }
  return false;
}
#else
;
#endif

/// Clearance a pedestrian or cyclist keeps from a vehicle's circles beyond the vehicle's half-threshold, metres.
inline constexpr double kWalkerClearance = 0.6;

/// True when the point (px, py) is too close to the box.
DYNGRAPH_DECL bool walker_conflict(const BoxPose& b, double px, double py)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double reach = b.length / 2 + 2.0;
  const double dx = b.x - px, dy = b.y - py;
  if (dx * dx + dy * dy > reach * reach) return false;
  double cx[5], cy[5];
  const int n = circle_centres(b, cx, cy);
  const double thr = b.width / std::sqrt(3.8) + kWalkerClearance;
  for (int i = 0; i < n; ++i) {
    const double ex = cx[i] - px, ey = cy[i] - py;
    if (ex * ex + ey * ey < thr * thr) return true;
  }
  return false;
}
#else
;
#endif

}  // namespace dyngraph::forecast::synthetic
