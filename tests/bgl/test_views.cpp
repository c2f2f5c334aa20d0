// Boost.Graph views of heterogeneous graphs: concept checks, BGL algorithms against hand-computed answers and
// brute-force traversals on random graphs.
#include <doctest/doctest.h>

#include <algorithm>
#include <deque>
#include <numeric>
#include <random>
#include <string_view>
#include <vector>

#include <boost/concept/assert.hpp>
#include <boost/graph/breadth_first_search.hpp>
#include <boost/graph/connected_components.hpp>
#include <boost/graph/depth_first_search.hpp>
#include <boost/graph/graph_concepts.hpp>

#include "dyngraph/bgl.hpp"
#include "dyngraph/core.hpp"

using namespace dyngraph;
using bgl::Direction;

namespace {
struct Agent { static constexpr std::string_view name = "agent"; };
struct Lane { static constexpr std::string_view name = "lane"; };
struct Near { static constexpr std::string_view name = "near"; };
struct Candidate { static constexpr std::string_view name = "candidate"; };
struct Next { static constexpr std::string_view name = "next"; };
using AgentNear = Relation<Agent, Near, Agent>;
using LaneToAgent = Relation<Lane, Candidate, Agent>;
using LaneNext = Relation<Lane, Next, Lane>;
using Traffic = Schema<NodeTypes<Agent, Lane>, Relations<AgentNear, LaneToAgent, LaneNext>>;
using Graph = HeteroGraph<Traffic, double>;

using Pairs = std::vector<std::pair<Index, Index>>;

NodeStore<double> nodes(Index n) { return NodeStore<double>::with_coordinates(Coordinates::Zero(n, 2)); }

template <class R>
void set(Graph& g, Index ns, Index nd, const Pairs& e) {
  std::vector<Index> s, d;
  for (auto [a, b] : e) {
    s.push_back(a);
    d.push_back(b);
  }
  RowMatrix<double> attr(static_cast<Index>(e.size()), 1);
  for (Index k = 0; k < attr.rows(); ++k) attr(k, 0) = 100.0 * static_cast<double>(s[static_cast<std::size_t>(k)]) + static_cast<double>(d[static_cast<std::size_t>(k)]);
  g.set_edges<R>(RelationStore<double>::from_edges(ns, nd, s, d, attr));
}

// 3 agents, 6 lanes. Lanes: 0 -> 1 -> 2 -> 0 (a loop), 3 -> 4, 5 alone. Agents: 0 -> 1; lane 3 -> agent 2.
Graph small_graph() {
  Graph g;
  g.set_nodes<Agent>(nodes(3));
  g.set_nodes<Lane>(nodes(6));
  set<LaneNext>(g, 6, 6, {{0, 1}, {1, 2}, {2, 0}, {3, 4}});
  set<AgentNear>(g, 3, 3, {{0, 1}});
  set<LaneToAgent>(g, 6, 3, {{3, 2}});
  return g;
}

struct Recorder : boost::default_bfs_visitor {
  std::vector<Index>* order;
  void discover_vertex(Index v, const auto&) const { order->push_back(v); }
};
struct DfsRecorder : boost::default_dfs_visitor {
  std::vector<Index>* order;
  void discover_vertex(Index v, const auto&) const { order->push_back(v); }
};

template <class View>
std::vector<Index> bfs_order(const View& view, Index start) {
  std::vector<Index> order;
  Recorder vis;
  vis.order = &order;
  boost::breadth_first_search(view, start, boost::visitor(vis));
  return order;
}

template <class View>
std::vector<int> components(const View& view, int& count) {
  std::vector<int> comp(static_cast<std::size_t>(num_vertices(view)));
  count = boost::connected_components(view, comp.data());
  return comp;
}

// Brute-force references over an explicit edge list of n vertices.
std::vector<char> reachable(Index n, const Pairs& e, Index start) {
  std::vector<char> seen(static_cast<std::size_t>(n), 0);
  seen[static_cast<std::size_t>(start)] = 1;
  for (bool grew = true; grew;) {  // fixed point: no queue, nothing shared with BGL's BFS
    grew = false;
    for (auto [a, b] : e)
      if (seen[static_cast<std::size_t>(a)] && !seen[static_cast<std::size_t>(b)]) seen[static_cast<std::size_t>(b)] = 1, grew = true;
  }
  return seen;
}
std::vector<Index> component_labels(Index n, const Pairs& e) {  // smallest vertex of each component
  std::vector<Index> label(static_cast<std::size_t>(n));
  std::iota(label.begin(), label.end(), Index{0});
  for (bool changed = true; changed;) {
    changed = false;
    for (auto [a, b] : e) {
      const Index m = std::min(label[static_cast<std::size_t>(a)], label[static_cast<std::size_t>(b)]);
      if (label[static_cast<std::size_t>(a)] != m || label[static_cast<std::size_t>(b)] != m) {
        label[static_cast<std::size_t>(a)] = label[static_cast<std::size_t>(b)] = m;
        changed = true;
      }
    }
  }
  return label;
}
// Two labelings describe the same partition.
bool same_partition(const std::vector<int>& a, const std::vector<Index>& b) {
  for (std::size_t i = 0; i < a.size(); ++i)
    for (std::size_t j = 0; j < a.size(); ++j)
      if ((a[i] == a[j]) != (b[i] == b[j])) return false;
  return true;
}

}  // namespace

