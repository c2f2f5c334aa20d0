// Model inputs of a scenario: hand-computed feature rows of a small scenario, the row mapping of targets and
// candidates, errors, the exact inverse of to_prediction, and the real INTERACTION and AV2 fixtures.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/forecast/scene_inputs.hpp"
#include "test_support.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = std::numbers::pi;

AgentState state(double x, double y, double vx, double vy, double yaw = kNaN, double length = kNaN,
                 double width = kNaN) {
  return {x, y, vx, vy, yaw, length, width};
}

Agent agent(std::string id, AgentType type, std::vector<std::pair<Index, AgentState>> steps, Index num_steps) {
  Agent a;
  a.id = std::move(id);
  a.type = type;
  a.states.assign(static_cast<std::size_t>(num_steps), AgentState{});
  a.valid.assign(static_cast<std::size_t>(num_steps), 0);
  for (const auto& [s, st] : steps) {
    a.states[static_cast<std::size_t>(s)] = st;
    a.valid[static_cast<std::size_t>(s)] = 1;
  }
  return a;
}

// 3 observed + 2 future steps. Agent 0 ("late") appears only in the future, so model row i is scenario agent
// i + 1. The car (nearest the centroid of the present positions, heading north at (10, 5)) defines the frame:
// origin (10, 5), theta = -pi/2, so p' = (y - 5, 10 - x) and v' = (vy, -vx). The car misses step 1; the
// pedestrian misses step 0 and has no yaw or box; the cyclist stands still, yaw 0 (east), no box.
// The map: one lane north along x = 10, two 20 m segments.
Scenario small_scenario() {
  Scenario sc;
  sc.id = "7";
  sc.location = "HAND";
  sc.split = {3, 2, 0.1};
  const Index n = 5;
  sc.agents.push_back(agent("late", AgentType::Car, {{3, state(0, 0, 10, 0, 0, 4, 2)}, {4, state(1, 0, 10, 0, 0, 4, 2)}}, n));
  sc.agents.push_back(agent("car", AgentType::Car,
                            {{0, state(10, 3, 0, 10, kPi / 2, 4.5, 1.8)},
                             {2, state(10, 5, 0, 10, kPi / 2, 4.5, 1.8)},
                             {3, state(10, 6, 0, 10, kPi / 2, 4.5, 1.8)},
                             {4, state(10, 7, 0, 10, kPi / 2, 4.5, 1.8)}},
                            n));
  sc.agents.push_back(agent("P1", AgentType::PedestrianOrBicycle, {{1, state(14, 5, 0, 2)}, {2, state(15, 6, 10, 10)}}, n));
  std::vector<std::pair<Index, AgentState>> still;
  for (Index s = 0; s < n; ++s) still.emplace_back(s, state(10, 9, 0, 0, 0));
  sc.agents.push_back(agent("C", AgentType::Cyclist, still, n));
  sc.agents[1].roles.to_predict = true;
  sc.agents[3].roles.to_predict = true;
  auto map = std::make_shared<LaneMap>();
  map->name = "hand";
  Lane lane;
  lane.id = 1;
  lane.centerline.resize(3, 2);
  lane.centerline << 10, 0, 10, 20, 10, 40;
  map->lanes = {lane};
  map->validate();
  sc.map = map;
  return sc;
}

std::vector<float> row(const RowMatrix<float>& m, Index r) { return {m.row(r).begin(), m.row(r).end()}; }

void check_row(const RowMatrix<float>& m, Index r, const std::vector<double>& expected) {
  REQUIRE(expected.size() == static_cast<std::size_t>(kAgentStepFeatureCount));
  const auto got = row(m, r);
  for (std::size_t c = 0; c < expected.size(); ++c) {
    INFO("row " << r << " column " << c);
    CHECK(got[c] == doctest::Approx(expected[c]).epsilon(1e-6));
  }
}

std::vector<Index> list_of(const CandidateLists& c, Index i) { return {c.list(i).begin(), c.list(i).end()}; }

