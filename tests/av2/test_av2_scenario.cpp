// Argoverse 2 scenarios from parquet: the real av2-api fixture, the same table through other parquet
// encodings, and malformed tables.
#include <cmath>
#include <map>
#include <limits>
#include <string>

#include <doctest/doctest.h>

#include "av2_fixture.hpp"
#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/forecast/parquet.hpp"

namespace av2 = dyngraph::forecast::av2;
namespace pq = dyngraph::forecast::parquet;
using dyngraph::forecast::AgentType;
using dyngraph::forecast::Scenario;
using dyngraph::forecast::TrackCategory;
using av2_test::fixture_dir;
using av2_test::scenario_id;

namespace {

std::filesystem::path fixture_parquet() { return fixture_dir() / ("scenario_" + scenario_id + ".parquet"); }

// Full-precision values of the fixture, decoded by a separate Python decoder (thrift + snappy written
// independently of this library); domain notes §3.5 give the focal state at t = 49 rounded:
// (-421.9219, 1445.4825), heading 1.48960, velocity (0.14990, 1.84606).
void check_focal_state_49(const Scenario& s) {
  const auto* focal = s.find_agent("138951");
  REQUIRE(focal);
  REQUIRE(focal->is_valid(49));
  const auto& st = focal->at(49);
  CHECK(std::abs(st.x - -421.9219115808992) < 1e-9);
  CHECK(std::abs(st.y - 1445.48246131829) < 1e-9);
  CHECK(std::abs(st.yaw - 1.489601601953002) < 1e-9);
  CHECK(std::abs(st.vx - 0.14990454299723557) < 1e-9);
  CHECK(std::abs(st.vy - 1.8460643405343407) < 1e-9);
  // And the rounded values of the domain notes.
  CHECK(std::abs(st.x - -421.9219) < 5e-5);
  CHECK(std::abs(st.y - 1445.4825) < 5e-5);
  CHECK(std::abs(st.yaw - 1.48960) < 5e-6);
  CHECK(std::abs(st.vx - 0.14990) < 5e-6);
  CHECK(std::abs(st.vy - 1.84606) < 5e-6);
}

void check_fixture(const Scenario& s) {
  CHECK(s.id == scenario_id);
  CHECK(s.location == "austin");
  CHECK(s.split.observed_steps == 50);
  CHECK(s.split.future_steps == 60);
  CHECK(s.num_steps() == 110);
  CHECK(s.first_frame == 0);
  CHECK(std::abs(s.first_timestamp_s - 315986559.459579) < 1e-6);
  REQUIRE(s.num_agents() == 58);

  std::map<TrackCategory, int> categories;
  std::map<AgentType, int> types;
  int rows = 0;
  for (const auto& a : s.agents) {
    ++categories[a.roles.category];
    ++types[a.type];
    REQUIRE(a.states.size() == 110);
    for (auto v : a.valid) rows += v;
    CHECK(a.roles.to_predict == (a.roles.category >= TrackCategory::Scored));
    CHECK(a.roles.is_ego == (a.id == "AV"));
  }
  CHECK(rows == 2434);
  CHECK(categories[TrackCategory::Fragment] == 51);
  CHECK(categories[TrackCategory::Unscored] == 5);
  CHECK(categories[TrackCategory::Scored] == 1);
  CHECK(categories[TrackCategory::Focal] == 1);
  CHECK(types[AgentType::Vehicle] == 32);
  CHECK(types[AgentType::Pedestrian] == 12);
  CHECK(types[AgentType::Static] == 8);
  CHECK(types[AgentType::RiderlessBicycle] == 4);
  CHECK(types[AgentType::Background] == 2);

  const auto* focal = s.find_agent("138951");
  const auto* scored = s.find_agent("139344");
  const auto* ego = s.find_agent("AV");
  REQUIRE(focal);
  REQUIRE(scored);
  REQUIRE(ego);
  CHECK(focal->roles.category == TrackCategory::Focal);
  CHECK(focal->type == AgentType::Vehicle);
  CHECK(scored->roles.category == TrackCategory::Scored);
  CHECK(scored->type == AgentType::Vehicle);
  CHECK(ego->roles.is_ego);
  for (int t = 0; t < 110; ++t) {
    CHECK(focal->is_valid(t));
    CHECK(scored->is_valid(t));
    CHECK(ego->is_valid(t));
  }
  check_focal_state_49(s);
  CHECK(std::abs(ego->at(109).x - -428.6008051649256) < 1e-9);
  CHECK(std::abs(ego->at(109).vy - 9.645218023204052) < 1e-9);
  CHECK(std::abs(scored->at(0).y - 1353.0917138269579) < 1e-9);
  CHECK(std::isnan(focal->at(49).length));
}

}  // namespace

TEST_CASE("the real AV2 scenario: tracks, roles, categories, types and the focal state at t = 49") {
  check_fixture(av2::read_scenario(fixture_parquet()));
}

