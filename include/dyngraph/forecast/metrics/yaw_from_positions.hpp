#pragma once
/// \file
/// Yaw from predicted positions, for models that predict positions only (the heuristic of FJMP's
/// get_psirad_pred, used by the collision metrics and by submission writers):
/// - velocity per block of 6 steps, (p[hi-1] - p[lo-1]) / (dt * (hi - lo)), with p[-1] the present position;
/// - if the path length (present -> p[0] -> ... -> p[T-1]) is <= 5 m, one velocity (p[T-1] - present) / (dt * T);
/// - yaw = atan2(vy, vx);
/// - if the path length is <= 2 m, or a velocity is exactly zero, the present yaw is held.
/// FJMP writes sign(vy) * acos(vx / |v|), which is atan2 except on the negative x axis (FJMP gives 0 there,
/// this gives pi); the circle collision model is symmetric under yaw + pi, so the collision metrics agree.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>

#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast {

/// Constants of the heuristic (FJMP values by default).
struct YawHeuristicOptions {
  Index block_steps = 6;           ///< steps per velocity block
  double single_velocity_path = 5; ///< metres: at or below, one velocity for the whole horizon
  double hold_yaw_path = 2;        ///< metres: at or below, the present yaw is held
};

/// Writes the T yaw values of one predicted path into `yaw_out` (assigns; resized to T).
/// `path`: T x 2 metres; `present_x, present_y`: position at the present step; `present_yaw`: radians (used when
/// the path is short; if it is NaN, 0 is used); `dt`: seconds per step.
template <class PathDerived>
void yaw_from_positions(const Eigen::MatrixBase<PathDerived>& path, double present_x, double present_y,
                        double present_yaw, double dt, Eigen::VectorXd& yaw_out, const YawHeuristicOptions& options = {}) {
  const Index T = path.rows();
  yaw_out.resize(T);
  const double held = std::isnan(present_yaw) ? 0.0 : present_yaw;
  double length = 0;
  double px = present_x, py = present_y;
  for (Index t = 0; t < T; ++t) {
    length += std::hypot(path(t, 0) - px, path(t, 1) - py);
    px = path(t, 0);
    py = path(t, 1);
  }
  if (T == 0) return;
  if (length <= options.hold_yaw_path) {
    yaw_out.setConstant(held);
    return;
  }
  if (length <= options.single_velocity_path) {
    const double vx = path(T - 1, 0) - present_x, vy = path(T - 1, 1) - present_y;
    yaw_out.setConstant(vx == 0.0 && vy == 0.0 ? held : std::atan2(vy, vx));
    return;
  }
  const Index block = std::max<Index>(1, options.block_steps);
  for (Index lo = 0; lo < T; lo += block) {
    const Index hi = std::min(T, lo + block);
    const double x0 = lo == 0 ? present_x : path(lo - 1, 0);
    const double y0 = lo == 0 ? present_y : path(lo - 1, 1);
    const double vx = (path(hi - 1, 0) - x0) / (dt * static_cast<double>(hi - lo));
    const double vy = (path(hi - 1, 1) - y0) / (dt * static_cast<double>(hi - lo));
    const double value = vx == 0.0 && vy == 0.0 ? held : std::atan2(vy, vx);
    for (Index t = lo; t < hi; ++t) yaw_out[t] = value;
  }
}

/// Fills `prediction.yaw` (assigns, K*N*T values) from its positions with the heuristic above, using each
/// agent's present position and yaw from `scenario` (an agent without a yaw, e.g. a pedestrian, holds the
/// direction of its present velocity, or 0). Requires a prediction valid for `scenario`.
DYNGRAPH_DECL void fill_yaw_from_positions(Prediction& prediction, const Scenario& scenario,
                                    const YawHeuristicOptions& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index present = scenario.split.present_step();
  prediction.yaw.resize(prediction.positions.rows());
  Eigen::VectorXd path_yaw;
  for (Index n = 0; n < prediction.num_agents(); ++n) {
    const AgentState& s = scenario.agents[static_cast<std::size_t>(prediction.agents[static_cast<std::size_t>(n)])].at(present);
    double yaw = s.yaw;
    if (std::isnan(yaw)) yaw = (s.vx == 0.0 && s.vy == 0.0) ? 0.0 : std::atan2(s.vy, s.vx);
    for (Index k = 0; k < prediction.num_modes; ++k) {
      yaw_from_positions(prediction.trajectory(k, n), s.x, s.y, yaw, scenario.split.dt, path_yaw, options);
      prediction.yaw.segment(prediction.row(k, n, 0), prediction.num_steps) = path_yaw;
    }
  }
}
#else
;
#endif

}  // namespace dyngraph::forecast