std::string scene_inputs_error(const Scenario& sc, const SceneInputOptions& options = {}) {
  LaneGraphCache cache;
  try {
    make_scene_inputs(sc, cache, options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("agent classes of the type one-hot") {
  CHECK(agent_class(AgentType::Car) == AgentClass::Vehicle);
  CHECK(agent_class(AgentType::Bus) == AgentClass::Vehicle);
  CHECK(agent_class(AgentType::PedestrianOrBicycle) == AgentClass::Pedestrian);
  CHECK(agent_class(AgentType::Pedestrian) == AgentClass::Pedestrian);
  CHECK(agent_class(AgentType::RiderlessBicycle) == AgentClass::Cyclist);
  CHECK(agent_class(AgentType::Cyclist) == AgentClass::Cyclist);
  CHECK(agent_class(AgentType::Static) == AgentClass::Other);
}

TEST_CASE("hand-built scenario: rows, frame, feature rows, padding, present state and future") {
  const Scenario sc = small_scenario();
  LaneGraphCache cache;
  const SceneInputs in = make_scene_inputs(sc, cache, {});
  CHECK(in.scenario_id == "7");
  CHECK(in.agents == std::vector<Index>{1, 2, 3});
  CHECK(in.targets == std::vector<Index>{0, 2});
  CHECK(in.types == std::vector<AgentType>{AgentType::Car, AgentType::PedestrianOrBicycle, AgentType::Cyclist});
  CHECK(in.frame.origin.x() == 10.0);
  CHECK(in.frame.origin.y() == 5.0);
  CHECK(in.frame.theta == doctest::Approx(-kPi / 2));
  CHECK(in.split.observed_steps == 3);
  CHECK(in.split.future_steps == 2);
  REQUIRE(in.history.rows() == 9);
  REQUIRE(in.history.cols() == kAgentStepFeatureCount);
  const double c45 = std::cos(-kPi / 4), s45 = std::sin(-kPi / 4);
  // Car: (10, 3) -> (-2, 0), v (0, 10) -> (10, 0), yaw 0; step 1 missing; step 2 at (0, 0), dx = 2.
  check_row(in.history, 0, {0, 0, 10, 0, 1, 0, 4.5, 1.8, 1, 0, 0, 0, 1});
  check_row(in.history, 1, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  check_row(in.history, 2, {2, 0, 10, 0, 1, 0, 4.5, 1.8, 1, 0, 0, 0, 1});
  // Pedestrian: step 1 (14, 5) -> (0, -4), heading from velocity (0, 2) (no previous step) = north -> 0 in the
  // frame; step 2 (15, 6) -> (1, -5), heading from the motion (1, 1) = pi/4 -> -pi/4.
  check_row(in.history, 3, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  check_row(in.history, 4, {0, 0, 2, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1});
  check_row(in.history, 5, {1, -1, 10, -10, c45, s45, 0, 0, 0, 1, 0, 0, 1});
  // Cyclist at (10, 9) -> (4, 0), yaw 0 -> -pi/2.
  for (Index s = 0; s < 3; ++s) check_row(in.history, 6 + s, {0, 0, 0, 0, 0, -1, 0, 0, 0, 0, 1, 0, 1});
  ad::Mask padding(3, 3);
  padding << false, true, false, true, false, false, false, false, false;
  CHECK((in.history_padding == padding).all());
  CHECK(in.present(0, 0) == doctest::Approx(0.0));
  CHECK(in.present(1, 0) == doctest::Approx(1.0));
  CHECK(in.present(1, 1) == doctest::Approx(-5.0));
  CHECK(in.present(2, 0) == doctest::Approx(4.0));
  CHECK(in.heading(0, 0) == doctest::Approx(1.0));
  CHECK(in.heading(1, 0) == doctest::Approx(c45));
  CHECK(in.heading(1, 1) == doctest::Approx(s45));
  CHECK(in.heading(2, 1) == doctest::Approx(-1.0));
  CHECK(in.speed(0, 0) == doctest::Approx(10.0));
  CHECK(in.speed(1, 0) == doctest::Approx(std::sqrt(200.0)));
  CHECK(in.speed(2, 0) == 0.0f);
  // Future: the car at (10, 6), (10, 7) -> (1, 0), (2, 0); the pedestrian has none; the cyclist stays at (4, 0).
  REQUIRE(in.has_future());
  REQUIRE(in.future.rows() == 6);
  ad::Mask valid(3, 2);
  valid << true, true, false, false, true, true;
  CHECK((in.future_valid == valid).all());
  CHECK(in.future(0, 0) == doctest::Approx(1.0));
  CHECK(in.future(1, 0) == doctest::Approx(2.0));
  CHECK(in.future(2, 0) == 0.0);
  CHECK(in.future(4, 0) == doctest::Approx(4.0));
  CHECK(std::abs(in.future(4, 1)) < 1e-12);
  // Lanes: the north-bound lane points along +x in the frame; node 0 centred at (10, 10) -> (5, 0).
  REQUIRE(in.lanes.num_nodes() == 2);
  CHECK(in.lanes.centers(0, 0) == doctest::Approx(5.0));
  CHECK(in.lanes.directions(0, 0) == doctest::Approx(1.0));
  CHECK(in.lane_features.rows() == 2);
  CHECK(in.lane_features.cols() == kLaneNodeFeatureCount);
  CHECK(in.lane_features(0, 0) == doctest::Approx(1.0f));
}

TEST_CASE("candidates are per model row, not per scenario agent") {
  const Scenario sc = small_scenario();
  LaneGraphCache cache;
  const SceneInputs in = make_scene_inputs(sc, cache, {});
  REQUIRE(in.candidates.num_lists() == 3);
  // Oracle: the Scenario overload of lane_candidates in the dataset frame (scenario agent order; every agent
  // but "late" is valid at the present step, so agent a's list is row a - 1's).
  const LaneGraph g = build_lane_graph(*sc.map);
  CandidateOptions options;
  options.horizon_s = 0.2;
  const CandidateLists oracle = lane_candidates(g, to_road_graph(g), sc, options);
  for (Index r = 0; r < 3; ++r) CHECK(list_of(in.candidates, r) == list_of(oracle, r + 1));
  CHECK(list_of(oracle, 0).empty());  // "late" is not present: a per-agent list would shift every row
  // Pedestrian at (15, 6): both segments lie within 20 m (5 m and hypot(5, 14) m).
  CHECK(list_of(in.candidates, 1) == std::vector<Index>{0, 1});
  // The car stands on node 0 heading along it: the DFS starts there.
  CHECK(list_of(in.candidates, 0).front() == 0);
  CHECK(cache.size() == 1);
  make_scene_inputs(sc, cache, {});
  CHECK(cache.size() == 1);  // built once per map
}

TEST_CASE("a shorter observed window and horizon") {
  const Scenario sc = small_scenario();
  LaneGraphCache cache;
  SceneInputOptions options;
  options.observed_steps = 2;
  options.future_steps = 1;
  const SceneInputs in = make_scene_inputs(sc, cache, options);
  CHECK(in.agents == std::vector<Index>{1, 2, 3});
  REQUIRE(in.history.rows() == 6);
  // The car's first valid step in the window is step 2: dx = 0 there.
  check_row(in.history, 0, {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0});
  check_row(in.history, 1, {0, 0, 10, 0, 1, 0, 4.5, 1.8, 1, 0, 0, 0, 1});
  CHECK(in.future.rows() == 3);
  CHECK(in.future(0, 0) == doctest::Approx(1.0));
  options.observed_steps = 4;
  CHECK(scene_inputs_error(sc, options).find("observed_steps") != std::string::npos);
}

TEST_CASE("a scenario without a map gets zero lane nodes and empty candidate lists") {
  Scenario sc = small_scenario();
  sc.map = nullptr;
  LaneGraphCache cache;
  const SceneInputs in = make_scene_inputs(sc, cache, {});
  CHECK(in.lanes.num_nodes() == 0);
  CHECK(in.lane_features.rows() == 0);
  REQUIRE(in.candidates.num_lists() == 3);
  CHECK(in.candidates.indices.empty());
}

TEST_CASE("test data without a future: no ground truth") {
  Scenario sc = small_scenario();
  for (Agent& a : sc.agents)
    for (Index s = 3; s < 5; ++s) a.valid[static_cast<std::size_t>(s)] = 0;
  sc.agents.erase(sc.agents.begin());  // "late" is never observed and not a target anyway
  LaneGraphCache cache;
  const SceneInputs in = make_scene_inputs(sc, cache, {});
  CHECK_FALSE(in.has_future());
  CHECK(in.future.rows() == 0);
}

TEST_CASE("bad scenarios: errors name the scenario, agent, step and field") {
  Scenario sc = small_scenario();
  sc.agents[2].states[2].vx = kNaN;
  const std::string nan_error = scene_inputs_error(sc);
  CHECK(nan_error.find("scenario '7'") != std::string::npos);
  CHECK(nan_error.find("agent 'P1' step 2 vx") != std::string::npos);
  sc = small_scenario();
  sc.agents[1].states[3].y = std::numeric_limits<double>::infinity();  // ground truth too
  CHECK(scene_inputs_error(sc).find("agent 'car' step 3 y") != std::string::npos);
  sc = small_scenario();
  sc.agents[3].states[0].length = std::numeric_limits<double>::infinity();
  CHECK(scene_inputs_error(sc).find("agent 'C' step 0 length") != std::string::npos);
  sc = small_scenario();
  sc.agents[0].roles.to_predict = true;  // "late" has no observed step
  const std::string target_error = scene_inputs_error(sc);
  CHECK(target_error.find("scenario '7'") != std::string::npos);
  CHECK(target_error.find("agent 'late'") != std::string::npos);
  Scenario empty = small_scenario();
  empty.agents = {empty.agents[0]};
  empty.agents[0].roles.to_predict = false;
  CHECK(scene_inputs_error(empty).find("scenario '7'") != std::string::npos);
  CHECK(scene_inputs_error(empty).find("no agent has a valid step") != std::string::npos);
}

TEST_CASE("to_prediction is the exact inverse of the scene frame") {
  const Scenario sc = small_scenario();
  LaneGraphCache cache;
  const SceneInputs in = make_scene_inputs(sc, cache, {});
  // Two modes, both the ground truth of the two targets (car row 0, cyclist row 2).
  const Index T = 2;
  Coordinates scene(2 * 2 * T, 2);
  for (Index k = 0; k < 2; ++k)
    for (Index n = 0; n < 2; ++n)
      scene.middleRows((k * 2 + n) * T, T) = in.future.middleRows(in.targets[static_cast<std::size_t>(n)] * T, T);
  const Prediction p = to_prediction(in, scene, Eigen::Vector2d(0.25, 0.75));
  p.validate(&sc);
  CHECK(p.agents == std::vector<Index>{1, 3});
  CHECK(p.probabilities[1] == 0.75);
  for (Index k = 0; k < 2; ++k)
    for (Index n = 0; n < 2; ++n)
      for (Index t = 0; t < T; ++t) {
        const AgentState& truth = sc.agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])].at(3 + t);
        CHECK(std::abs(p.x(k, n, t) - truth.x) < 1e-9);
        CHECK(std::abs(p.y(k, n, t) - truth.y) < 1e-9);
      }
  // Paths of 2 m and 0 m hold the dataset-frame heading at t = 0: north for the car, east for the cyclist.
  REQUIRE(p.has_yaw());
  CHECK(p.yaw[p.row(0, 0, 1)] == doctest::Approx(kPi / 2));
  CHECK(std::abs(p.yaw[p.row(1, 1, 0)]) < 1e-12);
  CHECK_THROWS_AS(to_prediction(in, scene.topRows(3), Eigen::Vector2d(0.5, 0.5)), Error);
  CHECK_THROWS_AS(to_prediction(in, scene, Eigen::VectorXd()), Error);
}

TEST_CASE("the scene frame rule: AV2 ego with a focal track, else INTERACTION") {
  Scenario sc = small_scenario();
  const SceneFrame interaction = scene_frame_for(sc);
  CHECK(interaction.origin.x() == 10.0);
  sc.agents[3].roles.is_ego = true;  // an INTERACTION test file's interesting agent: still the centroid rule
  CHECK(scene_frame_for(sc).origin.y() == 5.0);
  sc.agents[2].roles.category = TrackCategory::Focal;
  const SceneFrame av2 = scene_frame_for(sc);
  CHECK(av2.origin.y() == 9.0);  // the ego, the cyclist at (10, 9) heading east
  CHECK(av2.theta == 0.0);
}

TEST_CASE("the real INTERACTION recording on its map goes through make_scene_inputs") {
  const auto root = testing::data_dir() / "interaction";
  auto map = std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(root / "maps/.TestScenarioForScripts.osm"));
  auto cases = interaction::cut_into_cases(
      interaction::read_track_file(root / "recorded_trackfiles/.TestScenarioForScripts/vehicle_tracks_000.csv"));
  REQUIRE(!cases.empty());
  LaneGraphCache cache;
  for (Scenario& sc : cases) {
    sc.map = map;
    const SceneInputs in = make_scene_inputs(sc, cache, {});
    const auto N = static_cast<Index>(in.agents.size());
    CHECK(N >= 1);
    CHECK(in.history.rows() == N * 10);
    CHECK(in.history.allFinite());
    CHECK(in.history_padding.rows() == N);
    CHECK(in.present.allFinite());
    CHECK(in.heading.allFinite());
    CHECK(in.lanes.num_nodes() == 2);
    CHECK(in.lane_features.allFinite());
    CHECK(in.candidates.num_lists() == N);
    CHECK(!in.targets.empty());
    if (in.has_future()) {
      CHECK(in.future.rows() == N * 30);
      CHECK(in.future.allFinite());
    }
  }
  CHECK(cache.size() == 1);
}

TEST_CASE("the real AV2 scenario goes through make_scene_inputs in the ego frame") {
  const std::string id = "0a1e6f0a-1817-4a98-b02e-db8c9327d151";
  const Scenario sc = av2::read_scenario_directory(testing::data_dir() / "av2/forecasting_scenarios" / id);
  LaneGraphCache cache({6.0, false});
  const SceneInputs in = make_scene_inputs(sc, cache, {});
  const auto N = static_cast<Index>(in.agents.size());
  CHECK(N >= 2);
  CHECK(in.history.rows() == N * 50);
  CHECK(in.history.allFinite());
  CHECK(in.present.allFinite());
  CHECK(in.lanes.num_nodes() > 10);
  CHECK(in.lane_features.allFinite());
  CHECK(in.candidates.num_lists() == N);
  REQUIRE(in.has_future());
  CHECK(in.future.rows() == N * 60);
  CHECK(in.future.allFinite());
  // The ego ("AV") sits at the origin heading +x.
  Index ego_row = -1;
  for (Index i = 0; i < N; ++i)
    if (sc.agents[static_cast<std::size_t>(in.agents[static_cast<std::size_t>(i)])].id == "AV") ego_row = i;
  REQUIRE(ego_row >= 0);
  CHECK(std::abs(in.present(ego_row, 0)) < 1e-9);
  CHECK(in.heading(ego_row, 0) == doctest::Approx(1.0));
  // The focal agent's candidates are not empty on a real map.
  for (std::size_t n = 0; n < in.targets.size(); ++n) {
    const Agent& a = sc.agents[static_cast<std::size_t>(in.agents[static_cast<std::size_t>(in.targets[n])])];
    if (a.roles.category == TrackCategory::Focal) CHECK(!in.candidates.list(in.targets[n]).empty());
  }
}
