// Scene-centric normalisation: hand-computed frames, exact inverses, INTERACTION and AV2 origin rules.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "dyngraph/forecast/scene_frame.hpp"

using namespace dyngraph::forecast;
using dyngraph::Index;
using dyngraph::wrap_angle;
constexpr double kPi = std::numbers::pi;

namespace {
Agent make_agent(const std::string& id, Index steps, AgentType type = AgentType::Car) {
  Agent a;
  a.id = id;
  a.type = type;
  a.states.assign(static_cast<std::size_t>(steps), AgentState{});
  a.valid.assign(static_cast<std::size_t>(steps), 0);
  return a;
}
void set(Agent& a, Index t, double x, double y, double vx, double vy, double yaw) {
  a.states[static_cast<std::size_t>(t)] = {x, y, vx, vy, yaw, 4.0, 1.8};
  a.valid[static_cast<std::size_t>(t)] = 1;
}
}  // namespace

TEST_CASE("wrap_angle maps to (-pi, pi]") {
  CHECK(wrap_angle(kPi) == doctest::Approx(kPi));
  CHECK(wrap_angle(-kPi) == doctest::Approx(kPi));
  CHECK(wrap_angle(3 * kPi / 2) == doctest::Approx(-kPi / 2));
  CHECK(wrap_angle(-7.0) == doctest::Approx(-7.0 + 2 * kPi));
  CHECK(wrap_angle(0.25) == 0.25);
  CHECK(std::isnan(wrap_angle(std::nan(""))));
}

TEST_CASE("hand-computed transforms") {
  // Origin (10, 5), heading 90 degrees: the +y direction becomes +x; a point 2 m ahead is (2, 0).
  const SceneFrame f = SceneFrame::centred_on({10, 5}, kPi / 2);
  const Eigen::Vector2d ahead = f.point({10, 7});
  CHECK(ahead.x() == doctest::Approx(2.0));
  CHECK(std::abs(ahead.y()) < 1e-12);
  const Eigen::Vector2d left = f.point({8, 5});  // 2 m west = 2 m to the left of a northbound agent
  CHECK(std::abs(left.x()) < 1e-12);
  CHECK(left.y() == doctest::Approx(2.0));
  const Eigen::Vector2d v = f.vector({0, 3});
  CHECK(v.x() == doctest::Approx(3.0));
  CHECK(std::abs(v.y()) < 1e-12);
  CHECK(f.yaw(kPi / 2) == doctest::Approx(0.0));
  CHECK(f.yaw(-kPi / 2) == doctest::Approx(kPi));  // wrapped into (-pi, pi]
  CHECK(std::isnan(f.yaw(std::nan(""))));
  const AgentState s = f.state({11, 5, 1, 0, 0.0, 4.5, 2.0});
  CHECK(std::abs(s.x) < 1e-12);
  CHECK(s.y == doctest::Approx(-1.0));
  CHECK(std::abs(s.vx) < 1e-12);
  CHECK(s.vy == doctest::Approx(-1.0));
  CHECK(s.yaw == doctest::Approx(-kPi / 2));
  CHECK(s.length == 4.5);
  CHECK(s.width == 2.0);
}