using LaneView = bgl::RelationView<Graph, LaneNext>;
using LaneViewU = bgl::RelationView<Graph, LaneNext, Direction::undirected>;
using Flat = bgl::FlatView<Graph>;
using FlatU = bgl::FlatView<Graph, Direction::undirected>;
BOOST_CONCEPT_ASSERT((boost::IncidenceGraphConcept<LaneView>));
BOOST_CONCEPT_ASSERT((boost::AdjacencyGraphConcept<LaneView>));
BOOST_CONCEPT_ASSERT((boost::VertexListGraphConcept<LaneView>));
BOOST_CONCEPT_ASSERT((boost::BidirectionalGraphConcept<LaneView>));
BOOST_CONCEPT_ASSERT((boost::IncidenceGraphConcept<LaneViewU>));
BOOST_CONCEPT_ASSERT((boost::AdjacencyGraphConcept<LaneViewU>));
BOOST_CONCEPT_ASSERT((boost::VertexListGraphConcept<LaneViewU>));
BOOST_CONCEPT_ASSERT((boost::IncidenceGraphConcept<Flat>));
BOOST_CONCEPT_ASSERT((boost::AdjacencyGraphConcept<Flat>));
BOOST_CONCEPT_ASSERT((boost::VertexListGraphConcept<Flat>));
BOOST_CONCEPT_ASSERT((boost::BidirectionalGraphConcept<Flat>));
BOOST_CONCEPT_ASSERT((boost::IncidenceGraphConcept<FlatU>));
BOOST_CONCEPT_ASSERT((boost::VertexListGraphConcept<FlatU>));
BOOST_CONCEPT_ASSERT((boost::ReadablePropertyMapConcept<boost::property_map<Flat, boost::vertex_index_t>::type, Index>));

