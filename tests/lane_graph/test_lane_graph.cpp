// Lane graph: hand-computed nodes and typed edges, a brute-force check of the left/right rule, the HeteroGraph
// conversion, and the graph of the real INTERACTION test map.
#include <doctest/doctest.h>

#include <algorithm>
#include <set>

#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/forecast/lane_graph.hpp"
#include "test_support.hpp"

using namespace dyngraph::forecast;
using dyngraph::CandidateLists;
using dyngraph::Index;

namespace {
Lane lane(std::int64_t id, std::initializer_list<std::pair<double, double>> pts) {
  Lane l;
  l.id = id;
  l.centerline.resize(static_cast<Index>(pts.size()), 2);
  Index i = 0;
  for (auto [x, y] : pts) l.centerline.row(i++) << x, y;
  return l;
}

// A (id 1, two segments) -> B (id 2); C (id 3) is A's left neighbour, 3.5 m north.
LaneMap small_map() {
  LaneMap m;
  m.name = "small";
  Lane a = lane(1, {{0, 0}, {10, 0}, {20, 0}});
  Lane b = lane(2, {{20, 0}, {30, 0}});
  Lane c = lane(3, {{0, 3.5}, {20, 3.5}});
  a.successors = {2};
  b.predecessors = {1};
  a.left_neighbor = 3;
  c.right_neighbor = 1;
  a.can_change_left = true;
  c.is_intersection = true;
  c.type = LaneType::Bus;
  m.lanes = {a, b, c};
  m.validate();
  return m;
}

std::set<std::pair<Index, Index>> pairs(const RoadEdges& e) {
  std::set<std::pair<Index, Index>> s;
  for (Index k = 0; k < e.size(); ++k) s.emplace(e.src[static_cast<std::size_t>(k)], e.dst[static_cast<std::size_t>(k)]);
  return s;
}
using P = std::set<std::pair<Index, Index>>;
}  // namespace

TEST_CASE("nodes are centreline segments with centre, direction, length and lane attributes") {
  const LaneGraph g = build_lane_graph(small_map());
  REQUIRE(g.num_nodes() == 4);
  CHECK(g.num_lanes() == 3);
  CHECK(g.lane_offsets == std::vector<Index>{0, 2, 3, 4});
  CHECK(g.lane_of == std::vector<Index>{0, 0, 1, 2});
  CHECK(g.lane_ids == std::vector<std::int64_t>{1, 2, 3});
  CHECK(g.centers(0, 0) == 5.0);
  CHECK(g.centers(1, 0) == 15.0);
  CHECK(g.centers(2, 0) == 25.0);
  CHECK(g.centers(3, 0) == 10.0);
  CHECK(g.centers(3, 1) == 3.5);
  CHECK(g.lengths == std::vector<double>{10, 10, 10, 20});
  CHECK(g.directions(3, 0) == 1.0);
  CHECK(g.directions(3, 1) == 0.0);
  CHECK(g.can_change_left == std::vector<std::uint8_t>{1, 1, 0, 0});
  CHECK(g.in_intersection == std::vector<std::uint8_t>{0, 0, 0, 1});
  CHECK(g.types[3] == LaneType::Bus);
}

TEST_CASE("typed edges: src is the T-neighbour of dst") {
  const LaneGraph g = build_lane_graph(small_map());
  CHECK(pairs(g.edges_of(RoadEdgeType::Predecessor)) == P{{0, 1}, {1, 2}});
  CHECK(pairs(g.edges_of(RoadEdgeType::Successor)) == P{{1, 0}, {2, 1}});
  // Both segments of A see C's only segment as their left neighbour (6.10 m away); C's segment at (10, 3.5) is
  // equally far from A's two segments and takes the first.
  CHECK(pairs(g.edges_of(RoadEdgeType::Left)) == P{{3, 0}, {3, 1}});
  CHECK(pairs(g.edges_of(RoadEdgeType::Right)) == P{{0, 3}});
  CHECK(pairs(g.lane_edges_of(RoadEdgeType::Predecessor)) == P{{0, 1}});
  CHECK(pairs(g.lane_edges_of(RoadEdgeType::Successor)) == P{{1, 0}});
  CHECK(pairs(g.lane_edges_of(RoadEdgeType::Left)) == P{{2, 0}});
  CHECK(pairs(g.lane_edges_of(RoadEdgeType::Right)) == P{{0, 2}});
  // A 6 m cross distance drops them; requiring permission keeps A's left edges (can_change_left) but drops
  // C's right edge (C may not change right).
  const LaneGraph near = build_lane_graph(small_map(), {6.0, false});
  CHECK(near.edges_of(RoadEdgeType::Left).size() == 0);
  CHECK(near.edges_of(RoadEdgeType::Right).size() == 0);
  const LaneGraph permitted = build_lane_graph(small_map(), {10.0, true});
  CHECK(permitted.edges_of(RoadEdgeType::Left).size() == 2);
  CHECK(permitted.edges_of(RoadEdgeType::Right).size() == 0);
  // One-sided topology (only predecessors listed) gives the same cross-lane edges, once.
  LaneMap one_sided = small_map();
  one_sided.lanes[0].successors.clear();
  const LaneGraph o = build_lane_graph(one_sided);
  CHECK(pairs(o.edges_of(RoadEdgeType::Predecessor)) == P{{0, 1}, {1, 2}});
  LaneMap both = small_map();
  both.lanes[0].successors = {2, 2};
  CHECK(build_lane_graph(both).edges_of(RoadEdgeType::Successor).size() == 2);
}

