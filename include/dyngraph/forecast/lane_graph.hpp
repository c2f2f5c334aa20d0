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
/// Coordinates are those of the map (apply a SceneFrame to the map first for scene-centric models).
/// Value types; build_* functions are pure and thread-safe.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "dyngraph/core/hetero_graph.hpp"
#include "dyngraph/core/schema.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/error.hpp"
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
inline LaneGraph build_lane_graph(const LaneMap& map_in, const LaneGraphOptions& options = {}) {
  if (!(options.max_cross_distance >= 0))
    throw Error("build_lane_graph: max_cross_distance must be >= 0, got " + std::to_string(options.max_cross_distance));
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
        throw GraphError("build_lane_graph: lane " + std::to_string(lane.id) + " has a zero-length centreline segment " +
                         std::to_string(i));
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

}  // namespace dyngraph::forecast
