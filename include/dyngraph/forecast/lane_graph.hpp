#pragma once
/// \file
/// The lane graph models consume: lane nodes are centreline segments of a LaneMap (centre, unit direction,
/// length, lane attributes), joined by typed road edges, with each node's lane (polyline) for pooling.
///
/// Road edges, per type T, are (src, dst) pairs meaning "src is a T of dst", so messages flow from a node's
/// T-neighbours into it (LaneGCN's convention: `pre` carries a node's predecessors into it):
///  - predecessor / successor: within a lane, consecutive segments; across lanes, the last segment of a lane
///    and the first segment of each of its successor lanes (from Lane::successors and Lane::predecessors);
///  - left / right: for each segment of a lane with a left (right) neighbour lane, the nearest segment of that
///    neighbour by centre distance, if within LaneGraphOptions::max_cross_distance.
/// Lane-level (polyline) edges of the same four types join lanes for the polyline layer of the road GCN.
/// lane_candidates() computes ProgD's per-agent DFS candidate lane nodes on the bgl::RoadGraph of the nodes.
/// Coordinates are those of the map; for scene-centric models, build once per map and apply transformed(g, frame).
/// Value types; build_* functions are pure and thread-safe.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <optional>

#include "dyngraph/bgl/road_graph.hpp"
#include "dyngraph/core/hetero_graph.hpp"
#include "dyngraph/core/schema.hpp"
#include "dyngraph/edges/candidate_lists.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/scene_frame.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast {

/// The four road-edge types.
enum class RoadEdgeType : std::uint8_t { Predecessor = 0, Successor = 1, Left = 2, Right = 3 };
inline constexpr std::size_t kNumRoadEdgeTypes = 4;

/// Edges of one type: src[k] is a T-neighbour of dst[k].
struct RoadEdges {
  std::vector<Index> src, dst;
  Index size() const { return static_cast<Index>(src.size()); }
};

/// Settings of build_lane_graph.
struct LaneGraphOptions {
  /// Left/right node edges need the neighbour segment's centre within this distance (metres). FJMP uses 10 m
  /// for INTERACTION and 6 m for AV2.
  double max_cross_distance = 10.0;
  /// If true, left (right) edges exist only where the lane's can_change_left (can_change_right) is set;
  /// otherwise every map neighbour gives edges and the permission is a node attribute only.
  bool lane_change_requires_permission = false;
};

/// Lane nodes, road edges and lane membership. N nodes, L lanes (in LaneMap::lanes order).
struct LaneGraph {
  Coordinates centers;     ///< N x 2, segment midpoints, metres
  Coordinates directions;  ///< N x 2, unit vectors along the driving direction
  std::vector<double> lengths;           ///< N, metres, > 0
  std::vector<LaneType> types;           ///< N, the lane's type
  std::vector<std::uint8_t> in_intersection, can_change_left, can_change_right;  ///< N, 0/1, from the lane
  std::vector<Index> lane_of;            ///< N, index of the node's lane in LaneMap::lanes
  std::vector<Index> lane_offsets;       ///< L + 1; nodes of lane l are [lane_offsets[l], lane_offsets[l + 1])
  std::vector<std::int64_t> lane_ids;    ///< L, Lane::id
  std::array<RoadEdges, kNumRoadEdgeTypes> edges;       ///< node-level, by RoadEdgeType
  std::array<RoadEdges, kNumRoadEdgeTypes> lane_edges;  ///< lane-level (polyline graph), by RoadEdgeType

  Index num_nodes() const { return static_cast<Index>(lengths.size()); }
  Index num_lanes() const { return static_cast<Index>(lane_ids.size()); }
  const RoadEdges& edges_of(RoadEdgeType t) const { return edges[static_cast<std::size_t>(t)]; }
  const RoadEdges& lane_edges_of(RoadEdgeType t) const { return lane_edges[static_cast<std::size_t>(t)]; }
};

