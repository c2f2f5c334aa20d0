// The traffic simulation: collision-free ground truth (checked with an independent implementation of the
// INTERACTION circle model), consistent kinematics, and the behaviours that make futures multimodal.
#include <doctest/doctest.h>

#include <cmath>
#include <map>
#include <set>
#include <vector>

#include "dyngraph/forecast/synthetic/cases.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using namespace dyngraph::forecast::synthetic;

namespace {

// INTERPRET calculate_collision.py, written from its description: circle centres along the heading, spaced
// d = (l - w) / 2; 2 centres below 4 m, 3 below 8 m, else 5; collision below (w1 + w2) / sqrt(3.8).
std::vector<std::pair<double, double>> centres(const AgentState& s) {
  const double d = (s.length - s.width) / 2;
  std::vector<double> along;
  if (s.length < 4) along = {-d, d};
  else if (s.length < 8) along = {-d, 0, d};
  else along = {-d, -d / 2, 0, d / 2, d};
  std::vector<std::pair<double, double>> out;
  for (double o : along) out.emplace_back(s.x + o * std::cos(s.yaw), s.y + o * std::sin(s.yaw));
  return out;
}

bool collide(const AgentState& a, const AgentState& b) {
  const double threshold = (a.width + b.width) / std::sqrt(3.8);
  for (auto [ax, ay] : centres(a))
    for (auto [bx, by] : centres(b))
      if (std::hypot(ax - bx, ay - by) < threshold) return true;
  return false;
}

/// Counts colliding vehicle pairs over all steps of all cases.
Index collisions(const std::vector<Scenario>& cases) {
  Index n = 0;
  for (const Scenario& sc : cases)
    for (Index t = 0; t < sc.num_steps(); ++t)
      for (std::size_t i = 0; i < sc.agents.size(); ++i)
        for (std::size_t j = i + 1; j < sc.agents.size(); ++j) {
          const Agent &a = sc.agents[i], &b = sc.agents[j];
          if (a.type == AgentType::Car && b.type == AgentType::Car && a.is_valid(t) && b.is_valid(t) &&
              collide(a.at(t), b.at(t)))
            ++n;
        }
  return n;
}

std::vector<Track> run(MapKind kind, const RoadNetwork& net, std::uint64_t seed, Index steps, SimulationStats* stats = nullptr) {
  TrafficSimulation sim(net, seed, default_case_options(kind).simulation);
  for (Index i = 0; i < steps; ++i) sim.step();
  if (stats) *stats = sim.stats();
  return sim.tracks();
}

}  // namespace

TEST_CASE("the independent circle check itself: two 1.8 m wide cars collide below 1.84676 m") {
  AgentState a{0, 0, 0, 0, 0, 4.5, 1.8}, b = a;
  b.y = 1.846;
  CHECK(collide(a, b));
  b.y = 1.848;
  CHECK_FALSE(collide(a, b));
  b.y = 0;
  b.x = 2.7 + 1.846;  // rear circle of b against front circle of a: centres at +-1.35 m
  CHECK(collide(a, b));
  b.x = 2.7 + 1.848;
  CHECK_FALSE(collide(a, b));
}

TEST_CASE("ground truth has no collisions under the INTERACTION circle model, over many seeds") {
  for (MapKind kind : kAllMapKinds) {
    CAPTURE(kind_name(kind));
    const RoadNetwork net = make_map(kind);
    CaseOptions o = default_case_options(kind);
    o.cases_per_run = 15;
    for (std::uint64_t seed = 1; seed <= 16; ++seed) {
      CAPTURE(seed);
      const auto cases = generate_cases(net, nullptr, seed, 30, o);
      REQUIRE(cases.size() == 30);
      CHECK(collisions(cases) == 0);
    }
  }
}

TEST_CASE("recorded kinematics agree: velocity is the backward difference, yaw follows the motion") {
  for (MapKind kind : kAllMapKinds) {
    CAPTURE(kind_name(kind));
    const RoadNetwork net = make_map(kind);
    SimulationStats stats;
    const auto tracks = run(kind, net, 11, 1500, &stats);
    Index moving_steps = 0;
    for (const Track& tr : tracks) {
      const bool car = tr.type == AgentType::Car;
      for (std::size_t t = 1; t < tr.states.size(); ++t) {
        const AgentState &p = tr.states[t - 1], &s = tr.states[t];
        CHECK(s.vx == doctest::Approx((s.x - p.x) / 0.1).epsilon(1e-9).scale(1e-9));
        CHECK(s.vy == doctest::Approx((s.y - p.y) / 0.1).epsilon(1e-9).scale(1e-9));
        if (!car) {
          CHECK(std::isnan(s.yaw));
          continue;
        }
        CHECK(s.length == tr.states[0].length);  // one box per vehicle
        CHECK(s.width == tr.states[0].width);
        const double speed = std::hypot(s.vx, s.vy);
        CHECK(speed < 31.0);  // 25 m/s limit, drivers at most 1.2 times it
        if (speed > 2.0) {
          // On a smooth path the chord from p to s points between the two tangents (small slack for the
          // piecewise-linear centrelines).
          const double motion = std::atan2(s.vy, s.vx);
          const double turn = std::remainder(s.yaw - p.yaw, 2 * std::numbers::pi);
          const double off = std::remainder(motion - p.yaw, 2 * std::numbers::pi);
          CHECK(off >= std::min(0.0, turn) - 0.02);
          CHECK(off <= std::max(0.0, turn) + 0.02);
          ++moving_steps;
        }
      }
    }
    CHECK(moving_steps > 1000);
    CHECK(stats.safety_stops <= stats.vehicles_spawned / 20);  // the behaviour model, not the check, avoids contact
  }
}

