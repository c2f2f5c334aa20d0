#pragma once
/// \file
/// Scene-centric normalisation. A SceneFrame maps dataset coordinates to a scene frame: translate by -origin,
/// then rotate by theta (counter-clockwise, radians): p' = R(theta) (p - origin); velocities and polylines
/// vectors rotate, yaw' = wrap(yaw + theta). inverse() is the exact inverse transform (itself a SceneFrame),
/// so predictions made in the scene frame are mapped back for metrics in the dataset frame.
///  - INTERACTION (ProgD, FJMP val/test): origin = present position of the agent nearest the centroid of the
///    present positions of all agents valid at t = 0; theta = minus its heading, so it points along +x.
///  - AV2: origin = the ego ("AV") at t = 0, theta = minus its heading.
/// Units: metres, metres per second, radians. Value types; thread-safe.

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <string>

#include <Eigen/Core>

#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/angle.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// p' = R(theta) (p - origin).
struct SceneFrame {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  ///< dataset point that becomes (0, 0), metres
  double theta = 0.0;                                ///< rotation applied after the translation, radians

  /// The frame centred at `origin` in which direction `heading` (radians) points along +x.
  static SceneFrame centred_on(const Eigen::Vector2d& origin, double heading) { return {origin, -heading}; }

  /// The inverse transform: inverse().point(point(p)) == p up to rounding.
  SceneFrame inverse() const { return {-rotate(origin, theta), -theta}; }

  /// A position (metres).
  Eigen::Vector2d point(const Eigen::Vector2d& p) const { return rotate(p - origin, theta); }
  /// A free vector (velocity, displacement): rotation only.
  Eigen::Vector2d vector(const Eigen::Vector2d& v) const { return rotate(v, theta); }
  /// A heading (radians): wrap(yaw + theta); NaN (no heading) stays NaN.
  double yaw(double y) const { return std::isnan(y) ? y : wrap_angle(y + theta); }

  /// Transforms every row of a polyline in place (N x 2, metres).
  void apply(Polyline& p) const {
    const double c = std::cos(theta), s = std::sin(theta);
    for (Index i = 0; i < p.rows(); ++i) {
      const double dx = p(i, 0) - origin.x(), dy = p(i, 1) - origin.y();
      p(i, 0) = c * dx - s * dy;
      p(i, 1) = s * dx + c * dy;
    }
  }
  /// A state: position, velocity and yaw; length and width unchanged.
  AgentState state(const AgentState& s) const {
    AgentState out = s;
    const Eigen::Vector2d p = point({s.x, s.y}), v = vector({s.vx, s.vy});
    out.x = p.x();
    out.y = p.y();
    out.vx = v.x();
    out.vy = v.y();
    out.yaw = yaw(s.yaw);
    return out;
  }
  /// A copy of the map with every centreline, bound, crosswalk edge and drivable-area polygon transformed.
  LaneMap map(const LaneMap& m) const;
  /// A copy of the scenario with every agent state (all steps) and the map (a new shared copy, if any)
  /// transformed.
  Scenario scenario(const Scenario& sc) const;

private:
  static Eigen::Vector2d rotate(const Eigen::Vector2d& v, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
  }
};

// The two copies are the long members: compiled once with dyngraph::compiled (see compiled_functions.hpp).
#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL LaneMap SceneFrame::map(const LaneMap& m) const {
  LaneMap out = m;
  for (Lane& l : out.lanes) {
    apply(l.centerline);
    apply(l.left.points);
    apply(l.right.points);
  }
  for (Crosswalk& c : out.crosswalks) {
    apply(c.edge1);
    apply(c.edge2);
  }
  for (DrivableArea& d : out.drivable_areas) apply(d.boundary);
  out.reindex();
  return out;
}
#endif

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL Scenario SceneFrame::scenario(const Scenario& sc) const {
  Scenario out = sc;
  for (Agent& a : out.agents)
    for (AgentState& s : a.states) s = state(s);
  if (sc.map) out.map = std::make_shared<const LaneMap>(map(*sc.map));
  return out;
}
#endif

/// The heading of an agent at a valid step (radians): its yaw where finite (vehicles); otherwise the direction
/// of its displacement from the previous step if that step is valid and the displacement non-zero; otherwise
/// the direction of its velocity if non-zero; otherwise 0.
DYNGRAPH_DECL double agent_heading(const Agent& a, Index step)
#if DYNGRAPH_FUNCTION_BODIES
{
  const AgentState& s = a.at(step);
  if (std::isfinite(s.yaw)) return s.yaw;
  if (step > 0 && a.is_valid(step - 1)) {
    const AgentState& p = a.at(step - 1);
    if (s.x != p.x || s.y != p.y) return std::atan2(s.y - p.y, s.x - p.x);
  }
  if (s.vx != 0.0 || s.vy != 0.0) return std::atan2(s.vy, s.vx);
  return 0.0;
}
#else
;
#endif

/// The INTERACTION scene frame (see the file comment). Ties in distance go to the first agent.
/// Throws dyngraph::Error if no agent is valid at the present step.
DYNGRAPH_DECL SceneFrame interaction_scene_frame(const Scenario& sc)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index t = sc.split.present_step();
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  Index count = 0;
  for (const Agent& a : sc.agents)
    if (a.is_valid(t)) {
      centroid += Eigen::Vector2d(a.at(t).x, a.at(t).y);
      ++count;
    }
  if (count == 0) throw Error("interaction_scene_frame: no agent of case " + sc.id + " is valid at the present step");
  centroid /= static_cast<double>(count);
  const Agent* best = nullptr;
  double best_squared = std::numeric_limits<double>::infinity();
  for (const Agent& a : sc.agents) {
    if (!a.is_valid(t)) continue;
    const double d_squared = (Eigen::Vector2d(a.at(t).x, a.at(t).y) - centroid).squaredNorm();
    if (d_squared < best_squared) {
      best_squared = d_squared;
      best = &a;
    }
  }
  return SceneFrame::centred_on({best->at(t).x, best->at(t).y}, agent_heading(*best, t));
}
#else
;
#endif

/// The AV2 scene frame: the agent with roles.is_ego (else the one with id "AV") at the present step.
/// Throws dyngraph::Error if there is no ego or it is not valid at the present step.
DYNGRAPH_DECL SceneFrame av2_scene_frame(const Scenario& sc)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Agent* ego = nullptr;
  for (const Agent& a : sc.agents)
    if (a.roles.is_ego) {
      ego = &a;
      break;
    }
  if (!ego) ego = sc.find_agent("AV");
  const Index t = sc.split.present_step();
  if (!ego || !ego->is_valid(t))
    throw Error("av2_scene_frame: scenario " + sc.id + " has no ego agent valid at the present step");
  return SceneFrame::centred_on({ego->at(t).x, ego->at(t).y}, agent_heading(*ego, t));
}
#else
;
#endif

}  // namespace dyngraph::forecast