/// Builds the lane graph of a map (see the file comment). Lanes keep their order; nodes are numbered lane by
/// lane, in driving order. Throws GraphError if the map fails LaneMap::validate() rules (dangling references,
/// centrelines of fewer than 2 points, non-finite points) or a centreline has a zero-length segment, and
/// dyngraph::Error on a negative or NaN max_cross_distance.
DYNGRAPH_DECL LaneGraph build_lane_graph(const LaneMap& map_in, const LaneGraphOptions& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  if (!(options.max_cross_distance >= 0))
    dyngraph::detail::throw_message<Error>(
        {"build_lane_graph: max_cross_distance must be >= 0, got ", options.max_cross_distance});
  LaneMap map = map_in;  // validate() reindexes; keep the caller's map untouched
  map.validate();
  LaneGraph g;
  const auto num_lanes = static_cast<Index>(map.lanes.size());
  Index total = 0;
  for (const Lane& l : map.lanes) total += l.centerline.rows() - 1;
  g.centers.resize(total, 2);
  g.directions.resize(total, 2);
  g.lengths.reserve(static_cast<std::size_t>(total));
  g.lane_offsets.reserve(static_cast<std::size_t>(num_lanes) + 1);
  g.lane_offsets.push_back(0);
  Index node = 0;
  for (Index li = 0; li < num_lanes; ++li) {
    const Lane& lane = map.lanes[static_cast<std::size_t>(li)];
    g.lane_ids.push_back(lane.id);
    const Polyline& c = lane.centerline;
    for (Index i = 0; i + 1 < c.rows(); ++i, ++node) {
      const double dx = c(i + 1, 0) - c(i, 0), dy = c(i + 1, 1) - c(i, 1);
      const double len = std::hypot(dx, dy);
      if (!(len > 0))
        dyngraph::detail::throw_message<GraphError>(
            {"build_lane_graph: lane ", lane.id, " has a zero-length centreline segment ", i});
      g.centers(node, 0) = 0.5 * (c(i, 0) + c(i + 1, 0));
      g.centers(node, 1) = 0.5 * (c(i, 1) + c(i + 1, 1));
      g.directions(node, 0) = dx / len;
      g.directions(node, 1) = dy / len;
      g.lengths.push_back(len);
      g.types.push_back(lane.type);
      g.in_intersection.push_back(lane.is_intersection ? 1 : 0);
      g.can_change_left.push_back(lane.can_change_left ? 1 : 0);
      g.can_change_right.push_back(lane.can_change_right ? 1 : 0);
      g.lane_of.push_back(li);
    }
    g.lane_offsets.push_back(node);
  }
  auto add = [](RoadEdges& e, Index src, Index dst) {
    e.src.push_back(src);
    e.dst.push_back(dst);
  };
  auto& pre = g.edges[static_cast<std::size_t>(RoadEdgeType::Predecessor)];
  auto& suc = g.edges[static_cast<std::size_t>(RoadEdgeType::Successor)];
  auto& left = g.edges[static_cast<std::size_t>(RoadEdgeType::Left)];
  auto& right = g.edges[static_cast<std::size_t>(RoadEdgeType::Right)];
  for (Index li = 0; li < num_lanes; ++li)
    for (Index u = g.lane_offsets[static_cast<std::size_t>(li)]; u + 1 < g.lane_offsets[static_cast<std::size_t>(li) + 1]; ++u) {
      add(pre, u, u + 1);  // u is the predecessor of u + 1
      add(suc, u + 1, u);  // u + 1 is the successor of u
    }
  // Lane-level successor pairs (from, to), from both directions of the map's topology, without repeats.
  std::set<std::pair<Index, Index>> follows;
  for (Index li = 0; li < num_lanes; ++li) {
    const Lane& lane = map.lanes[static_cast<std::size_t>(li)];
    for (std::int64_t s : lane.successors) follows.emplace(li, *map.index_of(s));
    for (std::int64_t p : lane.predecessors) follows.emplace(*map.index_of(p), li);
  }
  auto& lane_pre = g.lane_edges[static_cast<std::size_t>(RoadEdgeType::Predecessor)];
  auto& lane_suc = g.lane_edges[static_cast<std::size_t>(RoadEdgeType::Successor)];
  for (const auto& [a, b] : follows) {
    const Index last_a = g.lane_offsets[static_cast<std::size_t>(a) + 1] - 1;
    const Index first_b = g.lane_offsets[static_cast<std::size_t>(b)];
    add(pre, last_a, first_b);
    add(suc, first_b, last_a);
    add(lane_pre, a, b);
    add(lane_suc, b, a);
  }
  // Left/right: the nearest segment of the neighbour lane, per segment.
  const double max_squared = options.max_cross_distance * options.max_cross_distance;
  auto cross = [&](Index li, std::int64_t neighbour_id, RoadEdges& node_edges, RoadEdges& lane_edges) {
    const Index mi = *map.index_of(neighbour_id);
    add(lane_edges, mi, li);
    const Index m0 = g.lane_offsets[static_cast<std::size_t>(mi)], m1 = g.lane_offsets[static_cast<std::size_t>(mi) + 1];
    for (Index u = g.lane_offsets[static_cast<std::size_t>(li)]; u < g.lane_offsets[static_cast<std::size_t>(li) + 1]; ++u) {
      Index best = -1;
      double best_squared = std::numeric_limits<double>::infinity();
      for (Index v = m0; v < m1; ++v) {
        const double dx = g.centers(v, 0) - g.centers(u, 0), dy = g.centers(v, 1) - g.centers(u, 1);
        const double d_squared = dx * dx + dy * dy;
        if (d_squared < best_squared) {
          best_squared = d_squared;
          best = v;
        }
      }
      if (best >= 0 && best_squared <= max_squared) add(node_edges, best, u);
    }
  };
  for (Index li = 0; li < num_lanes; ++li) {
    const Lane& lane = map.lanes[static_cast<std::size_t>(li)];
    if (lane.left_neighbor && (!options.lane_change_requires_permission || lane.can_change_left))
      cross(li, *lane.left_neighbor, left, g.lane_edges[static_cast<std::size_t>(RoadEdgeType::Left)]);
    if (lane.right_neighbor && (!options.lane_change_requires_permission || lane.can_change_right))
      cross(li, *lane.right_neighbor, right, g.lane_edges[static_cast<std::size_t>(RoadEdgeType::Right)]);
  }
  return g;
}
#else
;
#endif