TEST_CASE("RelationView: out-edges from the CSR mirror, in-edges from the CSC store, hand-computed") {
  const Graph g = small_graph();
  const auto view = bgl::relation_view<LaneNext>(g);
  CHECK(num_vertices(view) == 6);
  CHECK(out_degree(0, view) == 1);
  CHECK(in_degree(0, view) == 1);
  CHECK(degree(5, view) == 0);
  auto [e, e_end] = out_edges(2, view);
  REQUIRE(e_end - e == 1);
  CHECK(source(*e, view) == 2);
  CHECK(target(*e, view) == 0);
  CHECK(e->relation == static_cast<Index>(Traffic::relation_index<LaneNext>()));
  CHECK(g.edges<LaneNext>().edge_attr()(e->position, 0) == 200.0);  // the attribute row of edge 2 -> 0
  auto [i, i_end] = in_edges(4, view);
  REQUIRE(i_end - i == 1);
  CHECK(source(*i, view) == 3);
  CHECK(target(*i, view) == 4);
  auto [a, a_end] = adjacent_vertices(1, view);
  CHECK(std::vector<Index>(a, a_end) == std::vector<Index>{2});

  CHECK(bfs_order(view, 0) == std::vector<Index>{0, 1, 2});
  CHECK(bfs_order(view, 3) == std::vector<Index>{3, 4});
  std::vector<Index> dfs;
  DfsRecorder vis;
  vis.order = &dfs;
  boost::depth_first_search(view, boost::visitor(vis));
  CHECK(dfs == std::vector<Index>{0, 1, 2, 3, 4, 5});

  int count = 0;
  const auto comp = components(bgl::relation_view<LaneNext, Direction::undirected>(g), count);
  CHECK(count == 3);
  CHECK(comp == std::vector<int>{0, 0, 0, 1, 1, 2});
  // Undirected: the edge 2 -> 0 is listed at both ends, as the same edge.
  const auto u = bgl::relation_view<LaneNext, Direction::undirected>(g);
  CHECK(out_degree(0, u) == 2);
  auto [x, x_end] = out_edges(0, u);
  std::vector<Index> nbrs;
  for (; x != x_end; ++x) nbrs.push_back(target(*x, u));
  CHECK(nbrs == std::vector<Index>{1, 2});
  // 2 lists 1 (edge 1 -> 2), then 0 (edge 2 -> 0); 0 lists 1 (edge 0 -> 1), then 2 (edge 2 -> 0).
  CHECK(*std::next(out_edges(2, u).first) == *std::next(out_edges(0, u).first));
  CHECK(!(*out_edges(2, u).first == *out_edges(0, u).first));
}

TEST_CASE("FlatView: all node types concatenated, all relations' edges") {
  const Graph g = small_graph();
  const auto flat = bgl::flat_view(g);
  CHECK(num_vertices(flat) == 9);
  CHECK(flat.type_offset<Agent>() == 0);
  CHECK(flat.type_offset<Lane>() == 3);
  CHECK(flat.vertex<Lane>(3) == 6);
  CHECK(flat.node_type_of(6) == 1);
  CHECK(flat.local_index(6) == 3);
  CHECK(flat.node_type_of(2) == 0);
  // Lane 3 (vertex 6) -> agent 2 (vertex 2) and -> lane 4 (vertex 7); relations in schema order.
  std::vector<std::pair<Index, Index>> out;
  for (auto [e, end] = out_edges(6, flat); e != end; ++e) out.emplace_back(target(*e, flat), e->relation);
  CHECK(out == std::vector<std::pair<Index, Index>>{{2, 1}, {7, 2}});
  CHECK(bfs_order(flat, 6) == std::vector<Index>{6, 2, 7});
  int count = 0;
  const auto comp = components(bgl::flat_view<Direction::undirected>(g), count);
  // {agent 0, agent 1}, {agent 2, lane 3, lane 4}, {lanes 0, 1, 2}, {lane 5}.
  CHECK(count == 4);
  CHECK(comp == std::vector<int>{0, 0, 1, 2, 2, 2, 1, 1, 3});
}

TEST_CASE("views of an empty graph and of a graph without edges") {
  Graph g;
  CHECK(num_vertices(bgl::flat_view(g)) == 0);
  int count = -1;
  components(bgl::flat_view<Direction::undirected>(g), count);
  CHECK(count == 0);
  g.set_nodes<Lane>(nodes(4));
  const auto view = bgl::relation_view<LaneNext, Direction::undirected>(g);
  components(view, count);
  CHECK(count == 4);
}

