#pragma once
/// \file
/// Miss rules of the two benchmarks. INTERACTION: the final-step error, in the ground-truth yaw frame, misses
/// if |lateral| > 1 m or |longitudinal| > a speed-dependent threshold. Argoverse 2: the final-step L2 error
/// exceeds 2 m. Pure functions, thread safe.

#include <cmath>

namespace dyngraph::forecast {

/// INTERACTION lateral miss threshold, metres.
inline constexpr double kInteractionLateralMissThreshold = 1.0;
/// Argoverse 2 miss threshold on the final-step error, metres.
inline constexpr double kAv2MissThreshold = 2.0;

/// INTERACTION longitudinal miss threshold (metres) for a ground-truth speed (m/s) at the final step:
/// 1 below 1.4 m/s, 2 above 11 m/s, and 1 + (v - 1.4) / (11 - 1.4) in between (continuous at both ends;
/// the multi-agent README's `(v - 11)` denominator is a typo, see docs/metrics.md).
inline double longitudinal_miss_threshold(double speed) {
  if (speed < 1.4) return 1.0;
  if (speed > 11.0) return 2.0;
  return 1.0 + (speed - 1.4) / (11.0 - 1.4);
}

/// Error of a predicted final position against the ground truth, split into the ground-truth heading frame:
/// `longitudinal` along (cos yaw, sin yaw), `lateral` along (-sin yaw, cos yaw). Metres, signed.
struct HeadingFrameError {
  double longitudinal = 0;
  double lateral = 0;
};

inline HeadingFrameError heading_frame_error(double pred_x, double pred_y, double gt_x, double gt_y, double gt_yaw) {
  const double ex = pred_x - gt_x, ey = pred_y - gt_y;
  const double c = std::cos(gt_yaw), s = std::sin(gt_yaw);
  return {ex * c + ey * s, -ex * s + ey * c};
}

/// The INTERACTION miss rule for one agent: true if |lateral| > 1 m or |longitudinal| >
/// longitudinal_miss_threshold(gt_speed). gt_yaw in radians, gt_speed in m/s, both at the final step.
inline bool interaction_miss(double pred_x, double pred_y, double gt_x, double gt_y, double gt_yaw, double gt_speed) {
  const HeadingFrameError e = heading_frame_error(pred_x, pred_y, gt_x, gt_y, gt_yaw);
  return std::abs(e.lateral) > kInteractionLateralMissThreshold ||
         std::abs(e.longitudinal) > longitudinal_miss_threshold(gt_speed);
}

}  // namespace dyngraph::forecast