/// The lane graph of `frame.map(map)` computed from `build_lane_graph(map)`: centres transformed as points,
/// directions rotated, everything else (lengths, attributes, lanes, edges) copied, since distances and angles,
/// and so the road edges, do not change under a rigid motion. Build a graph once per map, transform it per case.
/// The bgl::RoadGraph (to_road_graph) uses lengths and edges only, so it is the same in every frame.
DYNGRAPH_DECL LaneGraph transformed(const LaneGraph& g, const SceneFrame& frame)
#if DYNGRAPH_FUNCTION_BODIES
{
  LaneGraph out = g;
  frame.apply(out.centers);
  for (Index i = 0; i < out.num_nodes(); ++i) {
    const Eigen::Vector2d d = frame.vector({g.directions(i, 0), g.directions(i, 1)});
    out.directions(i, 0) = d.x();
    out.directions(i, 1) = d.y();
  }
  return out;
}
#else
;
#endif

/// Columns of lane_node_features: direction x, y; length (m); in_intersection; can_change_left;
/// can_change_right; one-hot lane type (Vehicle, Bike, Bus, Crosswalk, Unknown).
inline constexpr Index kLaneNodeFeatureCount = 11;

/// The N x kLaneNodeFeatureCount node feature matrix (assigns a new matrix).
template <class Scalar = float>
RowMatrix<Scalar> lane_node_features(const LaneGraph& g) {
  const Index n = g.num_nodes();
  RowMatrix<Scalar> f = RowMatrix<Scalar>::Zero(n, kLaneNodeFeatureCount);
  for (Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    f(i, 0) = static_cast<Scalar>(g.directions(i, 0));
    f(i, 1) = static_cast<Scalar>(g.directions(i, 1));
    f(i, 2) = static_cast<Scalar>(g.lengths[k]);
    f(i, 3) = static_cast<Scalar>(g.in_intersection[k]);
    f(i, 4) = static_cast<Scalar>(g.can_change_left[k]);
    f(i, 5) = static_cast<Scalar>(g.can_change_right[k]);
    f(i, 6 + static_cast<Index>(g.types[k])) = Scalar(1);
  }
  return f;
}