TEST_CASE("intersection: drivers from one approach turn left, go straight or turn right; some wait, some go") {
  const RoadNetwork net = make_map(MapKind::Intersection);
  SimulationStats stats;
  const auto tracks = run(MapKind::Intersection, net, 5, 3000, &stats);
  // Arm of a point: which side of the box (centre 1000, 1000) it lies on.
  auto arm = [](double x, double y) {
    const double dx = x - 1000, dy = y - 1000;
    return std::abs(dx) > std::abs(dy) ? (dx < 0 ? 0 : 2) : (dy < 0 ? 1 : 3);
  };
  std::map<int, std::set<int>> exits;
  Index stopped_before_box = 0, never_stopped = 0;
  for (const Track& tr : tracks) {
    const AgentState &a = tr.states.front(), &b = tr.states.back();
    if (std::hypot(b.x - 1000, b.y - 1000) < 70) continue;  // still inside at the end of the run
    exits[arm(a.x, a.y)].insert(arm(b.x, b.y));
    bool stopped = false;
    for (const AgentState& s : tr.states)
      if (std::hypot(s.vx, s.vy) < 0.5 && std::hypot(s.x - 1000, s.y - 1000) < 30) stopped = true;
    (stopped ? stopped_before_box : never_stopped) += 1;
  }
  for (int k = 0; k < 4; ++k) {
    CAPTURE(k);
    CHECK(exits[k].size() == 3);
    CHECK(exits[k].count(k) == 0);  // no U-turns
  }
  CHECK(stopped_before_box > 5);
  CHECK(never_stopped > 5);
  CHECK(stats.yields > 0);
}

TEST_CASE("merge: on-ramp vehicles change onto the main road and leave on it") {
  const RoadNetwork net = make_map(MapKind::Merge);
  SimulationStats stats;
  const auto tracks = run(MapKind::Merge, net, 3, 3000, &stats);
  Index ramp = 0, merged = 0;
  for (const Track& tr : tracks) {
    const AgentState &a = tr.states.front(), &b = tr.states.back();
    if (a.y > 950 - 7.0 || tr.end_step() == 3000) continue;  // entered on the main road, or still driving
    ++ramp;
    if (b.x > 900 + 300 && b.y > 950 - 3.5 && b.y < 950 + 3.5) ++merged;  // left at the end of the main road
  }
  CHECK(ramp > 10);
  CHECK(merged == ramp);
  CHECK(stats.stuck_removed == 0);
  CHECK(stats.lane_changes >= ramp);
}

TEST_CASE("two-lane road: drivers change lanes, in both directions") {
  const RoadNetwork net = make_map(MapKind::LaneChange);
  const auto tracks = run(MapKind::LaneChange, net, 9, 3000);
  const LanePath& right = net.lanes[*net.map.index_of(1001)].path;  // lane ids: 1000 + index, left lane first
  const LanePath& left = net.lanes[*net.map.index_of(1000)].path;
  Index to_left = 0, to_right = 0;
  for (const Track& tr : tracks) {
    // Side of the first and last point within the first straight section (x < 1070).
    int first = 0, last = 0;
    for (const AgentState& s : tr.states) {
      if (s.x > 950 + 118) break;
      const int side = std::abs(right.project(s.x, s.y).d) < std::abs(left.project(s.x, s.y).d) ? -1 : 1;
      if (first == 0) first = side;
      last = side;
    }
    to_left += first == -1 && last == 1;
    to_right += first == 1 && last == -1;
  }
  CHECK(to_left > 0);
  CHECK(to_right > 0);
}

TEST_CASE("crosswalk: pedestrians and cyclists cross, vehicles stop for them") {
  const RoadNetwork net = make_map(MapKind::Crosswalk);
  SimulationStats stats;
  const auto tracks = run(MapKind::Crosswalk, net, 4, 3000, &stats);
  Index crossed = 0, fast = 0;
  for (const Track& tr : tracks) {
    if (tr.type != AgentType::PedestrianOrBicycle) continue;
    const AgentState &a = tr.states.front(), &b = tr.states.back();
    const bool done = (a.y - 940) * (b.y - 940) < 0 && std::abs(b.y - 940) > 3.5;
    crossed += done;
    double top = 0;
    for (const AgentState& s : tr.states) top = std::max(top, std::hypot(s.vx, s.vy));
    fast += top > 2.4;  // cyclists
  }
  CHECK(crossed > 10);
  CHECK(fast > 0);
  CHECK(stats.yields > 0);
}

TEST_CASE("roundabout: traffic enters from every arm and leaves at every arm") {
  const RoadNetwork net = make_map(MapKind::Roundabout);
  const auto tracks = run(MapKind::Roundabout, net, 2, 3000);
  std::set<int> entries, exits;
  auto arm = [](double x, double y) {
    const double dx = x - 1050, dy = y - 980;
    return std::abs(dx) > std::abs(dy) ? (dx > 0 ? 0 : 2) : (dy > 0 ? 1 : 3);
  };
  for (const Track& tr : tracks) {
    const AgentState &a = tr.states.front(), &b = tr.states.back();
    entries.insert(arm(a.x, a.y));
    if (std::hypot(b.x - 1050, b.y - 980) > 70) exits.insert(arm(b.x, b.y));
  }
  CHECK(entries.size() == 4);
  CHECK(exits.size() == 4);
}