TEST_CASE("BGL traversals on random views equal brute-force reachability and components") {
  for (unsigned seed = 0; seed < 60; ++seed) {
    CAPTURE(seed);
    std::mt19937_64 rng(seed);
    const Index na = static_cast<Index>(rng() % 12), nl = 1 + static_cast<Index>(rng() % 25);
    auto random_edges = [&](Index ns, Index nd, Index m) {
      Pairs e;
      for (Index k = 0; k < m && ns > 0 && nd > 0; ++k)
        e.emplace_back(static_cast<Index>(rng() % static_cast<std::uint64_t>(ns)), static_cast<Index>(rng() % static_cast<std::uint64_t>(nd)));
      return e;
    };
    Graph g;
    g.set_nodes<Agent>(nodes(na));
    g.set_nodes<Lane>(nodes(nl));
    const Pairs lane = random_edges(nl, nl, static_cast<Index>(rng() % 40));
    const Pairs near = random_edges(na, na, static_cast<Index>(rng() % 10));
    const Pairs cand = random_edges(nl, na, static_cast<Index>(rng() % 15));
    set<LaneNext>(g, nl, nl, lane);
    set<AgentNear>(g, na, na, near);
    set<LaneToAgent>(g, nl, na, cand);

    const auto view = bgl::relation_view<LaneNext>(g);
    const Index start = static_cast<Index>(rng() % static_cast<std::uint64_t>(nl));
    std::vector<Index> order = bfs_order(view, start);
    const auto seen = reachable(nl, lane, start);
    std::vector<Index> expected;
    for (Index v = 0; v < nl; ++v)
      if (seen[static_cast<std::size_t>(v)]) expected.push_back(v);
    std::sort(order.begin(), order.end());
    CHECK(order == expected);

    int count = 0;
    const auto comp = components(bgl::relation_view<LaneNext, Direction::undirected>(g), count);
    CHECK(same_partition(comp, component_labels(nl, lane)));

    // Flat: vertex ids with type offsets (agents first).
    Pairs all;
    for (auto [a, b] : near) all.emplace_back(a, b);
    for (auto [a, b] : cand) all.emplace_back(na + a, b);
    for (auto [a, b] : lane) all.emplace_back(na + a, na + b);
    const auto flat = bgl::flat_view(g);
    const Index fstart = static_cast<Index>(rng() % static_cast<std::uint64_t>(na + nl));
    std::vector<Index> forder = bfs_order(flat, fstart);
    const auto fseen = reachable(na + nl, all, fstart);
    std::vector<Index> fexpected;
    for (Index v = 0; v < na + nl; ++v)
      if (fseen[static_cast<std::size_t>(v)]) fexpected.push_back(v);
    std::sort(forder.begin(), forder.end());
    CHECK(forder == fexpected);
    const auto fcomp = components(bgl::flat_view<Direction::undirected>(g), count);
    CHECK(same_partition(fcomp, component_labels(na + nl, all)));

    // Every edge appears once among the out-edges of its source and once among the in-edges of its target.
    Pairs outs, ins;
    for (Index v = 0; v < na + nl; ++v) {
      for (auto [e, end] = out_edges(v, flat); e != end; ++e) outs.emplace_back(source(*e, flat), target(*e, flat));
      for (auto [e, end] = in_edges(v, flat); e != end; ++e) ins.emplace_back(source(*e, flat), target(*e, flat));
    }
    Pairs sorted_all = all;
    std::sort(sorted_all.begin(), sorted_all.end());
    std::sort(outs.begin(), outs.end());
    std::sort(ins.begin(), ins.end());
    CHECK(outs == sorted_all);
    CHECK(ins == sorted_all);
  }
}

TEST_CASE("views work on a Snapshot as on its graph") {
  const Snapshot<Traffic, double> snap(small_graph(), 2, TimeInterval{20, 29});
  const auto view = bgl::relation_view<LaneNext>(snap);
  CHECK(&view.graph() == &snap);
  CHECK(bfs_order(view, 1) == std::vector<Index>{1, 2, 0});
  int count = 0;
  components(bgl::flat_view<Direction::undirected>(snap), count);
  CHECK(count == 4);
}
