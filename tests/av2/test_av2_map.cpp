// Argoverse 2 static maps: the real av2-api fixture (values read from the JSON with Python's json module),
// hand-built documents for the centreline fallback and the lane-change rule, and malformed documents.
#include <cmath>
#include <string>

#include <doctest/doctest.h>

#include "av2_fixture.hpp"
#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "test_support.hpp"

namespace av2 = dyngraph::forecast::av2;
using dyngraph::forecast::LaneMap;
using dyngraph::forecast::LaneMark;
using dyngraph::forecast::LaneType;
using dyngraph::forecast::MarkColor;
using Json = nlohmann::json;
using av2_test::fixture_dir;
using av2_test::scenario_id;

namespace {

std::filesystem::path fixture_json() {
  return fixture_dir() / ("log_map_archive_" + scenario_id + ".json");
}

Json points(std::initializer_list<std::pair<double, double>> pts) {
  Json a = Json::array();
  for (auto [x, y] : pts) a.push_back({{"x", x}, {"y", y}, {"z", 0.0}});
  return a;
}

Json lane(std::int64_t id, Json left, Json right, const char* left_mark = "DASHED_WHITE",
          const char* right_mark = "SOLID_WHITE") {
  return {{"id", id},
          {"lane_type", "VEHICLE"},
          {"left_lane_boundary", std::move(left)},
          {"right_lane_boundary", std::move(right)},
          {"left_lane_mark_type", left_mark},
          {"right_lane_mark_type", right_mark},
          {"left_neighbor_id", nullptr},
          {"right_neighbor_id", nullptr},
          {"predecessors", Json::array()},
          {"successors", Json::array()},
          {"is_intersection", false}};
}

Json document(Json lanes) {
  Json doc = {{"lane_segments", Json::object()}, {"pedestrian_crossings", Json::object()}, {"drivable_areas", Json::object()}};
  for (auto& l : lanes) doc["lane_segments"][std::to_string(l["id"].get<std::int64_t>())] = l;
  return doc;
}

}  // namespace

