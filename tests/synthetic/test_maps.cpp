// The procedural maps: lanelet2-style topology (shared end points, shared neighbour bounds), line types,
// lane geometry and the INTERACTION-like frame offset.
#include <doctest/doctest.h>

#include <cmath>
#include <set>

#include "dyngraph/forecast/synthetic/maps.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using namespace dyngraph::forecast::synthetic;

namespace {

bool same_point(const Polyline& a, Index i, const Polyline& b, Index j) {
  return a(i, 0) == b(j, 0) && a(i, 1) == b(j, 1);  // bit for bit: lanelet2 joins lanelets by shared point ids
}

const Lane& lane_by_id(const LaneMap& m, std::int64_t id) {
  const Lane* l = m.find(id);
  REQUIRE(l != nullptr);
  return *l;
}

}  // namespace

TEST_CASE("every map validates and joins consecutive lanes at shared bound end points") {
  for (MapKind kind : kAllMapKinds) {
    CAPTURE(kind_name(kind));
    RoadNetwork net = make_map(kind);
    LaneMap& m = net.map;
    CHECK_NOTHROW(m.validate());
    CHECK(m.name == map_name(kind));
    for (const Lane& lane : m.lanes) {
      for (auto sid : lane.successors) {
        const Lane& next = lane_by_id(m, sid);
        CHECK(same_point(lane.left.points, lane.left.points.rows() - 1, next.left.points, 0));
        CHECK(same_point(lane.right.points, lane.right.points.rows() - 1, next.right.points, 0));
        CHECK(std::find(next.predecessors.begin(), next.predecessors.end(), lane.id) != next.predecessors.end());
      }
    }
  }
}

TEST_CASE("lane bounds lie 3.5 m apart, the left one on the left, around a non-zero origin") {
  for (MapKind kind : kAllMapKinds) {
    CAPTURE(kind_name(kind));
    const RoadNetwork net = make_map(kind);
    for (const Lane& lane : net.map.lanes) {
      CAPTURE(lane.id);
      const Polyline& c = lane.centerline;
      REQUIRE(lane.left.points.rows() == c.rows());
      for (Index i = 0; i < c.rows(); ++i) {
        const Index a = std::max<Index>(0, i - 1), b = std::min<Index>(c.rows() - 1, i + 1);
        const double tx = c(b, 0) - c(a, 0), ty = c(b, 1) - c(a, 1);
        const double lx = lane.left.points(i, 0) - c(i, 0), ly = lane.left.points(i, 1) - c(i, 1);
        CHECK(tx * ly - ty * lx > 0);  // left bound to the left of the driving direction
        const double width = std::hypot(lane.left.points(i, 0) - lane.right.points(i, 0),
                                        lane.left.points(i, 1) - lane.right.points(i, 1));
        CHECK(width == doctest::Approx(kLaneWidth).epsilon(0.005));
        // INTERACTION maps sit about 1000 m from the projection origin; so do these.
        CHECK(c(i, 0) > 700.0);
        CHECK(c(i, 1) > 700.0);
      }
    }
  }
}

TEST_CASE("same-direction neighbours share a dashed line; other bounds are solid, virtual or road borders") {
  Index dashed_pairs = 0;
  for (MapKind kind : kAllMapKinds) {
    CAPTURE(kind_name(kind));
    const RoadNetwork net = make_map(kind);
    for (const Lane& lane : net.map.lanes) {
      if (lane.right_neighbor) {
        const Lane& r = lane_by_id(net.map, *lane.right_neighbor);
        REQUIRE(r.left_neighbor);
        CHECK(*r.left_neighbor == lane.id);
        CHECK(lane.right.source_id == r.left.source_id);
        CHECK(lane.right.points == r.left.points);
        CHECK(lane.right.mark == LaneMark::Dashed);
        CHECK(lane.can_change_right);
        CHECK(r.can_change_left);
        ++dashed_pairs;
      } else {
        CHECK(lane.right.mark != LaneMark::Dashed);
        CHECK_FALSE(lane.can_change_right);
      }
      if (!lane.left_neighbor) {
        CHECK(lane.left.mark != LaneMark::Dashed);
        CHECK_FALSE(lane.can_change_left);
      }
    }
  }
  CHECK(dashed_pairs == 3 + 3 + 1);  // two-lane road: 3 sections; merge: 3 main sections + the acceleration lane
}

