// lanelet2 .osm maps: the real test map, hand-built topology, lane-change rules, round trips, malformed input.
#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "bad_input_corpus.hpp"
#include "test_support.hpp"

using namespace dyngraph::forecast;
using namespace dyngraph::forecast::interaction;
using dyngraph::Index;

namespace {
const std::filesystem::path kMap = dyngraph::testing::data_dir() / "interaction/maps/.TestScenarioForScripts.osm";

// A small map in local metres, written by hand as OSM XML through the inverse projection.
struct MapBuilder {
  geo::LocalProjector proj;
  std::string nodes, ways, relations;
  void node(int id, double x, double y) {
    const geo::LatLon g = proj.to_geo(Eigen::Vector2d(x, y));
    char buf[160];
    std::snprintf(buf, sizeof buf, "  <node id=\"%d\" lat=\"%.15f\" lon=\"%.15f\" />\n", id, g.lat, g.lon);
    nodes += buf;
  }
  void way(int id, std::vector<int> refs, const std::string& type, const std::string& subtype = "") {
    ways += "  <way id=\"" + std::to_string(id) + "\">\n";
    for (int r : refs) ways += "    <nd ref=\"" + std::to_string(r) + "\" />\n";
    ways += "    <tag k=\"type\" v=\"" + type + "\" />\n";
    if (!subtype.empty()) ways += "    <tag k=\"subtype\" v=\"" + subtype + "\" />\n";
    ways += "  </way>\n";
  }
  void lanelet(int id, int left, int right, const std::string& subtype = "road") {
    relations += "  <relation id=\"" + std::to_string(id) + "\">\n    <member type=\"way\" ref=\"" +
                 std::to_string(left) + "\" role=\"left\" />\n    <member type=\"way\" ref=\"" + std::to_string(right) +
                 "\" role=\"right\" />\n    <tag k=\"type\" v=\"lanelet\" />\n    <tag k=\"subtype\" v=\"" + subtype +
                 "\" />\n  </relation>\n";
  }
  std::string xml() const { return "<?xml version=\"1.0\"?>\n<osm version=\"0.6\">\n" + nodes + ways + relations + "</osm>\n"; }
};

// Two eastbound lanes side by side (A south, B north, sharing way 31 at y = 3), each continued by a second lane
// (A2, B2) from x = 10 to 20; a crosswalk. `middle` is the subtype of the shared line between A and B.
std::string two_lane_road(const std::string& middle) {
  MapBuilder m;
  int id = 1;
  for (double y : {0.0, 3.0, 6.0})
    for (double x : {0.0, 10.0, 20.0}) m.node(id++, x, y);  // ids 1..9: row y=0 -> 1,2,3; y=3 -> 4,5,6; y=6 -> 7,8,9
  m.node(10, 5.0, 7.0);
  m.node(11, 5.0, 9.0);
  m.node(12, 6.0, 7.0);
  m.node(13, 6.0, 9.0);
  m.way(30, {1, 2}, "road_border");
  m.way(31, {4, 5}, "line_thin", middle);
  m.way(32, {7, 8}, "road_border");
  m.way(33, {3, 2}, "road_border");  // drawn westward: A2's right bound is used reversed
  m.way(34, {5, 6}, "line_thin", "solid");
  m.way(35, {8, 9}, "road_border");
  m.way(36, {10, 11}, "line_thin", "dashed");
  m.way(37, {12, 13}, "line_thin", "dashed");
  m.lanelet(100, 31, 30);        // A: left y=3, right y=0
  m.lanelet(101, 32, 31);        // B: left y=6, right y=3 (way 31 shared, same direction)
  m.lanelet(102, 34, 33);        // A2
  m.lanelet(103, 35, 34);        // B2
  m.lanelet(200, 36, 37, "crosswalk");
  return m.xml();
}

// The bounds of one eastbound lane from x = 0 to 10, right at y and left at y + 3: nodes first_node .. + 3
// (right start, right end, left start, left end), ways first_way (left, dashed) and first_way + 1 (right).
void lane_bounds(MapBuilder& m, int first_node, int first_way, double y) {
  m.node(first_node, 0, y);
  m.node(first_node + 1, 10, y);
  m.node(first_node + 2, 0, y + 3);
  m.node(first_node + 3, 10, y + 3);
  m.way(first_way, {first_node + 2, first_node + 3}, "line_thin", "dashed");
  m.way(first_way + 1, {first_node, first_node + 1}, "road_border");
}

void check_maps_equal(const LaneMap& a, const LaneMap& b, double tol) {
  REQUIRE(a.lanes.size() == b.lanes.size());
  for (std::size_t i = 0; i < a.lanes.size(); ++i) {
    const Lane &p = a.lanes[i], &q = b.lanes[i];
    CAPTURE(p.id);
    CHECK(p.id == q.id);
    CHECK(p.type == q.type);
    CHECK(p.predecessors == q.predecessors);
    CHECK(p.successors == q.successors);
    CHECK(p.left_neighbor == q.left_neighbor);
    CHECK(p.right_neighbor == q.right_neighbor);
    CHECK(p.can_change_left == q.can_change_left);
    CHECK(p.can_change_right == q.can_change_right);
    for (auto [x, y] : {std::pair{&p.left, &q.left}, std::pair{&p.right, &q.right}}) {
      CHECK(x->mark == y->mark);
      CHECK(x->color == y->color);
      CHECK(x->source_id == y->source_id);
      REQUIRE(x->points.rows() == y->points.rows());
      CHECK((x->points - y->points).cwiseAbs().maxCoeff() < tol);
    }
    REQUIRE(p.centerline.rows() == q.centerline.rows());
    CHECK((p.centerline - q.centerline).cwiseAbs().maxCoeff() < tol);
  }
  REQUIRE(a.crosswalks.size() == b.crosswalks.size());
  for (std::size_t i = 0; i < a.crosswalks.size(); ++i) {
    CHECK(a.crosswalks[i].id == b.crosswalks[i].id);
    CHECK((a.crosswalks[i].edge1 - b.crosswalks[i].edge1).cwiseAbs().maxCoeff() < tol);
    CHECK((a.crosswalks[i].edge2 - b.crosswalks[i].edge2).cwiseAbs().maxCoeff() < tol);
  }
}
}  // namespace

TEST_CASE("the real test map: its six nodes project to integer metres") {
  const OsmDocument doc = parse_osm(read_text_file(kMap), kMap.string());
  REQUIRE(doc.nodes.size() == 6);
  const double expected[6][2] = {{1, 1}, {101, 1}, {1, 4}, {101, 4}, {1, 7}, {101, 7}};
  const geo::LocalProjector proj;
  for (std::size_t i = 0; i < 6; ++i) {
    CAPTURE(i);
    CHECK(doc.nodes[i].id == static_cast<std::int64_t>(i + 1));
    const Eigen::Vector2d p = proj.to_local({doc.nodes[i].lat, doc.nodes[i].lon});
    CHECK(std::abs(p.x() - expected[i][0]) < 1e-5);
    CHECK(std::abs(p.y() - expected[i][1]) < 1e-5);
  }
  REQUIRE(doc.ways.size() == 3);
  CHECK(*find_tag(doc.ways[1].tags, "type") == "line_thin");
  CHECK(*find_tag(doc.ways[1].tags, "subtype") == "dashed");
  CHECK(doc.ways[1].node_refs == std::vector<std::int64_t>{3, 4});
  CHECK(doc.ways[1].line == 14);
  REQUIRE(doc.relations.size() == 2);
  CHECK(doc.relations[0].members.size() == 2);
  CHECK(doc.relations[0].members[0].role == "left");
  CHECK(doc.relations[0].members[0].ref == 11);
  CHECK(*find_tag(doc.relations[1].tags, "one_way") == "yes");
}

TEST_CASE("the real test map as a LaneMap") {
  const LaneMap map = read_lanelet2_osm(kMap);
  CHECK(map.name == ".TestScenarioForScripts");
  REQUIRE(map.lanes.size() == 2);
  const Lane& l20 = *map.find(20);
  const Lane& l21 = *map.find(21);
  CHECK(l20.type == LaneType::Vehicle);
  CHECK(l20.left.source_id == 11);
  CHECK(l20.right.source_id == 10);
  CHECK(l21.right.source_id == 12);
  CHECK(l20.left.mark == LaneMark::Dashed);
  CHECK(l20.right.mark == LaneMark::RoadBorder);
  CHECK(l21.right.mark == LaneMark::RoadBorder);
  // Two-point bounds give two-point centrelines halfway between them: y = 2.5 and y = 5.5, where the two cars
  // of vehicle_tracks_000.csv drive.
  REQUIRE(l20.centerline.rows() == 2);
  CHECK(std::abs(l20.centerline(0, 0) - 1.0) < 1e-5);
  CHECK(std::abs(l20.centerline(1, 0) - 101.0) < 1e-5);
  CHECK(std::abs(l20.centerline(0, 1) - 2.5) < 1e-5);
  CHECK(std::abs(l21.centerline(1, 1) - 5.5) < 1e-5);
  // The lanelets share their *left* way, so neither is left of the other; nothing follows anything.
  for (const Lane& l : map.lanes) {
    CHECK(l.successors.empty());
    CHECK(l.predecessors.empty());
    CHECK_FALSE(l.left_neighbor);
    CHECK_FALSE(l.right_neighbor);
    CHECK_FALSE(l.can_change_left);
    CHECK_FALSE(l.can_change_right);
  }
}

TEST_CASE("topology: follows from shared end nodes, left/right from a shared bound, lane changes by line type") {
  const LaneMap map = parse_lanelet2_osm(two_lane_road("dashed"), "road.osm", "road");
  REQUIRE(map.lanes.size() == 4);
  REQUIRE(map.crosswalks.size() == 1);
  CHECK(map.crosswalks[0].id == 200);
  CHECK(std::abs(map.crosswalks[0].edge1(1, 1) - 9.0) < 1e-6);
  const Lane &a = *map.find(100), &b = *map.find(101), &a2 = *map.find(102), &b2 = *map.find(103);
  CHECK(a.successors == std::vector<std::int64_t>{102});
  CHECK(a2.predecessors == std::vector<std::int64_t>{100});
  CHECK(b.successors == std::vector<std::int64_t>{103});
  CHECK(b2.predecessors == std::vector<std::int64_t>{101});
  CHECK(a2.successors.empty());
  CHECK(a.left_neighbor == 101);
  CHECK(b.right_neighbor == 100);
  CHECK_FALSE(a.right_neighbor);
  CHECK_FALSE(b.left_neighbor);
  CHECK(a.can_change_left);   // dashed: both ways
  CHECK(b.can_change_right);
  CHECK(a2.left_neighbor == 103);
  CHECK_FALSE(a2.can_change_left);  // solid
  CHECK_FALSE(b2.can_change_right);
  // A2's right way is drawn westward; the lane uses it reversed, so the bound and centreline run east.
  CHECK(a2.right.points(0, 0) < a2.right.points(1, 0));
  CHECK(a2.right.source_id == 33);
  REQUIRE(a2.centerline.rows() == 2);
  CHECK(std::abs(a2.centerline(0, 0) - 10.0) < 1e-6);
  CHECK(std::abs(a2.centerline(1, 0) - 20.0) < 1e-6);
  CHECK(std::abs(a2.centerline(1, 1) - 1.5) < 1e-6);

  // dashed_solid: dashed on the line's left side (lane B, north): B may move right, A may not move left.
  const LaneMap ds = parse_lanelet2_osm(two_lane_road("dashed_solid"), "road.osm", "road");
  CHECK(ds.find(101)->can_change_right);
  CHECK_FALSE(ds.find(100)->can_change_left);
  const LaneMap sd = parse_lanelet2_osm(two_lane_road("solid_dashed"), "road.osm", "road");
  CHECK_FALSE(sd.find(101)->can_change_right);
  CHECK(sd.find(100)->can_change_left);
}

TEST_CASE("line-type table") {
  CHECK(lane_mark_from_tags({{"type", "line_thick"}, {"subtype", "dashed"}}) == LaneMark::Dashed);
  CHECK(lane_mark_from_tags({{"type", "curbstone"}, {"subtype", "high"}}) == LaneMark::RoadBorder);
  CHECK(lane_mark_from_tags({{"type", "guard_rail"}}) == LaneMark::RoadBorder);
  CHECK(lane_mark_from_tags({{"type", "virtual"}}) == LaneMark::Virtual);
  CHECK(lane_mark_from_tags({{"type", "line_thin"}}) == LaneMark::Unknown);
  CHECK(lane_mark_from_tags({}) == LaneMark::Unknown);
  CHECK(lane_change_allowed(LaneMark::Dashed, true));
  CHECK(lane_change_allowed(LaneMark::Dashed, false));
  CHECK_FALSE(lane_change_allowed(LaneMark::Solid, true));
  CHECK_FALSE(lane_change_allowed(LaneMark::DoubleSolid, false));
  CHECK_FALSE(lane_change_allowed(LaneMark::RoadBorder, true));
  CHECK(lane_change_allowed(LaneMark::DashedSolid, false));
  CHECK_FALSE(lane_change_allowed(LaneMark::DashedSolid, true));
  CHECK(lane_change_allowed(LaneMark::SolidDashed, true));
  for (int m = 0; m <= static_cast<int>(LaneMark::StopLine); ++m)
    for (int c = 0; c <= static_cast<int>(MarkColor::Blue); ++c) {
      const auto mark = static_cast<LaneMark>(m);
      const auto color = static_cast<MarkColor>(c);
      const OsmTags tags = tags_for_lane_mark(mark, color);
      CHECK(lane_mark_from_tags(tags) == mark);
      CHECK(mark_color_from_tags(tags) == color);
    }
}

TEST_CASE("centrelines: arc-length resampling, FJMP's n = min(10, max(M, N)), zero-length chords removed") {
  Polyline left(3, 2), right(4, 2);
  left << 0, 2, 4, 2, 12, 2;               // 12 m long, vertex at 4 m
  right << 0, 0, 0, 0, 6, 0, 12, 0;         // a repeated first point
  const Polyline c = midpoint_centerline(left, right);
  // Distinct counts 3 and 3 -> n = 3: resampled at 0, 6, 12 m on both bounds.
  REQUIRE(c.rows() == 3);
  CHECK(c(1, 0) == doctest::Approx(6.0));
  CHECK(c(1, 1) == doctest::Approx(1.0));
  Polyline l5(11, 2), r2(2, 2);
  for (Index i = 0; i < 11; ++i) l5.row(i) << static_cast<double>(i) * i, 4;  // uneven spacing, 100 m long
  r2 << 0, 0, 100, 0;
  const Polyline c10 = midpoint_centerline(l5, r2);
  REQUIRE(c10.rows() == 10);  // capped at 10
  for (Index k = 0; k < 10; ++k) {
    CHECK(c10(k, 0) == doctest::Approx(100.0 * k / 9.0));
    CHECK(c10(k, 1) == doctest::Approx(2.0));
  }
  Polyline single(2, 2);
  single << 5, 5, 5, 5;
  const Polyline mid = midpoint_centerline(single, r2);  // one distinct point: midpoints with the other bound
  REQUIRE(mid.rows() == 2);
  CHECK(mid(1, 0) == doctest::Approx(52.5));
  CHECK_THROWS_AS(midpoint_centerline(single, single), dyngraph::Error);
}

TEST_CASE("lanelet2 round trips: read -> write -> read equal, write -> read -> write byte-identical") {
  dyngraph::testing::ScratchDir dir("lanelet2-roundtrip");
  for (const LaneMap& original :
       {read_lanelet2_osm(kMap), parse_lanelet2_osm(two_lane_road("dashed_solid"), "road.osm", "road")}) {
    CAPTURE(original.name);
    const auto path = dir.path() / (original.name + "_written.osm");
    write_lanelet2_osm(path, original);
    const LaneMap again = read_lanelet2_osm(path);
    check_maps_equal(original, again, 1e-6);
    CHECK(format_lanelet2_osm(again) == read_text_file(path));
  }
  // A map built in memory (no source ids, a non-default projector origin) survives too.
  LaneMap m;
  m.name = "mem";
  Lane l;
  l.id = 7;
  l.left.points.resize(3, 2);
  l.left.points << 0, 3.5, 50, 3.25, 100, 3.0;
  l.right.points.resize(2, 2);
  l.right.points << 0, 0, 100, 0;
  l.left.mark = LaneMark::SolidDashed;
  l.left.color = MarkColor::Yellow;
  l.right.mark = LaneMark::None;
  l.centerline = midpoint_centerline(l.left.points, l.right.points);
  m.lanes.push_back(l);
  m.validate();
  const geo::LocalProjector proj({48.5, 8.7});
  const std::string xml = format_lanelet2_osm(m, proj);
  const LaneMap back = parse_lanelet2_osm(xml, "mem.osm", "mem", proj);
  REQUIRE(back.lanes.size() == 1);
  CHECK((back.lanes[0].left.points - l.left.points).cwiseAbs().maxCoeff() < 1e-6);
  CHECK(back.lanes[0].left.mark == LaneMark::SolidDashed);
  CHECK(back.lanes[0].left.color == MarkColor::Yellow);
  CHECK(back.lanes[0].right.mark == LaneMark::None);
  CHECK(back.lanes[0].left.source_id > 7);  // fresh ids above every id in use
  CHECK(format_lanelet2_osm(back, proj) == xml);
  // What the format cannot hold is refused.
  LaneMap bad = m;
  bad.lanes[0].type = LaneType::Crosswalk;
  CHECK_THROWS_AS(format_lanelet2_osm(bad), dyngraph::Error);
  bad = m;
  bad.lanes.push_back(l);
  bad.lanes[1].id = 8;
  bad.lanes[0].left.source_id = bad.lanes[1].left.source_id = 50;
  bad.lanes[1].left.points(1, 1) = 9.0;
  CHECK_THROWS_AS(format_lanelet2_osm(bad), dyngraph::Error);
}

TEST_CASE("lanelet2 writer: equal points share a node, numbered at first use, after the bound ways' ids") {
  // Ids by hand: the largest id in use is 5, so lane bounds without a source id get ways 6-9 in lane order,
  // then the points get nodes 10, 11, ... at their first use (lane 1 left, lane 1 right, lane 2 left, lane 2
  // right, then the crosswalk's edges), and each crosswalk edge gets the next id after its new nodes.
  auto polyline = [](std::initializer_list<double> xy) {
    Polyline p(static_cast<Index>(xy.size() / 2), 2);
    Index k = 0;
    for (double v : xy) p(k / 2, k % 2) = v, ++k;
    return p;
  };
  LaneMap m;
  Lane l1;
  l1.id = 1;
  l1.left.points = polyline({0, 3, 10, 3});
  l1.right.points = polyline({0, 0, 10, 0});
  Lane l2;
  l2.id = 2;
  l2.left.points = polyline({0, 0, 10, 0});  // lane 1's right bound again, as another way
  l2.right.points = polyline({0, -3, 10, -3});
  m.lanes = {l1, l2};
  m.crosswalks.push_back({5, polyline({-0.0, 3, 0, -3}), polyline({10, 3, 10, -3})});  // -0 is the node of 0
  const OsmDocument doc = osm_from_lane_map(m, geo::LocalProjector());
  REQUIRE(doc.nodes.size() == 6);
  for (std::size_t i = 0; i < doc.nodes.size(); ++i) CHECK(doc.nodes[i].id == 10 + static_cast<std::int64_t>(i));
  const std::vector<std::pair<std::int64_t, std::vector<std::int64_t>>> ways = {
      {6, {10, 11}}, {7, {12, 13}}, {8, {12, 13}}, {9, {14, 15}}, {16, {10, 14}}, {17, {11, 15}}};
  REQUIRE(doc.ways.size() == ways.size());
  for (std::size_t i = 0; i < ways.size(); ++i) {
    CHECK(doc.ways[i].id == ways[i].first);
    CHECK(doc.ways[i].node_refs == ways[i].second);
  }
  CHECK(doc.ways[4].tags == OsmTags{{"type", "virtual"}});
  REQUIRE(doc.relations.size() == 3);
  const std::int64_t relation_ways[3][3] = {{1, 6, 7}, {2, 8, 9}, {5, 16, 17}};
  for (std::size_t i = 0; i < 3; ++i) {
    const OsmRelation& r = doc.relations[i];
    CHECK(r.id == relation_ways[i][0]);
    REQUIRE(r.members.size() == 2);
    CHECK((r.members[0].type == "way" && r.members[0].ref == relation_ways[i][1] && r.members[0].role == "left"));
    CHECK((r.members[1].type == "way" && r.members[1].ref == relation_ways[i][2] && r.members[1].role == "right"));
    CHECK(r.tags == OsmTags{{"subtype", i == 2 ? "crosswalk" : "road"}, {"type", "lanelet"}});
  }
  const geo::LatLon origin = geo::LocalProjector().to_geo(Eigen::Vector2d(0, 3));
  CHECK(doc.nodes[0].lat == origin.lat);
  CHECK(doc.nodes[0].lon == origin.lon);
}

TEST_CASE("malformed lanelet2 maps: file, line and element named") {
  const std::string head = "<?xml version=\"1.0\"?>\n<osm version=\"0.6\">\n";
  const std::string nodes = "  <node id=\"1\" lat=\"0.0001\" lon=\"0.0001\" />\n"   // line 3
                            "  <node id=\"2\" lat=\"0.0001\" lon=\"0.0002\" />\n"   // line 4
                            "  <node id=\"3\" lat=\"0.0002\" lon=\"0.0001\" />\n"   // line 5
                            "  <node id=\"4\" lat=\"0.0002\" lon=\"0.0002\" />\n";  // line 6
  const std::string ways = "  <way id=\"10\"><nd ref=\"1\" /><nd ref=\"2\" /><tag k=\"type\" v=\"road_border\" /></way>\n"
                           "  <way id=\"11\"><nd ref=\"3\" /><nd ref=\"4\" /></way>\n";  // lines 7, 8
  auto lanelet = [](const std::string& members) {
    return "  <relation id=\"20\">\n" + members + "    <tag k=\"type\" v=\"lanelet\" />\n  </relation>\n";
  };
  const std::string left = "    <member type=\"way\" ref=\"11\" role=\"left\" />\n";
  const std::string right = "    <member type=\"way\" ref=\"10\" role=\"right\" />\n";
  const std::vector<dyngraph::testing::BadFile> corpus = {
      {"not_xml.osm", "<osm><node id=\"1\"", 1, "xml", ""},
      {"root.osm", "<?xml version=\"1.0\"?>\n<map />\n", 1, "osm", "root element"},
      {"lat.osm", head + "  <node id=\"1\" lat=\"abc\" lon=\"0\" />\n</osm>\n", 3, "node 1 lat", "'abc'"},
      {"lat_range.osm", head + "  <node id=\"1\" lat=\"91\" lon=\"0\" />\n</osm>\n", 3, "node 1 lat", "outside"},
      {"lat_nan.osm", head + "  <node id=\"1\" lat=\"nan\" lon=\"0\" />\n</osm>\n", 3, "node 1 lat", "not finite"},
      {"no_lon.osm", head + "  <node id=\"1\" lat=\"0\" />\n</osm>\n", 3, "node 1 lon", "missing attribute"},
      {"negative_id.osm", head + "  <node id=\"-5\" lat=\"x\" lon=\"0\" />\n</osm>\n", 3, "node -5 lat", "'x'"},
      {"no_id.osm", head + "  <way>\n  </way>\n</osm>\n", 3, "way id", "missing attribute"},
      {"tag_without_v.osm", head + "  <node id=\"1\" lat=\"0\" lon=\"0\">\n    <tag k=\"a\" />\n  </node>\n</osm>\n", 4,
       "node 1 tag", "needs attributes k and v"},
      {"dup_node.osm", head + nodes + "  <node id=\"4\" lat=\"0\" lon=\"0\" />\n</osm>\n", 7, "node 4", "duplicate"},
      {"missing_node.osm", head + nodes + "  <way id=\"12\"><nd ref=\"1\" /><nd ref=\"99\" /></way>\n</osm>\n", 7,
       "way 12 nd", "references node 99"},
      {"bad_ref.osm", head + nodes + "  <way id=\"12\">\n    <nd ref=\"x\" />\n  </way>\n</osm>\n", 8, "way 12 nd ref",
       "'x'"},
      {"no_left.osm", head + nodes + ways + lanelet(right) + "</osm>\n", 9, "relation 20 left",
       "needs a left bound"},
      {"no_right.osm", head + nodes + ways + lanelet(left) + "</osm>\n", 9, "relation 20 right",
       "needs a right bound"},
      {"two_lefts.osm", head + nodes + ways + lanelet(left + left + right) + "</osm>\n", 9, "relation 20 left",
       "exactly one left"},
      {"missing_way.osm",
       head + nodes + ways + lanelet(left + "    <member type=\"way\" ref=\"77\" role=\"right\" />\n") + "</osm>\n", 9,
       "relation 20 member", "references way 77"},
      {"missing_regelem.osm",
       head + nodes + ways + lanelet(left + right + "    <member type=\"relation\" ref=\"5\" role=\"regulatory_element\" />\n") +
           "</osm>\n",
       9, "relation 20 member", "references relation 5"},
      {"member_type.osm", head + nodes + ways + lanelet(left + right + "    <member type=\"area\" ref=\"5\" role=\"x\" />\n") +
                              "</osm>\n",
       12, "relation 20 member", "expected node, way or relation"},
      {"short_bound.osm", head + nodes + "  <way id=\"10\"><nd ref=\"1\" /></way>\n" + ways.substr(ways.find("  <way id=\"11\"")) +
                              lanelet(left + right) + "</osm>\n",
       9, "relation 20 right", "fewer than 2 nodes"},
      {"degenerate_bound.osm", head + nodes + "  <way id=\"10\"><nd ref=\"1\" /><nd ref=\"1\" /></way>\n" +
                                   ways.substr(ways.find("  <way id=\"11\"")) + lanelet(left + right) + "</osm>\n",
       9, "relation 20 right", "fewer than 2 distinct points"},
  };
  dyngraph::testing::check_bad_files(corpus, [](const std::filesystem::path& p) { read_lanelet2_osm(p); });
}

TEST_CASE("lanelets sharing end nodes: links stay linear in the map, a hostile pile-up is refused by name") {
  // n lanelets, all with the same two bound ways (A -> B): each ends where all of them start.
  auto pile = [](int n) {
    MapBuilder m;
    lane_bounds(m, 1, 10, 0);
    m.node(5, 20, 0);
    m.node(6, 20, 3);
    for (int i = 0; i < n; ++i) m.lanelet(100 + i, 10, 11);
    return m.xml();
  };
  const std::size_t limit = kMaxLaneletsSharingStart;
  const LaneMap ok = parse_lanelet2_osm(pile(static_cast<int>(limit)), "pile.osm", "pile");
  CHECK(ok.lanes.size() == limit);
  CHECK(ok.lanes[0].successors.empty());  // they end at nodes 2 and 4, nothing starts there
  try {
    parse_lanelet2_osm(pile(20000), "pile.osm", "pile");
    FAIL("accepted 20,000 lanelets on one node pair");
  } catch (const dyngraph::InputError& e) {
    CHECK(e.file() == "pile.osm");
    CHECK(e.field() == "relation " + std::to_string(100 + limit));
    CHECK(e.problem().find("more than 64 lanelets start at nodes 3 and 1 (kMaxLaneletsSharingStart") != std::string::npos);
    CHECK(e.line().has_value());
  }
}

TEST_CASE("lanelets sharing end nodes: of two piles over the limit, the first lanelet beyond it in the file is named") {
  // Pile A (ways 10, 11: start nodes 3 and 1) has 64 lanelets, then pile B (ways 12, 13: start nodes 7 and 5)
  // 65, then A one more: B's 65th (relation 300 + 64) comes before A's 65th (relation 200) in the file.
  MapBuilder m;
  lane_bounds(m, 1, 10, 0);
  lane_bounds(m, 5, 12, 10);
  const auto limit = static_cast<int>(kMaxLaneletsSharingStart);
  for (int i = 0; i < limit; ++i) m.lanelet(100 + i, 10, 11);
  for (int i = 0; i <= limit; ++i) m.lanelet(300 + i, 12, 13);
  m.lanelet(200, 10, 11);
  try {
    parse_lanelet2_osm(m.xml(), "piles.osm", "piles");
    FAIL("accepted 65 lanelets on one node pair");
  } catch (const dyngraph::InputError& e) {
    CHECK(e.field() == "relation " + std::to_string(300 + limit));
    CHECK(e.problem().find("more than 64 lanelets start at nodes 7 and 5 (") != std::string::npos);
  }
}

TEST_CASE("lane_map_from_osm on a document built by hand: a way's missing node is an InputError naming it") {
  // parse_osm refuses such a document; one assembled in code reaches lane_map_from_osm unchecked.
  OsmDocument doc;
  doc.file = "hand.osm";
  doc.nodes = {{1, 0.0, 0.0, {}, 3}, {2, 0.0, 0.0001, {}, 4}, {3, 0.0001, 0.0, {}, 5}};
  doc.ways = {{10, {1, 2}, {}, 6}, {11, {3, 99}, {}, 7}};
  doc.relations = {{20, {{"way", 10, "right"}, {"way", 11, "left"}}, {{"type", "lanelet"}}, 8}};
  doc.index();
  try {
    lane_map_from_osm(doc, geo::LocalProjector(), "hand");
    FAIL("accepted a way with a missing node");
  } catch (const dyngraph::InputError& e) {
    CHECK(e.file() == "hand.osm");
    CHECK(e.line() == std::optional<std::uint64_t>(7));
    CHECK(e.field() == "way 11 nd");
    CHECK(e.problem() == "references node 99, which does not exist");
  }
}
