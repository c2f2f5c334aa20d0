#pragma once
/// \file
/// A dynamic-graph figure: one panel per snapshot, each drawing its agent nodes, lane nodes, agent->agent edges
/// (arrows) and lane->agent edges, over the lane map. The input is generic (per snapshot: coordinates and edge
/// lists), so any producer can be drawn: ProgD's decoder snapshots G_p / G'_p, the snapshots of any schema through
/// snapshot_view() / snapshot_views(), or snapshots built from a prediction with snapshots_from_prediction(). All
/// panels share one view, so motion between snapshots shows.
///
/// Element classes: `agent-node`, `lane-node`, `agent-agent-edge`, `lane-agent-edge` (one per node or edge),
/// plus the map's `lane-centerline` / `lane-bound`. Pure functions (thread safe); figures own their text.

#include <array>
#include <cmath>
#include <functional>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "dyngraph/core/snapshot_sequence.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/plot/scenario_figure.hpp"
#include "dyngraph/forecast/plot/svg_canvas.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast::plot {

/// One snapshot to draw. Edges are (source, destination) pairs of row indices: agent->agent edges index
/// `agent_positions` twice; lane->agent edges index `lane_positions` then `agent_positions`. Metres.
struct GraphSnapshotView {
  std::string title;
  Coordinates agent_positions;  ///< A x 2
  Coordinates lane_positions;   ///< L x 2 (lane node centres)
  std::vector<std::array<Index, 2>> agent_agent_edges;
  std::vector<std::array<Index, 2>> lane_agent_edges;
};

struct DynamicGraphFigureOptions {
  double panel_width_px = 420, panel_height_px = 360;
  Index columns = 3;     ///< panels per row
  double margin_m = 8;   ///< free space around all nodes
  bool draw_lanes = true;
};

/// Draws the snapshots left to right, top to bottom. Throws dyngraph::Error naming the snapshot and edge if an
/// edge index is out of range.
DYNGRAPH_DECL SvgFigure dynamic_graph_figure(std::span<const GraphSnapshotView> snapshots, const LaneMap* map,
                                      const DynamicGraphFigureOptions& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  WorldBox view;
  for (std::size_t i = 0; i < snapshots.size(); ++i) {
    const GraphSnapshotView& s = snapshots[i];
    auto check = [&](const std::vector<std::array<Index, 2>>& edges, Index src_count, const char* what) {
      for (std::size_t e = 0; e < edges.size(); ++e)
        if (edges[e][0] < 0 || edges[e][0] >= src_count || edges[e][1] < 0 || edges[e][1] >= s.agent_positions.rows())
          throw Error("dynamic graph figure: snapshot " + std::to_string(i) + " " + what + " edge " + std::to_string(e) +
                      " (" + std::to_string(edges[e][0]) + ", " + std::to_string(edges[e][1]) + ") is out of range");
    };
    check(s.agent_agent_edges, s.agent_positions.rows(), "agent-agent");
    check(s.lane_agent_edges, s.lane_positions.rows(), "lane-agent");
    for (Index a = 0; a < s.agent_positions.rows(); ++a) view.add(s.agent_positions(a, 0), s.agent_positions(a, 1));
    for (const auto& e : s.lane_agent_edges) view.add(s.lane_positions(e[0], 0), s.lane_positions(e[0], 1));
  }
  view = view.padded(options.margin_m);
  const Index columns = std::max<Index>(1, std::min<Index>(options.columns, static_cast<Index>(snapshots.size())));
  const Index rows = (static_cast<Index>(snapshots.size()) + columns - 1) / columns;
  const double w = options.panel_width_px, h = options.panel_height_px;
  SvgFigure fig(w * static_cast<double>(columns), h * static_cast<double>(std::max<Index>(rows, 1)));
  fig.add_def("<marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"6\" markerHeight=\"6\" "
              "orient=\"auto-start-reverse\"><path d=\"M 0 0 L 10 5 L 0 10 z\" fill=\"#d62728\"/></marker>\n");
  for (std::size_t i = 0; i < snapshots.size(); ++i) {
    const GraphSnapshotView& s = snapshots[i];
    SvgPanel& panel = fig.add_panel(w * static_cast<double>(static_cast<Index>(i) % columns),
                                    h * static_cast<double>(static_cast<Index>(i) / columns), w, h, view);
    if (options.draw_lanes && map) detail::draw_lanes(panel, *map, view);
    for (const auto& e : s.lane_agent_edges)
      panel.line(s.lane_positions(e[0], 0), s.lane_positions(e[0], 1), s.agent_positions(e[1], 0),
                 s.agent_positions(e[1], 1), {"#2ca02c", 0.8, {}, 0.6}, "lane-agent-edge");
    for (Index l = 0; l < s.lane_positions.rows(); ++l)
      panel.circle(s.lane_positions(l, 0), s.lane_positions(l, 1), 1.6, "#7f7f7f", "lane-node");
    for (const auto& e : s.agent_agent_edges) {
      // Stop the arrow short of the destination node so its head stays visible.
      const double x0 = s.agent_positions(e[0], 0), y0 = s.agent_positions(e[0], 1);
      const double x1 = s.agent_positions(e[1], 0), y1 = s.agent_positions(e[1], 1);
      const double len = std::hypot(x1 - x0, y1 - y0), back = std::min(len / 2, 6.0 / panel.scale());
      const double f = len > 0 ? (len - back) / len : 0;
      panel.line(x0, y0, x0 + f * (x1 - x0), y0 + f * (y1 - y0), {"#d62728", 1.4, {}, 0.9}, "agent-agent-edge", "arrow");
    }
    for (Index a = 0; a < s.agent_positions.rows(); ++a)
      panel.circle(s.agent_positions(a, 0), s.agent_positions(a, 1), 4.5, kGroundTruthColor, "agent-node");
    panel.overlay_label(10, 20, s.title.empty() ? "snapshot " + std::to_string(i + 1) : s.title, 14);
  }
  return fig;
}
#else
;
#endif

