#pragma once
/// \file
/// A scenario figure in the style of the ProgD paper's qualitative results: lane centrelines (dashed) and bounds,
/// every agent's box at t = 0 in grey, observed history in orange, the ground-truth future in navy, and the K
/// joint modes of a prediction in one colour per mode (dashed) with an 'x' at each end point.
///
/// Element classes (for tests and style sheets): `lane-centerline`, `lane-bound`, `agent-box` (one per agent
/// observed at the present step), `history` (agents with >= 2 observed points), `ground-truth` (focus agents
/// with future ground truth), `prediction mode-k` and `endpoint mode-k` (one each per drawn mode and predicted
/// agent). Focus agents are the prediction's agents, or default_prediction_targets() without a prediction; the
/// view frames them (present, history, future, predictions) plus a margin. The returned figure owns its text and
/// keeps no reference to the scenario; drawing is a pure function (thread safe).

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dyngraph/forecast/baselines/predictor.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/plot/svg_canvas.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::plot {

struct ScenarioFigureOptions {
  double width_px = 1000, height_px = 800;
  bool fit_height = true;   ///< shrink the height to the view's aspect ratio (at least 300 px)
  double margin_m = 12;     ///< free space around the focus agents, metres
  Index max_modes = 6;      ///< draw modes 0..max_modes-1 (the paper shows 3)
  bool draw_lanes = true;
  std::string title;        ///< default: "<location> case <id>"
};

/// Footprint (length, width; metres) drawn for agents without a box: FJMP's AV2 averages by type (vehicle 4 x 2,
/// bus 12 x 2.5, motorcyclist and cyclist 2 x 0.7) and 0.7 x 0.7 for everything else.
struct Footprint {
  double length, width;
};
DYNGRAPH_DECL Footprint default_footprint(AgentType t)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (t) {
    case AgentType::Car:
    case AgentType::Vehicle: return {4.0, 2.0};
    case AgentType::Bus: return {12.0, 2.5};
    case AgentType::Motorcyclist:
    case AgentType::Cyclist: return {2.0, 0.7};
    default: return {0.7, 0.7};
  }
}
#else
;
#endif

namespace detail {

inline bool crossable(LaneMark m) {
  return m == LaneMark::Virtual || m == LaneMark::Dashed || m == LaneMark::DoubleDashed || m == LaneMark::None;
}

/// Lane centrelines and bounds that meet `view`.
inline void draw_lanes(SvgPanel& panel, const LaneMap& map, const WorldBox& view) {
  for (const Lane& lane : map.lanes) {
    WorldBox b;
    for (Index i = 0; i < lane.centerline.rows(); ++i) b.add(lane.centerline(i, 0), lane.centerline(i, 1));
    for (const LaneBoundary* bound : {&lane.left, &lane.right})
      for (Index i = 0; i < bound->points.rows(); ++i) b.add(bound->points(i, 0), bound->points(i, 1));
    if (!b.intersects(view)) continue;
    for (const LaneBoundary* bound : {&lane.left, &lane.right}) {
      const bool border = bound->mark == LaneMark::RoadBorder;
      panel.polyline(bound->points,
                     {border ? "#505050" : "#8a8a8a", border ? 2.0 : 1.2, crossable(bound->mark) ? "6 5" : ""},
                     "lane-bound");
    }
    panel.polyline(lane.centerline, {kLaneColor, 0.8, "2 4"}, "lane-centerline");
  }
}

/// The 4 corners of an agent's box in state `s`: its own box, else default_footprint(type) along its yaw (or
/// its velocity when it has no yaw).
inline Coordinates box_corners(const AgentState& s, AgentType type) {
  const bool boxed = s.length > 0 && s.width > 0;
  const Footprint f = default_footprint(type);
  const double l = boxed ? s.length : f.length, w = boxed ? s.width : f.width;
  const double yaw = std::isfinite(s.yaw) ? s.yaw : std::atan2(s.vy, s.vx);
  const double c = std::cos(yaw), sn = std::sin(yaw);
  Coordinates out(4, 2);
  const double corners[4][2] = {{l / 2, w / 2}, {-l / 2, w / 2}, {-l / 2, -w / 2}, {l / 2, -w / 2}};
  for (int i = 0; i < 4; ++i) {
    out(i, 0) = s.x + corners[i][0] * c - corners[i][1] * sn;
    out(i, 1) = s.y + corners[i][0] * sn + corners[i][1] * c;
  }
  return out;
}

/// Rows of the valid states of `agent` in [from, to] (inclusive), N x 2.
inline Coordinates valid_positions(const Agent& agent, Index from, Index to) {
  Coordinates out(std::max<Index>(0, to - from + 1), 2);
  Index n = 0;
  for (Index s = from; s <= to; ++s)
    if (agent.is_valid(s)) {
      out(n, 0) = agent.at(s).x;
      out(n, 1) = agent.at(s).y;
      ++n;
    }
  out.conservativeResize(n, 2);
  return out;
}

}  // namespace detail