TEST_CASE("two-way streets: each direction's solid centre line runs over the same points, reversed") {
  const RoadNetwork net = make_map(MapKind::Crosswalk);
  Index opposite = 0;
  for (const Lane& a : net.map.lanes)
    for (const Lane& b : net.map.lanes)
      if (a.id < b.id && a.left.points == b.left.points.colwise().reverse().eval()) {
        CHECK(a.left.mark == LaneMark::Solid);
        CHECK(b.left.mark == LaneMark::Solid);
        CHECK(a.left.source_id != b.left.source_id);  // a lanelet2 lane takes its direction from its left way
        ++opposite;
      }
  CHECK(opposite == 2);
  CHECK(net.map.crosswalks.size() == 2);
  CHECK(net.walks.size() == 2);
  for (const Lane& lane : net.map.lanes) CHECK(net.crosswalk_zones[*net.map.index_of(lane.id)].size() == 1);
}

TEST_CASE("intersection: every approach splits into a left, a straight and a right connector") {
  const RoadNetwork net = make_map(MapKind::Intersection);
  Index approaches = 0;
  for (std::size_t i = 0; i < net.map.lanes.size(); ++i) {
    const Lane& lane = net.map.lanes[i];
    if (!lane.predecessors.empty() || lane.successors.empty()) continue;
    ++approaches;
    std::multiset<int> maneuvers;
    for (auto s : lane.successors) {
      const Index k = *net.map.index_of(s);
      CHECK(net.map.lanes[k].is_intersection);
      CHECK(net.map.lanes[k].left.mark == LaneMark::Virtual);
      maneuvers.insert(static_cast<int>(net.lanes[k].maneuver));
      // The connector's road rank is its approach's: main road (east-west) 2, minor road 1.
      CHECK(net.lanes[k].road_rank == net.lanes[i].road_rank);
    }
    CHECK(maneuvers == std::multiset<int>{0, 1, 2});
  }
  CHECK(approaches == 4);
  CHECK(net.routes.size() == 12);
  // Crossing paths are found as conflicts: the west straight crosses the south straight.
  Index crossings = 0;
  for (const auto& list : net.conflicts)
    for (const Conflict& c : list) crossings += c.kind == ConflictKind::Cross;
  CHECK(crossings > 0);
}

TEST_CASE("roundabout: the circulating lanes form one counter-clockwise cycle with priority") {
  const RoadNetwork net = make_map(MapKind::Roundabout);
  // Start on a circulating lane and keep taking the successor that is circulating too.
  Index start = -1;
  for (std::size_t i = 0; i < net.lanes.size(); ++i)
    if (net.lanes[i].road_rank == 2) start = static_cast<Index>(i);
  REQUIRE(start >= 0);
  Index at = start, steps = 0;
  double swept = 0;
  do {
    Index next = -1;
    for (auto s : net.map.lanes[at].successors)
      if (net.lanes[*net.map.index_of(s)].road_rank == 2) next = *net.map.index_of(s);
    REQUIRE(next >= 0);
    const Polyline& c = net.map.lanes[at].centerline;
    const double cx = 1050.0, cy = 980.0;
    const double a0 = std::atan2(c(0, 1) - cy, c(0, 0) - cx), a1 = std::atan2(c(c.rows() - 1, 1) - cy, c(c.rows() - 1, 0) - cx);
    swept += std::remainder(a1 - a0, 2 * std::numbers::pi);
    at = next;
    ++steps;
  } while (at != start && steps < 20);
  CHECK(steps == 8);
  CHECK(swept == doctest::Approx(2 * std::numbers::pi));  // counter-clockwise, once around
  // Each entry merges into the circle and yields to it.
  Index merges = 0;
  for (std::size_t i = 0; i < net.lanes.size(); ++i)
    for (const Conflict& c : net.conflicts[i])
      if (c.kind == ConflictKind::Merge && net.lanes[i].road_rank == 1) {
        CHECK(net.lanes[c.other].priority() > net.lanes[i].priority());
        ++merges;
      }
  CHECK(merges == 4);
  CHECK(net.routes.size() == 16);  // four entries times four exits
}

TEST_CASE("merge: the on-ramp ends in a dead-end acceleration lane beside the main road") {
  const RoadNetwork net = make_map(MapKind::Merge);
  Index dead_ends = 0;
  for (std::size_t i = 0; i < net.lanes.size(); ++i) {
    if (!net.lanes[i].dead_end) continue;
    ++dead_ends;
    const Lane& accel = net.map.lanes[i];
    CHECK(accel.successors.empty());
    REQUIRE(accel.left_neighbor);
    CHECK(accel.can_change_left);
    CHECK(accel.predecessors.size() == 1);
  }
  CHECK(dead_ends == 1);
  Index dead_routes = 0;
  for (const Route& r : net.routes) dead_routes += r.dead_end;
  CHECK(dead_routes == 1);
  CHECK(net.routes.size() == 3);
}

TEST_CASE("map kinds round-trip through their command-line names") {
  for (MapKind k : kAllMapKinds) CHECK(map_kind_from_name(kind_name(k)) == k);
  CHECK_FALSE(map_kind_from_name("highway").has_value());
}