/// The view of graph `g` of any schema: the agent nodes are the nodes of AgentRelation (a relation from a node
/// type to itself) and its edges the agent->agent edges; LaneRelation (lane type -> that agent type; void for
/// none) gives the lane nodes and the lane->agent edges. Every node and edge of the relations is drawn.
template <class AgentRelation, class LaneRelation = void, SchemaType S, class Scalar>
GraphSnapshotView snapshot_view(const HeteroGraph<S, Scalar>& g, std::string title) {
  using Agent = typename AgentRelation::Dst;
  static_assert(std::is_same_v<typename AgentRelation::Src, Agent>,
                "snapshot_view: AgentRelation must join a node type to itself");
  const auto pairs = [](const RelationStore<Scalar>& edges) {
    std::vector<std::array<Index, 2>> out;
    for (Index e = 0; e < edges.num_edges(); ++e)
      out.push_back({edges.src()[static_cast<std::size_t>(e)], edges.dst()[static_cast<std::size_t>(e)]});
    return out;
  };
  GraphSnapshotView view{std::move(title), g.template nodes<Agent>().coordinates(), Coordinates(0, 2),
                         pairs(g.template edges<AgentRelation>()), {}};
  if constexpr (!std::is_void_v<LaneRelation>) {
    static_assert(std::is_same_v<typename LaneRelation::Dst, Agent>,
                  "snapshot_view: LaneRelation must end at the agent type of AgentRelation");
    view.lane_positions = g.template nodes<typename LaneRelation::Src>().coordinates();
    view.lane_agent_edges = pairs(g.template edges<LaneRelation>());
  }
  return view;
}

/// One view per snapshot of `sequence` (as snapshot_view), titled title(snapshot); by default "snapshot k (steps
/// a-b)" with k = index() + 1.
template <class AgentRelation, class LaneRelation = void, SchemaType S, class Scalar>
std::vector<GraphSnapshotView> snapshot_views(
    const SnapshotSequence<S, Scalar>& sequence,
    const std::type_identity_t<std::function<std::string(const Snapshot<S, Scalar>&)>>& title = {}) {
  std::vector<GraphSnapshotView> out;
  for (const Snapshot<S, Scalar>& s : sequence) {
    out.push_back(snapshot_view<AgentRelation, LaneRelation>(
        s.graph(), title ? title(s)
                         : "snapshot " + std::to_string(s.index() + 1) + " (steps " +
                               std::to_string(s.interval().first_step) + "-" + std::to_string(s.interval().last_step) +
                               ")"));
  }
  return out;
}