TEST_CASE("left/right edges against a brute-force nearest-segment oracle on a curved multi-lane road") {
  LaneMap m;
  const int lanes = 3;
  for (int k = 0; k < lanes; ++k) {
    Lane l;
    l.id = 10 + k;
    const int n = 5 + 2 * k;  // different segment counts per lane
    l.centerline.resize(n, 2);
    for (int i = 0; i < n; ++i) {
      const double s = 60.0 * i / (n - 1), r = 100.0 + 3.5 * k;  // concentric arcs
      l.centerline.row(i) << r * std::cos(s / 100.0), r * std::sin(s / 100.0);
    }
    if (k > 0) l.right_neighbor = 10 + k - 1;
    if (k + 1 < lanes) l.left_neighbor = 10 + k + 1;
    m.lanes.push_back(l);
  }
  const double cross = 8.0;
  const LaneGraph g = build_lane_graph(m, {cross, false});
  for (RoadEdgeType t : {RoadEdgeType::Left, RoadEdgeType::Right}) {
    P expected;
    for (Index u = 0; u < g.num_nodes(); ++u) {
      const Lane& lu = m.lanes[static_cast<std::size_t>(g.lane_of[static_cast<std::size_t>(u)])];
      const auto nb = t == RoadEdgeType::Left ? lu.left_neighbor : lu.right_neighbor;
      if (!nb) continue;
      Index best = -1;
      double best_d = 1e300;
      for (Index v = 0; v < g.num_nodes(); ++v) {
        if (g.lane_ids[static_cast<std::size_t>(g.lane_of[static_cast<std::size_t>(v)])] != *nb) continue;
        const double d = (g.centers.row(v) - g.centers.row(u)).norm();
        if (d < best_d) {
          best_d = d;
          best = v;
        }
      }
      if (best_d <= cross) expected.emplace(best, u);
    }
    CHECK(pairs(g.edges_of(t)) == expected);
    CHECK(!expected.empty());
  }
  for (Index i = 0; i < g.num_nodes(); ++i) CHECK(g.directions.row(i).norm() == doctest::Approx(1.0));
}

TEST_CASE("HeteroGraph conversion: lane NodeStore and one RelationStore per road-edge type") {
  const LaneGraph lg = build_lane_graph(small_map());
  const auto hg = to_hetero_graph<float>(lg);
  const auto& nodes = hg.nodes<LaneNode>();
  REQUIRE(nodes.size() == 4);
  CHECK(nodes.coordinates()(2, 0) == 25.0);
  REQUIRE(nodes.features().cols() == kLaneNodeFeatureCount);
  const float expected_row3[] = {1, 0, 20, 1, 0, 0, 0, 0, 1, 0, 0};  // Bus lane in an intersection
  for (Index c = 0; c < kLaneNodeFeatureCount; ++c) CHECK(nodes.features()(3, c) == expected_row3[c]);
  CHECK(nodes.features()(0, 4) == 1.0f);  // can_change_left
  CHECK(nodes.features()(0, 6) == 1.0f);  // Vehicle
  CHECK(nodes.attribute(std::string(kLaneIndexAttribute))(1, 0) == 0.0f);
  CHECK(nodes.attribute(std::string(kLaneIndexAttribute))(3, 0) == 2.0f);
  const auto& left = hg.edges<LaneLeft>();
  CHECK(left.num_edges() == 2);
  CHECK(left.num_src() == 4);
  CHECK(left.in_degree(0) == 1);
  CHECK(left.in_sources(0)[0] == 3);
  CHECK(hg.edges<LanePredecessor>().in_sources(2)[0] == 1);
  CHECK(hg.edges<LaneSuccessor>().num_edges() == 2);
  CHECK(hg.edges<LaneRight>().in_sources(3)[0] == 0);
}

TEST_CASE("bad maps are refused") {
  LaneMap m = small_map();
  m.lanes[0].successors = {99};
  CHECK_THROWS_AS(build_lane_graph(m), dyngraph::GraphError);
  m = small_map();
  m.lanes[1].centerline.row(1) = m.lanes[1].centerline.row(0);
  CHECK_THROWS_AS(build_lane_graph(m), dyngraph::GraphError);
  CHECK_THROWS_AS(build_lane_graph(small_map(), {-1.0, false}), dyngraph::Error);
}

TEST_CASE("the real INTERACTION test map: two one-segment lanes, no road edges") {
  const LaneMap map =
      interaction::read_lanelet2_osm(dyngraph::testing::data_dir() / "interaction/maps/.TestScenarioForScripts.osm");
  const LaneGraph g = build_lane_graph(map);
  REQUIRE(g.num_nodes() == 2);
  CHECK(std::abs(g.centers(0, 0) - 51.0) < 1e-5);
  CHECK(std::abs(g.centers(0, 1) - 2.5) < 1e-5);
  CHECK(std::abs(g.centers(1, 1) - 5.5) < 1e-5);
  CHECK(std::abs(g.lengths[0] - 100.0) < 1e-5);
  for (const auto& e : g.edges) CHECK(e.size() == 0);
}

TEST_CASE("road graph of the lane nodes: successor links follow the driving direction") {
  const LaneGraph g = build_lane_graph(small_map());
  const auto road = to_road_graph(g);
  CHECK(road.num_segments() == 4);
  CHECK(road.length(3) == 20.0);
  CHECK(std::vector<Index>(road.neighbours(0, dyngraph::bgl::LaneLink::successor).begin(),
                           road.neighbours(0, dyngraph::bgl::LaneLink::successor).end()) == std::vector<Index>{1});
  CHECK(road.neighbours(1, dyngraph::bgl::LaneLink::successor)[0] == 2);
  CHECK(road.neighbours(2, dyngraph::bgl::LaneLink::predecessor)[0] == 1);
  CHECK(road.neighbours(0, dyngraph::bgl::LaneLink::left)[0] == 3);
  CHECK(road.neighbours(3, dyngraph::bgl::LaneLink::right)[0] == 0);
  CHECK(road.num_links(dyngraph::bgl::LaneLink::successor) == 2);
}

TEST_CASE("DFS candidates: start segments by distance and heading, budget speed x horizon + margin") {
  const LaneGraph g = build_lane_graph(small_map());
  const auto road = to_road_graph(g);
  CandidateOptions opt;
  opt.horizon_s = 3.0;
  auto list = [&](const CandidateQuery& q, const CandidateOptions& o) {
    const auto c = lane_candidates(g, road, std::span(&q, 1), o);
    REQUIRE(c.num_lists() == 1);
    return std::vector<Index>(c.list(0).begin(), c.list(0).end());
  };
  // Standing still at (2, 0.5) heading east: budget = margin = 10 m. Start: segment 0 (0.5 m away; C's segment
  // is 3 m away, inside r0 = 5 m, and also eastbound). Successor 1 costs 10 (kept), B's segment 20 (dropped).
  CHECK(list({{2, 0.5}, 0.0, 0.0, true}, opt) == std::vector<Index>{0, 1, 3});
  // 5 m/s: budget 25 m reaches B.
  CHECK(list({{2, 0.5}, 0.0, 5.0, true}, opt) == std::vector<Index>{0, 1, 2, 3});
  // The cap bounds the budget.
  CandidateOptions capped = opt;
  capped.max_path_length = 5.0;
  CHECK(list({{2, 0.5}, 0.0, 5.0, true}, capped) == std::vector<Index>{0, 3});
  // Heading west: no segment agrees, no candidates; unknown heading: any direction.
  CHECK(list({{2, 0.5}, std::numbers::pi, 5.0, true}, opt).empty());
  CHECK(list({{2, 0.5}, std::nan(""), 0.0, true}, opt) == std::vector<Index>{0, 1, 3});
  // Far from every lane.
  CHECK(list({{2, 50}, 0.0, 5.0, true}, opt).empty());
  // Lane changes off: only A's own segments and its successors; r0 = 1 m excludes C's segment as a start.
  CandidateOptions no_change = opt;
  no_change.lane_change_cost = std::nullopt;
  no_change.start_radius = 1.0;
  CHECK(list({{2, 0.5}, 0.0, 0.0, true}, no_change) == std::vector<Index>{0, 1});
  // Pedestrians: every segment within 5 m (segment distance, not centre distance).
  CandidateOptions ped = opt;
  ped.pedestrian_radius = 5.0;
  CHECK(list({{10, 1.75}, std::nan(""), 1.0, false}, ped) == std::vector<Index>{0, 1, 3});
  CHECK(distance_to_lane_node(g, 2, {10, 1.75}) == doctest::Approx(std::hypot(10.0, 1.75)));
  CandidateOptions unset;
  CHECK_THROWS_AS(lane_candidates(g, road, std::span<const CandidateQuery>(), unset), dyngraph::Error);
}

TEST_CASE("DFS candidates of the real recording on the real test map") {
  const auto root = dyngraph::testing::data_dir() / "interaction";
  const LaneMap map = interaction::read_lanelet2_osm(root / "maps/.TestScenarioForScripts.osm");
  const auto cases = interaction::cut_into_cases(
      interaction::read_track_file(root / "recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv"));
  REQUIRE(cases.size() == 2);
  const LaneGraph g = build_lane_graph(map);
  const auto road = to_road_graph(g);
  // Case 1: car 1 at (10, 2.5) heading east on lanelet 20; lanelet 21's segment (3 m away) also runs east.
  // Car 2 is not yet present.
  const CandidateLists c1 = lane_candidates(g, road, cases[0]);
  REQUIRE(c1.num_lists() == 2);
  CHECK(std::vector<Index>(c1.list(0).begin(), c1.list(0).end()) == std::vector<Index>{0, 1});
  CHECK(c1.list(1).empty());
  // Case 2: car 2 heads west (psi 3.1415) against both one-way lanelets: no candidates.
  const CandidateLists c2 = lane_candidates(g, road, cases[1]);
  CHECK(c2.list(0).size() == 2);
  CHECK(c2.list(1).empty());
}

namespace {
// Curved lanes without equidistant segments (ties of the nearest-segment rule could break either way after
// rounding): A (id 1) -> B (id 2), C (id 3) left of A, with left/right edges.
LaneMap curved_map() {
  LaneMap m;
  m.name = "curved";
  Lane a = lane(1, {{0, 0}, {10, 0}, {20, 1}});
  Lane b = lane(2, {{20, 1}, {30, 3}});
  Lane c = lane(3, {{0, 3.5}, {7, 3.6}, {19, 4.5}});
  a.successors = {2};
  a.left_neighbor = 3;
  c.right_neighbor = 1;
  c.type = LaneType::Bike;
  m.lanes = {a, b, c};
  m.validate();
  return m;
}

void check_same_lane_graph(const LaneGraph& a, const LaneGraph& b) {
  REQUIRE(a.num_nodes() == b.num_nodes());
  CHECK((a.centers - b.centers).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((a.directions - b.directions).cwiseAbs().maxCoeff() < 1e-9);
  for (std::size_t i = 0; i < a.lengths.size(); ++i) CHECK(std::abs(a.lengths[i] - b.lengths[i]) < 1e-9);
  CHECK(a.types == b.types);
  CHECK(a.in_intersection == b.in_intersection);
  CHECK(a.can_change_left == b.can_change_left);
  CHECK(a.can_change_right == b.can_change_right);
  CHECK(a.lane_of == b.lane_of);
  CHECK(a.lane_offsets == b.lane_offsets);
  CHECK(a.lane_ids == b.lane_ids);
  for (std::size_t t = 0; t < kNumRoadEdgeTypes; ++t) {
    CHECK(a.edges[t].src == b.edges[t].src);
    CHECK(a.edges[t].dst == b.edges[t].dst);
    CHECK(a.lane_edges[t].src == b.lane_edges[t].src);
    CHECK(a.lane_edges[t].dst == b.lane_edges[t].dst);
  }
}
}  // namespace

TEST_CASE("a lane graph transformed into a scene frame equals the graph of the transformed map") {
  const SceneFrame frame{{12.5, -3.0}, 2.1};
  const LaneMap curved = curved_map();
  const LaneGraph g = build_lane_graph(curved);
  REQUIRE(g.edges_of(RoadEdgeType::Left).size() > 0);
  REQUIRE(g.edges_of(RoadEdgeType::Successor).size() > 0);
  check_same_lane_graph(transformed(g, frame), build_lane_graph(frame.map(curved)));
  // Hand check of one node: A's first centre (5, 0) -> R(2.1) (5 - 12.5, 0 + 3).
  const LaneGraph t = transformed(g, frame);
  CHECK(t.centers(0, 0) == doctest::Approx(std::cos(2.1) * -7.5 - std::sin(2.1) * 3.0));
  CHECK(t.centers(0, 1) == doctest::Approx(std::sin(2.1) * -7.5 + std::cos(2.1) * 3.0));
  CHECK(t.directions(0, 0) == doctest::Approx(std::cos(2.1)));
  CHECK(t.directions(0, 1) == doctest::Approx(std::sin(2.1)));
  const LaneMap real =
      interaction::read_lanelet2_osm(dyngraph::testing::data_dir() / "interaction/maps/.TestScenarioForScripts.osm");
  check_same_lane_graph(transformed(build_lane_graph(real), frame), build_lane_graph(frame.map(real)));
}
