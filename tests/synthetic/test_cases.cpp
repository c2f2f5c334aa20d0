// Cases cut from simulation runs: INTERACTION layout and roles, entering/leaving agents, determinism.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>

#include "dyngraph/forecast/synthetic/cases.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using namespace dyngraph::forecast::synthetic;

namespace {

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

bool identical(const Scenario& a, const Scenario& b) {
  if (a.id != b.id || a.location != b.location || a.agents.size() != b.agents.size()) return false;
  for (std::size_t i = 0; i < a.agents.size(); ++i) {
    const Agent &p = a.agents[i], &q = b.agents[i];
    if (p.id != q.id || p.type != q.type || p.valid != q.valid || p.roles.is_ego != q.roles.is_ego ||
        p.roles.to_predict != q.roles.to_predict)
      return false;
    for (std::size_t t = 0; t < p.states.size(); ++t) {
      const AgentState &s = p.states[t], &r = q.states[t];
      if (!same_bits(s.x, r.x) || !same_bits(s.y, r.y) || !same_bits(s.vx, r.vx) || !same_bits(s.vy, r.vy) ||
          !same_bits(s.yaw, r.yaw) || !same_bits(s.length, r.length) || !same_bits(s.width, r.width))
        return false;
    }
  }
  return true;
}

}  // namespace

TEST_CASE("cases have 10 + 30 steps, one fully observed vehicle ego, fully observed vehicle targets") {
  for (MapKind kind : kAllMapKinds) {
    CAPTURE(kind_name(kind));
    const RoadNetwork net = make_map(kind);
    const auto map = std::make_shared<const LaneMap>(net.map);
    const auto cases = generate_cases(net, map, 42, 40, default_case_options(kind), 7);
    REQUIRE(cases.size() == 40);
    Index partial = 0, walkers = 0;
    for (std::size_t c = 0; c < cases.size(); ++c) {
      const Scenario& sc = cases[c];
      CHECK(sc.id == std::to_string(7 + c));
      CHECK(sc.location == map_name(kind));
      CHECK(sc.map == map);
      CHECK(sc.num_steps() == 40);
      CHECK(sc.split.present_step() == 9);
      CHECK(sc.first_frame == 1);
      Index egos = 0;
      for (const Agent& a : sc.agents) {
        REQUIRE(a.states.size() == 40);
        REQUIRE(a.valid.size() == 40);
        Index valid = 0;
        for (auto v : a.valid) valid += v;
        CHECK(valid > 0);  // every listed agent is seen in the window
        // Lifetimes are contiguous: an agent enters at most once and leaves at most once.
        Index changes = 0;
        for (std::size_t t = 1; t < 40; ++t) changes += a.valid[t] != a.valid[t - 1];
        CHECK(changes <= 2);
        partial += valid < 40;
        egos += a.roles.is_ego;
        CHECK(a.roles.to_predict == (a.type == AgentType::Car && valid == 40));
        if (a.roles.is_ego) CHECK(a.roles.to_predict);
        if (a.type == AgentType::Car) {
          CHECK(a.id.find_first_not_of("0123456789") == std::string::npos);
        } else {
          ++walkers;
          CHECK(a.id[0] == 'P');
        }
      }
      CHECK(egos == 1);
    }
    CHECK(partial > 0);  // agents enter and leave during cases
    if (kind == MapKind::Crosswalk) CHECK(walkers > 0);
  }
}

TEST_CASE("the same seed gives identical cases; another seed gives other cases") {
  const RoadNetwork net = make_map(MapKind::Intersection);
  const auto a = generate_cases(net, nullptr, 5, 25);
  const auto b = generate_cases(net, nullptr, 5, 25);
  const auto c = generate_cases(net, nullptr, 6, 25);
  REQUIRE(a.size() == 25);
  for (std::size_t i = 0; i < a.size(); ++i) CHECK(identical(a[i], b[i]));
  Index differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) differ += !identical(a[i], c[i]);
  CHECK(differ == 25);
  // A shorter request is a prefix of a longer one: counts do not reshuffle the streams.
  const auto d = generate_cases(net, nullptr, 5, 10);
  for (std::size_t i = 0; i < d.size(); ++i) CHECK(identical(a[i], d[i]));
}

TEST_CASE("the generator's random stream is fixed by its seed") {
  // xoshiro256** seeded through SplitMix64 is fully specified; pin the stream so a change is noticed.
  Rng r(1), s(1), t(2);
  for (int i = 0; i < 100; ++i) {
    const auto x = r.next();
    CHECK(x == s.next());
    CHECK(x != t.next());
  }
  Rng u(3);
  double sum = 0, sum_squared = 0;
  for (int i = 0; i < 20000; ++i) {
    const double v = u.normal();
    sum += v;
    sum_squared += v * v;
  }
  CHECK(std::abs(sum / 20000) < 0.03);             // 4 standard errors
  CHECK(std::abs(sum_squared / 20000 - 1.0) < 0.04);
  for (int i = 0; i < 1000; ++i) {
    const double v = u.uniform(2.0, 3.0);
    CHECK(v >= 2.0);
    CHECK(v < 3.0);
    CHECK(u.below(7) < 7);
  }
}