/// Lane nodes of a map for the snapshots: the midpoint of every centreline segment (rows in lane order).
DYNGRAPH_DECL Coordinates lane_node_centres(const LaneMap& map)
#if DYNGRAPH_FUNCTION_BODIES
{
  Index count = 0;
  for (const Lane& lane : map.lanes) count += std::max<Index>(0, lane.centerline.rows() - 1);
  Coordinates out(count, 2);
  Index r = 0;
  for (const Lane& lane : map.lanes)
    for (Index i = 0; i + 1 < lane.centerline.rows(); ++i, ++r) out.row(r) = (lane.centerline.row(i) + lane.centerline.row(i + 1)) / 2;
  return out;
}
#else
;
#endif

/// Snapshots of one mode of a prediction in the shape of ProgD's decoder graphs: snapshot p (p = 1..P, P =
/// ceil(T / interval)) places each agent at its position at the start of interval p (the present for p = 1),
/// joins every ordered pair of agents, and joins lane node l to agent i when their L1 distance is below
/// `lane_radius_m`. A drawing aid for models that do not export their own snapshots.
DYNGRAPH_DECL std::vector<GraphSnapshotView> snapshots_from_prediction(const Scenario& scenario, const Prediction& prediction,
                                                                Index mode, Index interval, double lane_radius_m = 15)
#if DYNGRAPH_FUNCTION_BODIES
{
  prediction.validate(&scenario);
  if (mode < 0 || mode >= prediction.num_modes) throw Error("snapshots_from_prediction: no mode " + std::to_string(mode));
  if (interval < 1) throw Error("snapshots_from_prediction: interval must be >= 1 step");
  const Coordinates lanes = scenario.map ? lane_node_centres(*scenario.map) : Coordinates(0, 2);
  const Index present = scenario.split.present_step(), A = prediction.num_agents();
  std::vector<GraphSnapshotView> out;
  for (Index start = 0, p = 1; start < prediction.num_steps; start += interval, ++p) {
    GraphSnapshotView s;
    s.title = "G" + std::to_string(p) + "  (t = " + SvgPanel::number(scenario.split.dt * static_cast<double>(start)) + " s)";
    s.agent_positions.resize(A, 2);
    for (Index n = 0; n < A; ++n) {
      if (start == 0) {
        const AgentState& st = scenario.agents[static_cast<std::size_t>(prediction.agents[static_cast<std::size_t>(n)])].at(present);
        s.agent_positions.row(n) << st.x, st.y;
      } else {
        s.agent_positions.row(n) = prediction.positions.row(prediction.row(mode, n, start - 1));
      }
    }
    for (Index i = 0; i < A; ++i)
      for (Index j = 0; j < A; ++j)
        if (i != j) s.agent_agent_edges.push_back({i, j});
    std::vector<Index> used(static_cast<std::size_t>(lanes.rows()), -1);
    for (Index l = 0; l < lanes.rows(); ++l)
      for (Index n = 0; n < A; ++n)
        if (std::abs(lanes(l, 0) - s.agent_positions(n, 0)) + std::abs(lanes(l, 1) - s.agent_positions(n, 1)) < lane_radius_m) {
          if (used[static_cast<std::size_t>(l)] < 0) {
            used[static_cast<std::size_t>(l)] = s.lane_positions.rows();
            s.lane_positions.conservativeResize(s.lane_positions.rows() + 1, 2);
            s.lane_positions.row(s.lane_positions.rows() - 1) = lanes.row(l);
          }
          s.lane_agent_edges.push_back({used[static_cast<std::size_t>(l)], n});
        }
    out.push_back(std::move(s));
  }
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast::plot