TEST_CASE("inverse restores points, states and maps to 1e-9") {
  const SceneFrame f = SceneFrame::centred_on({1017.25, 960.5}, 2.4);
  const SceneFrame g = f.inverse();
  for (double x = 900; x < 1100; x += 37.3)
    for (double y = 850; y < 1050; y += 41.9) {
      const Eigen::Vector2d p(x, y);
      CHECK((g.point(f.point(p)) - p).norm() < 1e-9);
      CHECK((f.point(g.point(p)) - p).norm() < 1e-9);
    }
  for (double yaw = -3.1; yaw <= 3.1; yaw += 0.37) {
    const AgentState s{1000, 950, 3.5, -1.25, yaw, 4, 2};
    const AgentState back = g.state(f.state(s));
    CHECK(std::abs(back.x - s.x) < 1e-9);
    CHECK(std::abs(back.y - s.y) < 1e-9);
    CHECK(std::abs(back.vx - s.vx) < 1e-9);
    CHECK(std::abs(back.vy - s.vy) < 1e-9);
    CHECK(std::abs(wrap_angle(back.yaw - s.yaw)) < 1e-9);
  }
  LaneMap m;
  Lane l;
  l.id = 3;
  l.centerline.resize(3, 2);
  l.centerline << 1000, 950, 1010, 955, 1020, 962;
  l.left.points = l.centerline.rowwise() + Eigen::RowVector2d(0, 1.75);
  l.right.points = l.centerline.rowwise() - Eigen::RowVector2d(0, 1.75);
  m.lanes.push_back(l);
  m.crosswalks.push_back({9, l.centerline, l.centerline});
  m.drivable_areas.push_back({4, l.left.points});
  const LaneMap there = f.map(m);
  CHECK(there.find(3) != nullptr);
  CHECK((there.lanes[0].centerline - l.centerline).norm() > 1.0);
  const LaneMap back = g.map(there);
  CHECK((back.lanes[0].centerline - l.centerline).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((back.lanes[0].left.points - l.left.points).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((back.lanes[0].right.points - l.right.points).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((back.crosswalks[0].edge2 - l.centerline).cwiseAbs().maxCoeff() < 1e-9);
  CHECK((back.drivable_areas[0].boundary - l.left.points).cwiseAbs().maxCoeff() < 1e-9);
}

TEST_CASE("INTERACTION frame: the agent nearest the centroid of the present positions, heading to +x") {
  Scenario sc;
  sc.id = "1";
  Agent a = make_agent("1", 40), b = make_agent("2", 40), c = make_agent("P3", 40, AgentType::PedestrianOrBicycle),
        d = make_agent("4", 40);
  set(a, 9, 0, 0, 1, 0, 0.0);
  set(b, 9, 10, 0, 1, 0, 0.0);
  set(c, 8, 4, 3, 0, 0, std::nan(""));  // pedestrian: heading from the displacement 8 -> 9
  set(c, 9, 5, 4, 0, 0, std::nan(""));
  set(d, 5, 100, 100, 0, 0, 0.0);  // not valid at t = 0: ignored
  sc.agents = {a, b, c, d};
  // Centroid of (0,0), (10,0), (5,4) = (5, 4/3); nearest: P3 at distance 8/3 (the cars are 5.17 away).
  const SceneFrame f = interaction_scene_frame(sc);
  CHECK(f.origin.x() == 5.0);
  CHECK(f.origin.y() == 4.0);
  CHECK(f.theta == doctest::Approx(-kPi / 4));
  const Scenario out = f.scenario(sc);
  CHECK(std::abs(out.agents[2].at(9).x) < 1e-12);
  const Eigen::Vector2d step = Eigen::Vector2d(out.agents[2].at(9).x - out.agents[2].at(8).x,
                                               out.agents[2].at(9).y - out.agents[2].at(8).y);
  CHECK(step.x() == doctest::Approx(std::sqrt(2.0)));
  CHECK(std::abs(step.y()) < 1e-12);
  // A car's yaw defines its heading even when the displacement disagrees.
  sc.agents = {a};
  sc.agents[0].states[9].yaw = 1.0;
  CHECK(interaction_scene_frame(sc).theta == -1.0);
  sc.agents[0].valid[9] = 0;
  CHECK_THROWS_AS(interaction_scene_frame(sc), dyngraph::Error);
}

TEST_CASE("AV2 frame: the ego at t = 0") {
  Scenario sc;
  sc.id = "s";
  sc.split = TimeSplit::argoverse2();
  Agent other = make_agent("7", 110), av = make_agent("AV", 110, AgentType::Vehicle);
  set(other, 49, 3, 3, 0, 0, 0.5);
  set(av, 49, -421.9, 1445.5, 0.1, 1.8, 1.4896);
  sc.agents = {other, av};
  const SceneFrame f = av2_scene_frame(sc);
  CHECK(f.origin.x() == -421.9);
  CHECK(f.theta == -1.4896);
  const Scenario out = f.scenario(sc);
  CHECK(std::abs(out.agents[1].at(49).yaw) < 1e-12);
  sc.agents[0].roles.is_ego = true;  // an explicit ego role wins over the id
  CHECK(av2_scene_frame(sc).origin.x() == 3.0);
  sc.agents = {other};
  CHECK_THROWS_AS(av2_scene_frame(sc), dyngraph::Error);
}