/// Draws `scenario` (and `prediction`, if not null; it must be valid for the scenario) into a new figure.
DYNGRAPH_DECL SvgFigure scenario_figure(const Scenario& scenario, const Prediction* prediction,
                                 const ScenarioFigureOptions& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  if (prediction) prediction->validate(&scenario);
  const Index present = scenario.split.present_step(), last = scenario.num_steps() - 1;
  const std::vector<Index> focus = prediction ? prediction->agents : default_prediction_targets(scenario);
  const Index modes = prediction ? std::min(prediction->num_modes, options.max_modes) : 0;

  WorldBox view;
  for (Index a : focus) {
    const Agent& agent = scenario.agents[static_cast<std::size_t>(a)];
    for (Index s = 0; s <= last; ++s)
      if (agent.is_valid(s)) view.add(agent.at(s).x, agent.at(s).y);
  }
  if (prediction)
    for (Index r = 0; r < prediction->positions.rows(); ++r)
      if (r / (prediction->num_agents() * prediction->num_steps) < modes)
        view.add(prediction->positions(r, 0), prediction->positions(r, 1));
  if (view.empty() && scenario.map)
    for (const Lane& lane : scenario.map->lanes)
      for (Index i = 0; i < lane.centerline.rows(); ++i) view.add(lane.centerline(i, 0), lane.centerline(i, 1));
  view = view.padded(options.margin_m);
  double height = options.height_px;
  if (options.fit_height)
    height = std::clamp(options.width_px * (view.max_y - view.min_y) / (view.max_x - view.min_x), 300.0, options.height_px);

  SvgFigure fig(options.width_px, height);
  SvgPanel& panel = fig.add_panel(0, 0, options.width_px, height, view);
  if (options.draw_lanes && scenario.map) detail::draw_lanes(panel, *scenario.map, view);

  for (const Agent& agent : scenario.agents) {
    if (agent.is_valid(present))
      panel.polygon(detail::box_corners(agent.at(present), agent.type), kAgentBoxColor, {"#606060", 0.8}, "agent-box", 0.85);
    const Coordinates history = detail::valid_positions(agent, 0, present);
    panel.polyline(history, {kHistoryColor, 2.2}, "history");
  }
  for (Index a : focus) {
    const Agent& agent = scenario.agents[static_cast<std::size_t>(a)];
    panel.polyline(detail::valid_positions(agent, present, last), {kGroundTruthColor, 3.0}, "ground-truth");
  }
  for (Index k = 0; k < modes; ++k) {
    const std::string cls = "mode-" + std::to_string(k);
    for (Index n = 0; n < prediction->num_agents(); ++n) {
      const Agent& agent = scenario.agents[static_cast<std::size_t>(prediction->agents[static_cast<std::size_t>(n)])];
      Coordinates path(prediction->num_steps + 1, 2);
      Index from = 1;
      if (agent.is_valid(present)) {
        path(0, 0) = agent.at(present).x;
        path(0, 1) = agent.at(present).y;
        from = 0;
      }
      path.bottomRows(prediction->num_steps) = prediction->trajectory(k, n);
      panel.polyline(path.bottomRows(path.rows() - from), {mode_color(k), 1.8, "5 3"}, "prediction " + cls);
      panel.cross(prediction->x(k, n, prediction->num_steps - 1), prediction->y(k, n, prediction->num_steps - 1), 5,
                  mode_color(k), 2.0, "endpoint " + cls);
    }
  }

  const std::string title =
      options.title.empty() ? (scenario.location.empty() ? "" : scenario.location + " ") + "case " + scenario.id
                            : options.title;
  const double legend_width = std::max({230.0, 20 + 8.5 * static_cast<double>(title.size()), 12 + 110.0 * static_cast<double>(modes)});
  panel.overlay_rect(4, 4, legend_width, modes > 0 ? 62 : 44, "#ffffff", 0.85);
  panel.overlay_label(12, 22, title, 15);
  panel.overlay_label(12, 42, "history", 12, kHistoryColor);
  panel.overlay_label(72, 42, "ground truth", 12, kGroundTruthColor);
  for (Index k = 0; k < modes; ++k) {
    char p[64];
    std::snprintf(p, sizeof p, "mode %lld (p=%.2f)", static_cast<long long>(k + 1), prediction->probabilities[k]);
    panel.overlay_label(12 + 110.0 * static_cast<double>(k), 60, p, 12, mode_color(k));
  }
  char scale[64];
  std::snprintf(scale, sizeof scale, "%.1f px/m", panel.scale());
  panel.overlay_label(options.width_px - 80, height - 12, scale, 11, "#707070");
  return fig;
}
#else
;
#endif

}  // namespace dyngraph::forecast::plot