/// Default tags for a lane-graph schema. Models with their own tags pass them to assign_lane_graph.
struct LaneNode {
  static constexpr std::string_view name = "lane";
};
struct PredecessorTag {
  static constexpr std::string_view name = "predecessor";
};
struct SuccessorTag {
  static constexpr std::string_view name = "successor";
};
struct LeftTag {
  static constexpr std::string_view name = "left";
};
struct RightTag {
  static constexpr std::string_view name = "right";
};
using LanePredecessor = Relation<LaneNode, PredecessorTag, LaneNode>;
using LaneSuccessor = Relation<LaneNode, SuccessorTag, LaneNode>;
using LaneLeft = Relation<LaneNode, LeftTag, LaneNode>;
using LaneRight = Relation<LaneNode, RightTag, LaneNode>;
using LaneGraphSchema = Schema<NodeTypes<LaneNode>, Relations<LanePredecessor, LaneSuccessor, LaneLeft, LaneRight>>;

/// Name of the per-node attribute assign_lane_graph sets: the node's lane index (N x 1), for pooling.
inline constexpr std::string_view kLaneIndexAttribute = "lane_index";

/// Assigns the lane part of a HeteroGraph: the LaneT NodeStore (ids 0..N-1, coordinates = segment centres,
/// features = lane_node_features, attribute "lane_index" = lane_of) and the four road relations (CSC, no edge
/// attributes). Other node types and relations of the graph are untouched. Lane indices are stored as Scalar:
/// exact for fewer than 2^24 lanes with float.
template <class LaneT = LaneNode, class PreR = LanePredecessor, class SucR = LaneSuccessor, class LeftR = LaneLeft,
          class RightR = LaneRight, class Graph>
void assign_lane_graph(Graph& graph, const LaneGraph& g) {
  using Scalar = typename Graph::scalar;
  const Index n = g.num_nodes();
  NodeStore<Scalar> store = NodeStore<Scalar>::with_coordinates(g.centers, lane_node_features<Scalar>(g));
  RowMatrix<Scalar> lane_index(n, 1);
  for (Index i = 0; i < n; ++i) lane_index(i, 0) = static_cast<Scalar>(g.lane_of[static_cast<std::size_t>(i)]);
  store.set_attribute(std::string(kLaneIndexAttribute), std::move(lane_index));
  graph.template nodes<LaneT>() = std::move(store);
  auto set = [&](auto rel, RoadEdgeType t) {
    using R = typename decltype(rel)::type;
    const RoadEdges& e = g.edges_of(t);
    graph.template edges<R>() = RelationStore<Scalar>::from_edges(n, n, e.src, e.dst);
  };
  set(std::type_identity<PreR>{}, RoadEdgeType::Predecessor);
  set(std::type_identity<SucR>{}, RoadEdgeType::Successor);
  set(std::type_identity<LeftR>{}, RoadEdgeType::Left);
  set(std::type_identity<RightR>{}, RoadEdgeType::Right);
}