TEST_CASE("the same table written with dictionaries, v2 pages and each codec reads to the same scenario") {
  const pq::Table t = pq::read_parquet(fixture_parquet());
  for (pq::Codec codec : {pq::Codec::Uncompressed, pq::Codec::Gzip, pq::Codec::Zstd}) {
    CAPTURE(pq::to_string(codec));
    pq::WriteOptions opt;
    opt.codec = codec;
    opt.dictionary = true;
    opt.page_version = pq::PageVersion::V2;
    opt.row_group_rows = 1000;
    opt.page_rows = 300;
    pq::Table back = pq::read_parquet_bytes(pq::write_parquet_bytes(t, opt), "rewritten.parquet");
    check_fixture(av2::scenario_from_table(back));
  }
}

TEST_CASE("the scenario directory gives the scenario with its map") {
  av2::MapStats stats;
  const Scenario s = av2::read_scenario_directory(fixture_dir(), &stats);
  CHECK(s.num_agents() == 58);
  REQUIRE(s.map);
  CHECK(s.map->lanes.size() == 71);
  CHECK(stats.dangling_references == 17);
}

namespace {

pq::Column& column(pq::Table& t, const std::string& name) {
  for (auto& c : t.columns)
    if (c.name == name) return c;
  FAIL("no column " << name);
  throw;
}

/// scenario_from_table's error on `t`; checks it names the file and `field_part`.
void check_rejected(const pq::Table& t, const std::string& field_part, const std::string& problem_part) {
  try {
    av2::scenario_from_table(t);
    FAIL("accepted");
  } catch (const dyngraph::InputError& e) {
    CHECK(e.file() == t.source);
    CHECK_MESSAGE(e.field().find(field_part) != std::string::npos, e.what());
    CHECK_MESSAGE(e.problem().find(problem_part) != std::string::npos, e.what());
  }
}

}  // namespace

TEST_CASE("malformed scenario tables are rejected with the row and column") {
  pq::Table t = pq::read_parquet(fixture_parquet());
  SUBCASE("null cell") {
    column(t, "position_x").valid[7] = 0;
    check_rejected(t, "row 7, column 'position_x'", "null");
  }
  SUBCASE("unknown object type") {
    std::get<std::vector<std::string>>(column(t, "object_type").values)[3] = "spaceship";
    check_rejected(t, "row 3, column 'object_type'", "spaceship");
  }
  SUBCASE("timestep out of range") {
    std::get<std::vector<std::int64_t>>(column(t, "timestep").values)[5] = 110;
    check_rejected(t, "row 5, column 'timestep'", "outside");
  }
  SUBCASE("a timestep twice in one track") {
    auto& step = std::get<std::vector<std::int64_t>>(column(t, "timestep").values);
    step[1] = step[0];
    check_rejected(t, "row 1, column 'timestep'", "twice");
  }
  SUBCASE("observed flag inconsistent with the timestep") {
    auto& obs = std::get<std::vector<bool>>(column(t, "observed").values);
    obs[0] = !obs[0];
    check_rejected(t, "row 0, column 'observed'", "expected true exactly below 50");
  }
  SUBCASE("category out of range") {
    std::get<std::vector<std::int64_t>>(column(t, "object_category").values)[2] = 4;
    check_rejected(t, "row 2, column 'object_category'", "outside 0..3");
  }
  SUBCASE("focal track missing") {
    for (auto& f : std::get<std::vector<std::string>>(column(t, "focal_track_id").values)) f = "nobody";
    check_rejected(t, "focal_track_id", "nobody");
  }
  SUBCASE("scenario-level column that changes") {
    std::get<std::vector<std::string>>(column(t, "city").values)[9] = "pittsburgh";
    check_rejected(t, "row 9, column 'city'", "differs");
  }
  SUBCASE("NaN, infinite and absurd states: the rule every reader shares (state_limits.hpp)") {
    auto d = [&](const char* name) -> std::vector<double>& {
      return std::get<std::vector<double>>(column(t, name).values);
    };
    d("position_x")[4] = std::numeric_limits<double>::quiet_NaN();
    check_rejected(t, "row 4, column 'position_x'", "nan is not finite");
    d("position_x")[4] = 0.0;
    d("position_y")[6] = 1e308;
    check_rejected(t, "row 6, column 'position_y'", "1e+308 is outside -1e7..1e7 m");
    d("position_y")[6] = 0.0;
    d("heading")[8] = -std::numeric_limits<double>::infinity();
    check_rejected(t, "row 8, column 'heading'", "-inf is not finite");
    d("heading")[8] = 100.0;
    check_rejected(t, "row 8, column 'heading'", "100 is outside -4 pi..4 pi rad");
    d("heading")[8] = 0.0;
    d("velocity_x")[2] = 5e3;
    check_rejected(t, "row 2, column 'velocity_x'", "5000 is outside -1000..1000 m/s");
  }
  SUBCASE("missing column") {
    t.columns.erase(t.columns.begin() + 5);  // position_x
    check_rejected(t, "position_x", "missing");
  }
  SUBCASE("wrong column type") {
    pq::Column& c = column(t, "heading");
    c.type = pq::PhysicalType::Int64;
    c.values = std::vector<std::int64_t>(c.valid.size(), 0);
    check_rejected(t, "heading", "FLOAT/DOUBLE");
  }
}
