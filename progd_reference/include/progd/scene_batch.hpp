#pragma once
/// \file
/// `progd::SceneBatch`: B scenarios collated into the tensors and graphs ProgD consumes (the preprocessing of
/// paper Sec. 3.2: scene frame, lane graph, DFS candidates, static graphs at t = 0), built once per batch by
/// `make_scene_batch` from `forecast::SceneInputs` (dyngraph/forecast/scene_inputs.hpp).
///
/// Rows. Agents of all scenarios, scenario-major (scenario b: rows [agent_offsets[b], agent_offsets[b+1]));
/// likewise lane nodes and polylines. Coordinates are metres in each scenario's own scene frame: scenarios
/// overlap in space, and no edge ever joins two scenarios (every builder works per scenario block).
/// The interesting agents ("targets", the agents to predict) are a subset of the agent rows; the decoder
/// replicates them K times through `replication` (rows ordered (scenario, mode, target), see
/// dyngraph::ModeReplication) while lanes stay shared per scenario.
/// Value type; const access is thread-safe. Built graphs own their data (no references into the inputs).

#include <algorithm>
#include <array>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/core/mode_replication.hpp"
#include "dyngraph/edges.hpp"
#include "dyngraph/forecast/scene_inputs.hpp"
#include "progd/config.hpp"
#include "progd/explicit_instantiation.hpp"
#include "progd/schema.hpp"

namespace progd {

using dyngraph::Coordinates;
using dyngraph::RowMatrix;

template <class Scalar = float>
struct SceneBatch {
  std::vector<dyngraph::forecast::SceneInputs> scenes;  ///< B scenes as given (frames, agent maps, ground truth)
  Index observed_steps = 0;                              ///< T_o
  Index future_steps = 0;                                ///< T_f

  // ---- agents (N rows)
  std::vector<Index> agent_offsets;     ///< B + 1
  RowMatrix<Scalar> history;            ///< (N * T_o) x kAgentStepFeatureCount, row i * T_o + s
  dyngraph::ad::Mask history_padding;   ///< N x T_o, true = step missing
  // ---- lanes (L nodes, Q polylines)
  std::vector<Index> lane_offsets;      ///< B + 1
  std::vector<Index> polyline_offsets;  ///< B + 1
  std::vector<Index> polyline_of;       ///< L: polyline row of each lane node (pooling groups)
  LaneGraph<Scalar> lane_graph;         ///< lane nodes (features = lane_node_features) + 4 road relations
  PolylineGraph<Scalar> polyline_graph; ///< polylines at the mean of their nodes + lane-level road relations
  FusionGraph<Scalar> fusion_graph;     ///< static graph at t = 0 (see FusionSchema)
  dyngraph::CandidateLists candidates;  ///< per agent row: its DFS candidate lane rows (collated indices)
  // ---- interesting agents (n rows) and their K-fold replication (R = K n rows)
  std::vector<Index> target_offsets;    ///< B + 1: targets of scenario b are [target_offsets[b], target_offsets[b+1])
  std::vector<Index> targets;           ///< n agent rows
  dyngraph::ModeReplication replication{1, std::vector<Index>{0}};  ///< K modes of the targets
  Coordinates target_positions;         ///< n x 2, present position (c_i0), metres
  RowMatrix<Scalar> target_headings;    ///< n x 2 (cos, sin) of the present heading
  dyngraph::CandidateLists replicated_candidates;  ///< R lists: the candidates of each replicated target row
  // ---- ground truth of the targets (empty without future)
  RowMatrix<Scalar> future;             ///< n x (2 T_f): x_1, y_1, ..., x_Tf, y_Tf (scene frame, metres)
  dyngraph::ad::Mask future_valid;      ///< n x T_f, true = present

  Index num_scenarios() const { return static_cast<Index>(scenes.size()); }
  Index num_agents() const { return agent_offsets.back(); }
  Index num_lanes() const { return lane_offsets.back(); }
  Index num_targets() const { return target_offsets.back(); }
  bool has_future() const { return future.rows() == num_targets() && future.size() > 0; }
};

namespace detail {

/// Unit vectors of the polylines: first node centre -> last node centre (the first node's direction if the
/// polyline has one node or both centres coincide).
inline Coordinates polyline_directions(const dyngraph::forecast::LaneGraph& g) {
  Coordinates out(g.num_lanes(), 2);
  for (Index l = 0; l < g.num_lanes(); ++l) {
    const Index a = g.lane_offsets[static_cast<std::size_t>(l)], b = g.lane_offsets[static_cast<std::size_t>(l) + 1] - 1;
    const Eigen::RowVector2d d = g.centers.row(b) - g.centers.row(a);
    const double n = d.norm();
    out.row(l) = n > 1e-9 ? Eigen::RowVector2d(d / n) : Eigen::RowVector2d(g.directions.row(a));
  }
  return out;
}

}  // namespace detail

/// Collates B scenes (moved in) into a batch for a model with `config`'s sizes and K modes. Throws
/// dyngraph::Error if a scene's observed or future steps differ from the config, or a scene has no target.
template <class Scalar = float>
SceneBatch<Scalar> make_scene_batch(std::vector<dyngraph::forecast::SceneInputs> scenes, const Config& config) {
  namespace fc = dyngraph::forecast;
  SceneBatch<Scalar> batch;
  batch.observed_steps = config.observed_steps;
  batch.future_steps = config.future_steps;
  const Index T = config.observed_steps, F = fc::kAgentStepFeatureCount;
  batch.agent_offsets = {0};
  batch.lane_offsets = {0};
  batch.polyline_offsets = {0};
  batch.target_offsets = {0};
  for (const fc::SceneInputs& s : scenes) {
    if (s.split.observed_steps != T || s.split.future_steps != config.future_steps)
      throw dyngraph::Error("scenario '" + s.scenario_id + "': " + std::to_string(s.split.observed_steps) + " + " +
                            std::to_string(s.split.future_steps) + " steps, the model expects " + std::to_string(T) +
                            " + " + std::to_string(config.future_steps));
    if (s.targets.empty()) throw dyngraph::Error("scenario '" + s.scenario_id + "' has no agent to predict");
    batch.agent_offsets.push_back(batch.agent_offsets.back() + static_cast<Index>(s.agents.size()));
    batch.lane_offsets.push_back(batch.lane_offsets.back() + s.lanes.num_nodes());
    batch.polyline_offsets.push_back(batch.polyline_offsets.back() + s.lanes.num_lanes());
    batch.target_offsets.push_back(batch.target_offsets.back() + static_cast<Index>(s.targets.size()));
  }
  const Index N = batch.agent_offsets.back(), L = batch.lane_offsets.back(), Q = batch.polyline_offsets.back();
  const Index n = batch.target_offsets.back(), Tf = config.future_steps;
  batch.history.resize(N * T, F);
  batch.history_padding.resize(N, T);
  Coordinates agent_xy(N, 2), agent_heading(N, 2), lane_xy(L, 2), lane_dir(L, 2), poly_xy(Q, 2), poly_dir(Q, 2);
  RowMatrix<Scalar> lane_features(L, dyngraph::forecast::kLaneNodeFeatureCount);
  batch.polyline_of.resize(static_cast<std::size_t>(L));
  std::array<std::vector<Index>, dyngraph::forecast::kNumRoadEdgeTypes> node_src, node_dst, poly_src, poly_dst;
  std::vector<dyngraph::CandidateLists> candidate_parts;
  std::vector<Index> candidate_shift;
  batch.target_positions.resize(n, 2);
  batch.target_headings.resize(n, 2);
  const bool with_future = !scenes.empty() && std::all_of(scenes.begin(), scenes.end(), [](const fc::SceneInputs& s) {
    return s.has_future();
  });
  if (with_future) {
    batch.future.setZero(n, 2 * Tf);
    batch.future_valid.setConstant(n, Tf, false);
  }
  for (std::size_t b = 0; b < scenes.size(); ++b) {
    const fc::SceneInputs& s = scenes[b];
    const Index a0 = batch.agent_offsets[b], l0 = batch.lane_offsets[b], q0 = batch.polyline_offsets[b];
    const Index na = static_cast<Index>(s.agents.size()), nl = s.lanes.num_nodes();
    batch.history.middleRows(a0 * T, na * T) = s.history.template cast<Scalar>();
    batch.history_padding.middleRows(a0, na) = s.history_padding;
    agent_xy.middleRows(a0, na) = s.present;
    agent_heading.middleRows(a0, na) = s.heading;
    lane_xy.middleRows(l0, nl) = s.lanes.centers;
    lane_dir.middleRows(l0, nl) = s.lanes.directions;
    lane_features.middleRows(l0, nl) = s.lane_features.template cast<Scalar>();
    for (Index i = 0; i < nl; ++i)
      batch.polyline_of[static_cast<std::size_t>(l0 + i)] = q0 + s.lanes.lane_of[static_cast<std::size_t>(i)];
    for (Index q = 0; q < s.lanes.num_lanes(); ++q) {
      const Index first = s.lanes.lane_offsets[static_cast<std::size_t>(q)];
      const Index count = s.lanes.lane_offsets[static_cast<std::size_t>(q) + 1] - first;
      poly_xy.row(q0 + q) = s.lanes.centers.middleRows(first, count).colwise().mean();
    }
    poly_dir.middleRows(q0, s.lanes.num_lanes()) = detail::polyline_directions(s.lanes);
    for (std::size_t t = 0; t < dyngraph::forecast::kNumRoadEdgeTypes; ++t) {
      for (std::size_t e = 0; e < s.lanes.edges[t].src.size(); ++e) {
        node_src[t].push_back(l0 + s.lanes.edges[t].src[e]);
        node_dst[t].push_back(l0 + s.lanes.edges[t].dst[e]);
      }
      for (std::size_t e = 0; e < s.lanes.lane_edges[t].src.size(); ++e) {
        poly_src[t].push_back(q0 + s.lanes.lane_edges[t].src[e]);
        poly_dst[t].push_back(q0 + s.lanes.lane_edges[t].dst[e]);
      }
    }
    candidate_parts.push_back(s.candidates);
    candidate_shift.push_back(l0);
    for (std::size_t k = 0; k < s.targets.size(); ++k) {
      const Index row = a0 + s.targets[k];
      const Index slot = batch.target_offsets[b] + static_cast<Index>(k);
      batch.targets.push_back(row);
      batch.target_positions.row(slot) = s.present.row(s.targets[k]);
      batch.target_headings.row(slot) = s.heading.row(s.targets[k]).template cast<Scalar>();
      if (with_future) {
        for (Index t = 0; t < Tf; ++t)
          for (Index c = 0; c < 2; ++c)
            batch.future(slot, 2 * t + c) = static_cast<Scalar>(s.future(s.targets[k] * Tf + t, c));
        batch.future_valid.row(slot) = s.future_valid.row(s.targets[k]);
      }
    }
  }
  batch.candidates = dyngraph::concat_lists(candidate_parts, candidate_shift);

  // Road graphs (node and polyline level).
  auto lane_store = dyngraph::NodeStore<Scalar>::with_coordinates(lane_xy, std::move(lane_features));
  lane_store.set_attribute(std::string(kHeadingAttribute), lane_dir.template cast<Scalar>());
  batch.lane_graph.template set_nodes<LaneNode>(lane_store);
  auto poly_store = dyngraph::NodeStore<Scalar>::with_coordinates(poly_xy);
  poly_store.set_attribute(std::string(kHeadingAttribute), poly_dir.template cast<Scalar>());
  batch.polyline_graph.template set_nodes<PolylineNode>(std::move(poly_store));
  auto set_road = [&](auto& graph, auto relation, const auto& src, const auto& dst, Index count) {
    using R = typename decltype(relation)::type;
    graph.template set_edges<R>(dyngraph::RelationStore<Scalar>::from_edges(count, count, src, dst));
  };
  using fc::RoadEdgeType;
  constexpr auto pre = static_cast<std::size_t>(RoadEdgeType::Predecessor), suc = static_cast<std::size_t>(RoadEdgeType::Successor),
                 left = static_cast<std::size_t>(RoadEdgeType::Left), right = static_cast<std::size_t>(RoadEdgeType::Right);
  set_road(batch.lane_graph, std::type_identity<LanePredecessor>{}, node_src[pre], node_dst[pre], L);
  set_road(batch.lane_graph, std::type_identity<LaneSuccessor>{}, node_src[suc], node_dst[suc], L);
  set_road(batch.lane_graph, std::type_identity<LaneLeft>{}, node_src[left], node_dst[left], L);
  set_road(batch.lane_graph, std::type_identity<LaneRight>{}, node_src[right], node_dst[right], L);
  set_road(batch.polyline_graph, std::type_identity<PolylinePredecessor>{}, poly_src[pre], poly_dst[pre], Q);
  set_road(batch.polyline_graph, std::type_identity<PolylineSuccessor>{}, poly_src[suc], poly_dst[suc], Q);
  set_road(batch.polyline_graph, std::type_identity<PolylineLeft>{}, poly_src[left], poly_dst[left], Q);
  set_road(batch.polyline_graph, std::type_identity<PolylineRight>{}, poly_src[right], poly_dst[right], Q);

  // Static heterogeneous graph at t = 0: agents within the fusion radius (per scenario), lane->agent from the
  // DFS candidates (all of them), agent->lane the reverse, and the road relations.
  auto agent_store = dyngraph::NodeStore<Scalar>::with_coordinates(agent_xy);
  agent_store.set_attribute(std::string(kHeadingAttribute), agent_heading.template cast<Scalar>());
  batch.fusion_graph.template set_nodes<AgentNode>(std::move(agent_store));
  batch.fusion_graph.template set_nodes<LaneNode>(lane_store);
  batch.fusion_graph.template set_edges<AgentToAgent>(dyngraph::to_relation_store<Scalar>(
      dyngraph::block_fully_connected_edges(agent_xy, dyngraph::RowBlocks{batch.agent_offsets}, config.fusion.agent_radius_m),
      dyngraph::DistanceAttribute::none));
  std::vector<Index> cand_src, cand_dst;
  for (Index a = 0; a < N; ++a)
    for (Index l : batch.candidates.list(a)) {
      cand_src.push_back(l);
      cand_dst.push_back(a);
    }
  batch.fusion_graph.template set_edges<LaneToAgent>(dyngraph::RelationStore<Scalar>::from_edges(L, N, cand_src, cand_dst));
  batch.fusion_graph.template set_edges<AgentToLane>(dyngraph::RelationStore<Scalar>::from_edges(N, L, cand_dst, cand_src));
  batch.fusion_graph.template edges<LanePredecessor>() = batch.lane_graph.template edges<LanePredecessor>();
  batch.fusion_graph.template edges<LaneSuccessor>() = batch.lane_graph.template edges<LaneSuccessor>();
  batch.fusion_graph.template edges<LaneLeft>() = batch.lane_graph.template edges<LaneLeft>();
  batch.fusion_graph.template edges<LaneRight>() = batch.lane_graph.template edges<LaneRight>();
  batch.lane_graph.validate();
  batch.polyline_graph.validate();
  batch.fusion_graph.validate();

  // K-fold replication of the targets; each replicated row keeps its target's candidate list.
  batch.replication = dyngraph::ModeReplication(config.modes, batch.target_offsets);
  std::vector<Index> replicated_agent_rows;
  for (Index r : batch.replication.source_rows()) replicated_agent_rows.push_back(batch.targets[static_cast<std::size_t>(r)]);
  batch.replicated_candidates = dyngraph::select_lists(batch.candidates, replicated_agent_rows);
  batch.scenes = std::move(scenes);
  return batch;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_SCENE_BATCH(PREFIX, Scalar) \
  PREFIX template struct SceneBatch<Scalar>; \
  PREFIX template SceneBatch<Scalar> make_scene_batch<Scalar>(std::vector<dyngraph::forecast::SceneInputs>, const Config&);
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_SCENE_BATCH)

}  // namespace progd