/// The lane graph as a HeteroGraph of LaneGraphSchema (validated).
template <class Scalar = float>
HeteroGraph<LaneGraphSchema, Scalar> to_hetero_graph(const LaneGraph& g) {
  HeteroGraph<LaneGraphSchema, Scalar> graph;
  assign_lane_graph(graph, g);
  graph.validate();
  return graph;
}

/// The bgl::RoadGraph of the lane nodes: segment lengths, and per road edge (src is a T of dst) the link
/// dst -> src of type T (successor links lead from a segment to the segments that continue it).
DYNGRAPH_DECL bgl::RoadGraph to_road_graph(const LaneGraph& g)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::vector<bgl::LaneEdge> links;
  const std::pair<RoadEdgeType, bgl::LaneLink> kinds[] = {{RoadEdgeType::Predecessor, bgl::LaneLink::predecessor},
                                                          {RoadEdgeType::Successor, bgl::LaneLink::successor},
                                                          {RoadEdgeType::Left, bgl::LaneLink::left},
                                                          {RoadEdgeType::Right, bgl::LaneLink::right}};
  for (const auto& [type, link] : kinds) {
    const RoadEdges& e = g.edges_of(type);
    for (Index k = 0; k < e.size(); ++k)
      links.push_back({e.dst[static_cast<std::size_t>(k)], e.src[static_cast<std::size_t>(k)], link});
  }
  return bgl::RoadGraph(g.lengths, links);
}
#else
;
#endif

/// One agent for lane_candidates: present position (metres), heading (radians; NaN if unknown), speed (m/s).
struct CandidateQuery {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  double heading = std::numeric_limits<double>::quiet_NaN();
  double speed = 0.0;
  bool is_vehicle = true;
};

/// Settings of lane_candidates (ProgD "DFS candidates"). Distances in metres, angles in radians.
struct CandidateOptions {
  double start_radius = 5.0;                              ///< r0: start segments within this distance of the agent
  double max_heading_difference = std::numbers::pi / 4;   ///< start segments' direction vs. the agent's heading
  std::optional<double> horizon_s;                        ///< seconds; the Scenario overload defaults to the split's
  double margin = 10.0;                                   ///< added to speed x horizon
  double max_path_length = 150.0;                         ///< cap of the DFS budget
  std::optional<double> lane_change_cost = 0.0;           ///< left/right moves at this cost; nullopt: successors only
  double pedestrian_radius = 20.0;                        ///< non-vehicles: every segment within this distance
};

/// Distance (metres) from p to lane segment i.
inline double distance_to_lane_node(const LaneGraph& g, Index i, const Eigen::Vector2d& p) {
  const double half = 0.5 * g.lengths[static_cast<std::size_t>(i)];
  const double dx = g.directions(i, 0), dy = g.directions(i, 1);
  const double ax = g.centers(i, 0) - half * dx, ay = g.centers(i, 1) - half * dy;
  const double t = std::clamp((p.x() - ax) * dx + (p.y() - ay) * dy, 0.0, 2 * half);
  return std::hypot(p.x() - (ax + t * dx), p.y() - (ay + t * dy));
}

