// Road graph and the budgeted DFS reachability: hand-computed cases (chains, loops, diamonds, exact budget
// boundaries, lane changes), errors, and Dijkstra on random road graphs as the oracle.
#include <doctest/doctest.h>

#include <functional>
#include <limits>
#include <queue>
#include <random>
#include <string>
#include <vector>

#include "dyngraph/bgl/road_graph.hpp"
#include "dyngraph/edges/candidate_radius.hpp"

using namespace dyngraph;
using bgl::LaneEdge;
using bgl::LaneLink;
using bgl::RoadGraph;

namespace {

std::vector<LaneEdge> successors(std::initializer_list<std::pair<Index, Index>> e) {
  std::vector<LaneEdge> out;
  for (auto [a, b] : e) out.push_back({a, b, LaneLink::successor});
  return out;
}

std::string message_of(const auto& call) {
  try {
    call();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

// Dijkstra over the same path-length rule, as the oracle: dist(start) = 0, successor u -> v adds length(u),
// a lane change adds the lane-change cost.
bgl::Reachable dijkstra(const RoadGraph& g, const std::vector<Index>& starts, double budget,
                        std::optional<double> lane_change) {
  const Index n = g.num_segments();
  std::vector<double> dist(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, Index>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
  for (const Index s : starts) {
    dist[static_cast<std::size_t>(s)] = 0.0;
    heap.push({0.0, s});
  }
  while (!heap.empty()) {
    const auto [d, u] = heap.top();
    heap.pop();
    if (d > dist[static_cast<std::size_t>(u)]) continue;
    auto relax = [&](Index v, double c) {
      if (c < dist[static_cast<std::size_t>(v)]) {
        dist[static_cast<std::size_t>(v)] = c;
        heap.push({c, v});
      }
    };
    for (const Index v : g.neighbours(u, LaneLink::successor)) relax(v, d + g.length(u));
    if (lane_change) {
      for (const Index v : g.neighbours(u, LaneLink::left)) relax(v, d + *lane_change);
      for (const Index v : g.neighbours(u, LaneLink::right)) relax(v, d + *lane_change);
    }
  }
  bgl::Reachable r;
  for (Index v = 0; v < n; ++v) {
    if (dist[static_cast<std::size_t>(v)] <= budget) {
      r.segments.push_back(v);
      r.cost.push_back(dist[static_cast<std::size_t>(v)]);
    }
  }
  return r;
}

}  // namespace

TEST_CASE("a chain: the budget boundary is inclusive") {
  // 0 -> 1 -> 2 -> 3, 10 m each: path lengths 0, 10, 20, 30.
  const RoadGraph g({10, 10, 10, 10}, successors({{0, 1}, {1, 2}, {2, 3}}));
  const std::vector<Index> start{0};
  const auto r = bgl::reachable_within(g, start, 20.0);
  CHECK(r.segments == std::vector<Index>{0, 1, 2});
  CHECK(r.cost == std::vector<double>{0, 10, 20});
  CHECK(bgl::reachable_within(g, start, 19.999).segments == std::vector<Index>{0, 1});
  CHECK(bgl::reachable_within(g, start, 0.0).segments == std::vector<Index>{0});
  // Predecessor links are not followed; nothing lies upstream.
  const std::vector<Index> from2{2};
  CHECK(bgl::reachable_within(g, from2, 100.0).segments == std::vector<Index>{2, 3});
}

TEST_CASE("a loop terminates and keeps the first (cheapest) visit") {
  // 0 -> 1 -> 2 -> 0, lengths 1, 2, 3: from 0 the path lengths are 0, 1, 3; the loop back costs 6 > 0.
  const RoadGraph g({1, 2, 3}, successors({{0, 1}, {1, 2}, {2, 0}}));
  const std::vector<Index> start{0};
  const auto r = bgl::reachable_within(g, start, 1e9);
  CHECK(r.segments == std::vector<Index>{0, 1, 2});
  CHECK(r.cost == std::vector<double>{0, 1, 3});
  // A self loop.
  const RoadGraph self({5}, successors({{0, 0}}));
  CHECK(bgl::reachable_within(self, start, 100.0).cost == std::vector<double>{0});
}

TEST_CASE("a diamond: the cheaper branch found second still extends the reach") {
  // 0 -> 1 -> 3 and 0 -> 2 -> 3 -> 4. Lengths: 0: 1, 1: 10, 2: 1, 3: 5. Depth-first visits branch 1 first and
  // reaches 3 at 11, 4 at 16; branch 2 reaches 3 at 2, so 4 must be at 7.
  const RoadGraph g({1, 10, 1, 5, 1}, successors({{0, 1}, {0, 2}, {1, 3}, {2, 3}, {3, 4}}));
  const std::vector<Index> start{0};
  const auto r = bgl::reachable_within(g, start, 20.0);
  CHECK(r.segments == std::vector<Index>{0, 1, 2, 3, 4});
  CHECK(r.cost == std::vector<double>{0, 1, 1, 2, 7});
  // Budget 7 exactly: 4 is in; 6.5: out.
  CHECK(bgl::reachable_within(g, start, 7.0).segments == std::vector<Index>{0, 1, 2, 3, 4});
  CHECK(bgl::reachable_within(g, start, 6.5).segments == std::vector<Index>{0, 1, 2, 3});
}

TEST_CASE("lane changes only when enabled, at their own cost") {
  // Two parallel lanes: 0 -> 1 -> 2 and 3 -> 4 -> 5, 10 m each; 0 has 3 on its left, 4 has 1 on its right.
  std::vector<LaneEdge> e = successors({{0, 1}, {1, 2}, {3, 4}, {4, 5}});
  e.push_back({0, 3, LaneLink::left});
  e.push_back({4, 1, LaneLink::right});
  e.push_back({1, 0, LaneLink::predecessor});
  const RoadGraph g({10, 10, 10, 10, 10, 10}, e);
  CHECK(g.num_links(LaneLink::left) == 1);
  CHECK(g.num_links(LaneLink::predecessor) == 1);
  CHECK(g.neighbours(0, LaneLink::successor).size() == 1);
  const std::vector<Index> start{0};
  CHECK(bgl::reachable_within(g, start, 15.0).segments == std::vector<Index>{0, 1});
  const auto r = bgl::reachable_within(g, start, 15.0, {.lane_change_cost = 2.0});
  // 3 at 2 (change), 4 at 12; 5 at 22 and 2 at 20 are beyond 15.
  CHECK(r.segments == std::vector<Index>{0, 1, 3, 4});
  CHECK(r.cost == std::vector<double>{0, 10, 2, 12});
}

TEST_CASE("bad road graphs and bad queries are clear errors") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(message_of([&] { RoadGraph({1, nan}, {}); }) ==
        "RoadGraph: lengths[1]: is nan; expected a finite length >= 0 in metres");
  CHECK(message_of([&] { RoadGraph({1, -2}, {}); }) ==
        "RoadGraph: lengths[1]: is -2.000000; expected a finite length >= 0 in metres");
  CHECK(message_of([&] { RoadGraph({1, 1}, successors({{0, 1}, {1, 2}})); }) ==
        "RoadGraph: edges[1]: joins segment 2; expected a segment in [0, 2)");
  CHECK(message_of([&] { RoadGraph({1, 1}, successors({{0, 1}, {0, 1}})); }) ==
        "RoadGraph: edges: link successor 0 -> 1 is listed twice; expected each (from, to, link) once");
  const RoadGraph g({1, 1}, successors({{0, 1}}));
  const std::vector<Index> bad{0, 7};
  CHECK(message_of([&] { bgl::reachable_within(g, bad, 1.0); }) ==
        "reachable_within: starts[1]: is 7; expected a segment in [0, 2)");
  const std::vector<Index> ok{0};
  CHECK(message_of([&] { bgl::reachable_within(g, ok, -1.0); }) ==
        "reachable_within: budget: is -1.000000; expected a finite length >= 0 in metres");
  CHECK(message_of([&] { bgl::reachable_within(g, ok, 1.0, {.lane_change_cost = nan}); }) ==
        "reachable_within: lane_change_cost: is nan; expected a finite length >= 0 in metres");
  const CandidateLists starts{{0, 1}, {0}};
  const std::vector<double> budgets{1.0, 2.0};
  CHECK(message_of([&] { bgl::reachable_lists(g, starts, budgets); }) ==
        "reachable_lists: budgets: has 2 entries; expected 1 (one per start list)");
  CHECK(bgl::reachable_within(RoadGraph(), {}, 1.0).segments.empty());
}

TEST_CASE("budgeted DFS equals Dijkstra on random road graphs") {
  for (unsigned seed = 0; seed < 300; ++seed) {
    CAPTURE(seed);
    std::mt19937_64 rng(seed);
    const Index n = 1 + static_cast<Index>(rng() % 40);
    std::vector<double> lengths(static_cast<std::size_t>(n));
    // Integer lengths (exact boundaries, zero-length segments) or real ones.
    const bool integral = seed % 2 == 0;
    std::uniform_real_distribution<double> real(0.0, 20.0);
    for (auto& l : lengths) l = integral ? static_cast<double>(rng() % 6) : real(rng);
    std::vector<LaneEdge> edges;
    std::vector<char> used(static_cast<std::size_t>(n * n * 4), 0);
    const Index m = static_cast<Index>(rng() % static_cast<std::uint64_t>(3 * n + 1));
    for (Index k = 0; k < m; ++k) {
      const Index a = static_cast<Index>(rng() % static_cast<std::uint64_t>(n));
      const Index b = static_cast<Index>(rng() % static_cast<std::uint64_t>(n));
      const auto link = static_cast<LaneLink>(rng() % 4);
      char& u = used[static_cast<std::size_t>((a * n + b) * 4 + static_cast<Index>(link))];
      if (u) continue;
      u = 1;
      edges.push_back({a, b, link});
    }
    const RoadGraph g(lengths, edges);
    std::vector<Index> starts;
    for (Index k = 0, ks = 1 + static_cast<Index>(rng() % 3); k < ks; ++k)
      starts.push_back(static_cast<Index>(rng() % static_cast<std::uint64_t>(n)));
    const double budget = integral ? static_cast<double>(rng() % 25) : real(rng) * 3.0;
    for (const std::optional<double> lc : {std::optional<double>{}, std::optional<double>{integral ? 1.0 : 0.7}}) {
      const auto r = bgl::reachable_within(g, starts, budget, {.lane_change_cost = lc});
      const auto ref = dijkstra(g, starts, budget, lc);
      CHECK(r.segments == ref.segments);
      CHECK(r.cost == ref.cost);
    }
  }
}

TEST_CASE("reachable_lists gives one sorted candidate list per agent, ready for candidate_radius_edges") {
  // A chain of 2 m segments along x: 0 -> 1 -> ... -> 9, centres at x = 2 i.
  std::vector<double> lengths(10, 2.0);
  std::vector<LaneEdge> e;
  for (Index i = 0; i + 1 < 10; ++i) e.push_back({i, i + 1, LaneLink::successor});
  const RoadGraph g(lengths, e);
  const CandidateLists starts{{0, 1, 3, 3}, {0, 6, 2}};  // agent 0 starts at segment 0; agent 1 at 6 or 2; agent 2 none
  const std::vector<double> budgets{4.0, 3.0, 50.0};
  const CandidateLists lists = bgl::reachable_lists(g, starts, budgets);
  // Agent 0: 0 (0 m), 1 (2 m), 2 (4 m). Agent 1: from 2: 2, 3 (2 m); from 6: 6, 7 (2 m); 8 at 4 m > 3.
  CHECK(lists.offsets == std::vector<Index>{0, 3, 7, 7});
  CHECK(lists.indices == std::vector<Index>{0, 1, 2, 2, 3, 6, 7});
  for (Index i = 0; i < 3; ++i) {
    const auto one = bgl::reachable_within(g, starts.list(i), budgets[static_cast<std::size_t>(i)]);
    const auto l = lists.list(i);
    CHECK(std::vector<Index>(l.begin(), l.end()) == one.segments);
  }
  Coordinates lanes(10, 2), agents(3, 2);
  for (Index i = 0; i < 10; ++i) lanes.row(i) << 2.0 * static_cast<double>(i), 0.0;
  agents << 0.0, 1.0, 14.0, 0.0, 5.0, 5.0;
  // Lane -> agent edges within L1 3 m among the candidates: agent 0 at (0, 1) sees segment 0 (1 m) and 1
  // (3 m, on the boundary), not 2 (5 m); agent 1 at x = 14 sees 6 (2 m) and 7 (0 m), not 2 or 3; segment 8
  // (2 m away) is no candidate. Agent 2 has no candidates.
  const EdgeList edges = candidate_radius_edges(lanes, agents, lists, {.radius = 3.0, .metric = Metric::l1});
  CHECK(edges.src == std::vector<Index>{0, 1, 6, 7});
  CHECK(edges.dst == std::vector<Index>{0, 0, 1, 1});
  CHECK(edges.distance == std::vector<double>{1, 3, 2, 0});
}