TEST_CASE("the real AV2 map: counts, topology with dangling references dropped, marks, lane changes") {
  av2::MapStats stats;
  const LaneMap m = av2::read_map(fixture_json(), &stats);
  CHECK(m.name == scenario_id);
  REQUIRE(m.lanes.size() == 71);
  CHECK(m.crosswalks.size() == 6);
  REQUIRE(m.drivable_areas.size() == 2);
  CHECK(stats.dangling_references == 17);
  int bike = 0, vehicle = 0, intersections = 0;
  for (const auto& l : m.lanes) {
    bike += l.type == LaneType::Bike;
    vehicle += l.type == LaneType::Vehicle;
    intersections += l.is_intersection;
  }
  CHECK(bike == 37);
  CHECK(vehicle == 34);
  CHECK(intersections == 32);
  for (std::size_t i = 1; i < m.lanes.size(); ++i) CHECK(m.lanes[i - 1].id < m.lanes[i].id);

  SUBCASE("lane 205119120 (BIKE)") {
    const auto* l = m.find(205119120);
    REQUIRE(l);
    CHECK(l->type == LaneType::Bike);
    CHECK_FALSE(l->is_intersection);
    CHECK(l->left.mark == LaneMark::Dashed);
    CHECK(l->left.color == MarkColor::Yellow);
    CHECK(l->right.mark == LaneMark::Solid);
    CHECK(l->right.color == MarkColor::White);
    CHECK(l->left_neighbor == 205119290);
    CHECK_FALSE(l->right_neighbor.has_value());
    CHECK(l->predecessors == std::vector<std::int64_t>{205119219});
    CHECK(l->successors == std::vector<std::int64_t>{205119659});
    CHECK(l->can_change_left);
    CHECK_FALSE(l->can_change_right);
    REQUIRE(l->centerline.rows() == 18);
    CHECK(l->centerline(0, 0) == -438.53);
    CHECK(l->centerline(0, 1) == 1317.34);
    CHECK(l->centerline(17, 0) == -435.94);
    CHECK(l->centerline(17, 1) == 1350.0);
    REQUIRE(l->left.points.rows() == 3);
    CHECK(l->left.points(0, 0) == -439.37);
    REQUIRE(l->right.points.rows() == 5);
    CHECK(l->right.points(4, 1) == 1350.0);
  }
  SUBCASE("lane 205119390: double solid yellow to the left, dashed white to the right, dangling predecessor") {
    const auto* l = m.find(205119390);
    REQUIRE(l);
    CHECK(l->left.mark == LaneMark::DoubleSolid);
    CHECK(l->left.color == MarkColor::Yellow);
    CHECK(l->left_neighbor == 205119535);
    CHECK_FALSE(l->can_change_left);
    CHECK(l->right.mark == LaneMark::Dashed);
    CHECK(l->right_neighbor == 205119623);
    CHECK(l->can_change_right);
    CHECK(l->predecessors.empty());  // 205125348 is not in the archive
    CHECK(l->successors == std::vector<std::int64_t>{205119429, 205119692});
    CHECK(l->centerline.rows() == 12);
  }
  SUBCASE("lane 205119147: its successor 205122582 lies outside the archive") {
    const auto* l = m.find(205119147);
    REQUIRE(l);
    CHECK(l->successors.empty());
    CHECK(l->predecessors == std::vector<std::int64_t>{205119290});
    CHECK(l->left_neighbor == 205119219);
    CHECK(l->can_change_left);
  }
  SUBCASE("crosswalks and drivable areas") {
    const auto& c = m.crosswalks[0];
    CHECK(c.id == 13294505);
    REQUIRE(c.edge1.rows() == 2);
    CHECK(c.edge1(0, 0) == -435.15);
    CHECK(c.edge2(1, 1) == 1462.08);
    CHECK(m.crosswalks[5].id == 13295428);
    CHECK(m.drivable_areas[0].id == 11055391);
    CHECK(m.drivable_areas[0].boundary.rows() == 153);
    CHECK(m.drivable_areas[1].boundary.rows() == 105);
    CHECK(m.drivable_areas[1].boundary(0, 0) == -360.0);
    CHECK(m.drivable_areas[1].boundary(0, 1) == 1321.51);
  }
}

TEST_CASE("centreline fallback without a `centerline` field: av2's 10-point midpoint line") {
  SUBCASE("parallel bounds with different vertex counts") {
    const Json doc = document({lane(1, points({{0, 0}, {3, 0}, {9, 0}}), points({{0, 2}, {9, 2}}))});
    const LaneMap m = av2::map_from_json(doc, "t", "t.json");
    const auto& c = m.lanes[0].centerline;
    REQUIRE(c.rows() == 10);
    for (int k = 0; k < 10; ++k) {
      CHECK(c(k, 0) == doctest::Approx(k).epsilon(1e-12));
      CHECK(c(k, 1) == doctest::Approx(1.0).epsilon(1e-12));
    }
  }
  SUBCASE("a repeated point is removed before resampling") {
    const Json doc = document({lane(1, points({{0, 0}, {0, 0}, {9, 0}}), points({{0, 4}, {9, 4}}))});
    const LaneMap m = av2::map_from_json(doc, "t", "t.json");
    const auto& c = m.lanes[0].centerline;
    REQUIRE(c.rows() == 10);
    CHECK(c(4, 0) == doctest::Approx(4.0));
    CHECK(c(4, 1) == doctest::Approx(2.0));
  }
  SUBCASE("a single-point bound: midpoints with each point of the other bound") {
    const Json doc = document({lane(1, points({{5, 5}}), points({{0, 0}, {4, 0}, {8, 0}}))});
    const LaneMap m = av2::map_from_json(doc, "t", "t.json");
    const auto& c = m.lanes[0].centerline;
    REQUIRE(c.rows() == 3);
    CHECK(c(0, 0) == 2.5);
    CHECK(c(1, 0) == 4.5);
    CHECK(c(2, 0) == 6.5);
    CHECK(c(2, 1) == 2.5);
  }
}

TEST_CASE("lane-change permission from the mark of the bound between two neighbours") {
  // Lane 2 has lane 1 on its left and lane 3 on its right.
  auto l1 = lane(1, points({{0, 4}, {9, 4}}), points({{0, 2}, {9, 2}}));
  auto l2 = lane(2, points({{0, 2}, {9, 2}}), points({{0, 0}, {9, 0}}), "SOLID_DASH_YELLOW", "DASH_SOLID_WHITE");
  auto l3 = lane(3, points({{0, 0}, {9, 0}}), points({{0, -2}, {9, -2}}), "DASH_SOLID_WHITE", "NONE");
  l1["right_neighbor_id"] = 2;
  l2["left_neighbor_id"] = 1;
  l2["right_neighbor_id"] = 3;
  l3["left_neighbor_id"] = 2;
  l3["right_neighbor_id"] = 99;  // outside the map: dropped
  l1["right_lane_mark_type"] = "DOUBLE_DASH_WHITE";
  av2::MapStats stats;
  const LaneMap m = av2::map_from_json(document({l1, l2, l3}), "t", "t.json", &stats);
  CHECK(stats.dangling_references == 1);
  const auto* a = m.find(1);
  const auto* b = m.find(2);
  const auto* c = m.find(3);
  CHECK(a->can_change_right);            // double dashed
  CHECK_FALSE(a->can_change_left);       // no neighbour
  CHECK(b->left.mark == LaneMark::SolidDashed);
  CHECK(b->can_change_left);             // the dashed half is on lane 2's side (right of the line)
  CHECK(b->right.mark == LaneMark::DashedSolid);
  CHECK(b->can_change_right);            // the dashed half is on lane 2's side (left of the line)
  CHECK_FALSE(c->can_change_left);       // DASH_SOLID as a left bound: solid on lane 3's side
  CHECK_FALSE(c->right_neighbor.has_value());
  CHECK_FALSE(c->can_change_right);
}

TEST_CASE("malformed map documents throw InputError naming the file and the field") {
  auto rejected = [](const Json& doc, const std::string& field_part) {
    try {
      av2::map_from_json(doc, "t", "bad.json");
      FAIL("accepted");
    } catch (const dyngraph::InputError& e) {
      CHECK(e.file() == "bad.json");
      CHECK_MESSAGE(e.field().find(field_part) != std::string::npos, e.what());
    }
  };
  const Json good = lane(7, points({{0, 0}, {1, 0}}), points({{0, 1}, {1, 1}}));
  SUBCASE("unknown mark type") {
    Json l = good;
    l["left_lane_mark_type"] = "ZIGZAG_PINK";
    rejected(document({l}), "lane_segments[7].left_lane_mark_type");
  }
  SUBCASE("unknown lane type") {
    Json l = good;
    l["lane_type"] = "TRAM";
    rejected(document({l}), "lane_segments[7].lane_type");
  }
  SUBCASE("missing field") {
    Json l = good;
    l.erase("successors");
    rejected(document({l}), "lane_segments[7].successors");
  }
  SUBCASE("a coordinate that is not a number") {
    Json l = good;
    l["right_lane_boundary"][1]["y"] = "one";
    rejected(document({l}), "lane_segments[7].right_lane_boundary[1].y");
  }
  SUBCASE("a degenerate centerline") {
    Json l = good;
    l["centerline"] = points({{3, 3}, {3, 3}});
    rejected(document({l}), "lane_segments[7].centerline");
  }
  SUBCASE("two lanes with one id") {
    Json doc = document({good});
    doc["lane_segments"]["8"] = good;
    rejected(doc, "lane_segments");
  }
  SUBCASE("missing section") {
    Json doc = document({good});
    doc.erase("drivable_areas");
    rejected(doc, "drivable_areas");
  }
  SUBCASE("JSON syntax error: the byte offset") {
    dyngraph::testing::ScratchDir dir("av2map");
    dyngraph::write_file_atomically(dir.path() / "m.json", "{\"lane_segments\": {]}");
    try {
      av2::read_map(dir.path() / "m.json");
      FAIL("accepted");
    } catch (const dyngraph::InputError& e) {
      CHECK(e.byte_offset() == 19u);  // the ']' (offsets are 0-based, as for every reader)
    }
  }
}