/// Candidate lane nodes per agent, ascending, as CandidateLists (list i for queries[i]), for lane -> agent
/// edges. Vehicles: start from the segments within start_radius whose direction differs from the heading by
/// at most max_heading_difference (any direction if the heading is NaN); walk successors (and left/right at
/// lane_change_cost) depth-first while the path length (bgl::reachable_lists) is within
/// min(speed * horizon_s + margin, max_path_length). Non-vehicles: all segments within pedestrian_radius.
/// `road` must be to_road_graph(g). O(agents x nodes) for the start search. Throws dyngraph::Error if
/// horizon_s is unset or any setting is negative or NaN, or road does not match g.
DYNGRAPH_DECL CandidateLists lane_candidates(const LaneGraph& g, const bgl::RoadGraph& road,
                                      std::span<const CandidateQuery> queries, const CandidateOptions& options)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (!options.horizon_s) throw Error("lane_candidates: horizon_s is not set");
  for (double v : {options.start_radius, options.max_heading_difference, *options.horizon_s, options.margin,
                   options.max_path_length, options.pedestrian_radius})
    if (!(v >= 0)) throw Error("lane_candidates: settings must be >= 0 and not NaN");
  if (road.num_segments() != g.num_nodes()) throw Error("lane_candidates: the road graph does not match the lane graph");
  const Index n = g.num_nodes();
  CandidateLists starts;
  starts.offsets.push_back(0);
  std::vector<double> budgets;
  for (const CandidateQuery& q : queries) {
    if (q.is_vehicle) {
      const double c = std::cos(q.heading), s = std::sin(q.heading);
      const double min_cos = std::cos(options.max_heading_difference);
      for (Index i = 0; i < n; ++i) {
        if (!(distance_to_lane_node(g, i, q.position) <= options.start_radius)) continue;  // NaN: no start
        if (!std::isnan(q.heading) && g.directions(i, 0) * c + g.directions(i, 1) * s < min_cos) continue;
        starts.indices.push_back(i);
      }
    }
    starts.offsets.push_back(static_cast<Index>(starts.indices.size()));
    const double reach = std::abs(q.speed) * *options.horizon_s + options.margin;
    budgets.push_back(std::isfinite(reach) ? std::min(reach, options.max_path_length) : options.max_path_length);
  }
  const CandidateLists reached = bgl::reachable_lists(road, starts, budgets, bgl::ReachOptions{options.lane_change_cost});
  CandidateLists out;
  out.offsets.push_back(0);
  for (std::size_t a = 0; a < queries.size(); ++a) {
    if (queries[a].is_vehicle) {
      const auto list = reached.list(static_cast<Index>(a));
      out.indices.insert(out.indices.end(), list.begin(), list.end());
    } else {
      for (Index i = 0; i < n; ++i)
        if (distance_to_lane_node(g, i, queries[a].position) <= options.pedestrian_radius) out.indices.push_back(i);
    }
    out.offsets.push_back(static_cast<Index>(out.indices.size()));
  }
  return out;
}
#else
;
#endif

/// lane_candidates for every agent of a scenario, from its state at the present step (position, heading by
/// agent_heading, speed |v|, is_vehicle(type)); agents not valid at the present step get empty lists. An unset
/// horizon_s becomes the split's future_steps x dt.
DYNGRAPH_DECL CandidateLists lane_candidates(const LaneGraph& g, const bgl::RoadGraph& road, const Scenario& sc,
                                      CandidateOptions options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  if (!options.horizon_s) options.horizon_s = static_cast<double>(sc.split.future_steps) * sc.split.dt;
  const Index t = sc.split.present_step();
  std::vector<CandidateQuery> queries;
  std::vector<std::size_t> valid_agents;
  for (std::size_t a = 0; a < sc.agents.size(); ++a) {
    const Agent& agent = sc.agents[a];
    if (!agent.is_valid(t)) continue;
    const AgentState& s = agent.at(t);
    queries.push_back({{s.x, s.y}, agent_heading(agent, t), std::hypot(s.vx, s.vy), is_vehicle(agent.type)});
    valid_agents.push_back(a);
  }
  const CandidateLists valid = lane_candidates(g, road, queries, options);
  CandidateLists out;
  out.offsets.assign(sc.agents.size() + 1, 0);
  std::size_t next = 0;
  for (std::size_t a = 0; a < sc.agents.size(); ++a) {
    if (next < valid_agents.size() && valid_agents[next] == a) {
      const auto list = valid.list(static_cast<Index>(next++));
      out.indices.insert(out.indices.end(), list.begin(), list.end());
    }
    out.offsets[a + 1] = static_cast<Index>(out.indices.size());
  }
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast
