#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <tuple>

#include "core_fixtures.hpp"

using namespace dyngraph;
using namespace core_test;

TEST_CASE("NodeStore keeps rows aligned with ids and finds ids in O(1)") {
  RowMatrix<double> f(3, 2);
  f << 1, 2, 3, 4, 5, 6;
  NodeStore<double> s({42, 7, 19}, coords({{0, 0}, {1, 1}, {2, 2}}), f);
  CHECK(s.size() == 3);
  CHECK(s.index_of(7) == Index{1});
  CHECK_FALSE(s.index_of(8).has_value());
  CHECK(s.features()(2, 1) == 6);
  s.set_attribute("length", RowMatrix<double>::Constant(3, 1, 4.5));
  CHECK(s.attribute("length")(1, 0) == 4.5);
  CHECK_THROWS_WITH_AS(s.attribute("width"), "NodeStore: no attribute named 'width'", GraphError);
  CHECK_THROWS_AS(s.set_attribute("bad", RowMatrix<double>::Zero(2, 1)), GraphError);
}

TEST_CASE("NodeStore rejects duplicate ids, size mismatches and non-finite coordinates") {
  CHECK_THROWS_WITH_AS(NodeStore<double>({1, 1}, coords({{0, 0}, {1, 1}})), "NodeStore: duplicate node id 1",
                       GraphError);
  CHECK_THROWS_AS(NodeStore<double>({1, 2}, coords({{0, 0}})), GraphError);
  CHECK_THROWS_AS(NodeStore<double>({1}, coords({{0, 0}}), RowMatrix<double>::Zero(2, 3)), GraphError);
  CHECK_THROWS_WITH_AS(NodeStore<double>({5, 6}, coords({{0, 0}, {std::nan(""), 1}})),
                       "NodeStore: coordinates of node id 6 (row 1) are not finite", GraphError);
  NodeStore<double> empty({}, Coordinates(0, 2));
  CHECK(empty.empty());
  CHECK(empty.features().rows() == 0);
}

TEST_CASE("RelationStore sorts by destination then source, keeps duplicates and input positions") {
  // Hand-computed: edges (src -> dst) in input order e0..e5.
  const std::vector<Index> src{2, 0, 1, 0, 2, 0}, dst{1, 1, 0, 3, 1, 1};
  RowMatrix<double> attr(6, 1);
  attr << 10, 11, 12, 13, 14, 15;
  const auto r = RelationStore<double>::from_edges(3, 4, src, dst, attr);
  CHECK(r.num_edges() == 6);
  CHECK(std::vector<Index>(r.offsets().begin(), r.offsets().end()) == std::vector<Index>{0, 1, 5, 5, 6});
  CHECK(std::vector<Index>(r.src().begin(), r.src().end()) == std::vector<Index>{1, 0, 0, 2, 2, 0});
  CHECK(std::vector<Index>(r.dst().begin(), r.dst().end()) == std::vector<Index>{0, 1, 1, 1, 1, 3});
  // Duplicate edges 0->1 (e1, e5) and 2->1 (e0, e4) stay, in input order.
  CHECK(std::vector<Index>(r.edge_ids().begin(), r.edge_ids().end()) == std::vector<Index>{2, 1, 5, 0, 4, 3});
  CHECK(r.edge_attr()(2, 0) == 15);
  CHECK(r.in_degree(2) == 0);  // isolated destination
  CHECK(r.in_sources(1).size() == 4);

  const CsrMirror m = r.csr();
  CHECK(m.offsets == std::vector<Index>{0, 3, 4, 6});
  CHECK(m.dst == std::vector<Index>{1, 1, 3, 0, 1, 1});
  for (std::size_t k = 0; k < m.dst.size(); ++k) CHECK(r.dst()[static_cast<std::size_t>(m.csc_edge[k])] == m.dst[k]);
}

TEST_CASE("RelationStore from random edge lists agrees with a brute-force sort") {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 50; ++trial) {
    const Index ns = 1 + static_cast<Index>(rng() % 20), nd = 1 + static_cast<Index>(rng() % 20);
    const std::size_t ne = rng() % 100;
    std::vector<Index> src(ne), dst(ne);
    for (std::size_t e = 0; e < ne; ++e) {
      src[e] = static_cast<Index>(rng() % static_cast<unsigned>(ns));
      dst[e] = static_cast<Index>(rng() % static_cast<unsigned>(nd));
    }
    const auto r = RelationStore<float>::from_edges(ns, nd, src, dst);
    r.validate("random");
    std::vector<std::tuple<Index, Index, Index>> expected;
    for (std::size_t e = 0; e < ne; ++e) expected.emplace_back(dst[e], src[e], static_cast<Index>(e));
    std::sort(expected.begin(), expected.end());
    for (std::size_t k = 0; k < ne; ++k) {
      CHECK(r.dst()[k] == std::get<0>(expected[k]));
      CHECK(r.src()[k] == std::get<1>(expected[k]));
      CHECK(r.edge_ids()[k] == std::get<2>(expected[k]));
    }
  }
}

TEST_CASE("RelationStore reports out-of-range edges and corrupt CSC arrays") {
  const std::vector<Index> src{0, 3}, dst{0, 0};
  CHECK_THROWS_WITH_AS(RelationStore<float>::from_edges(3, 1, src, dst),
                       "RelationStore: edge 1 (3 -> 0) is out of range for 3 sources and 1 destinations", GraphError);
  const auto dangling = RelationStore<float>::from_csc(2, 2, {0, 1, 2}, {0, 5});
  CHECK_THROWS_WITH_AS(dangling.validate("agent->near->agent"),
                       "relation agent->near->agent: edge 1 has source 5, out of range for 2 source nodes (dangling edge)",
                       GraphError);
  const auto decreasing = RelationStore<float>::from_csc(2, 2, {0, 2, 1}, {0, 1});
  CHECK_THROWS_WITH_AS(decreasing.validate("r"), "relation r: offsets decrease at destination 1", GraphError);
  const auto short_offsets = RelationStore<float>::from_csc(2, 3, {0, 2}, {0, 1});
  CHECK_THROWS_AS(short_offsets.validate("r"), GraphError);
  const RelationStore<float> empty;
  empty.validate("empty");
  CHECK(empty.csr().offsets == std::vector<Index>{0});
}

TEST_CASE("HeteroGraph checks relation sizes against its node stores") {
  Graph g;
  g.set_nodes<Agent>(NodeStore<double>({10, 11}, coords({{0, 0}, {5, 0}})));
  g.set_nodes<Lane>(NodeStore<double>::with_coordinates(coords({{0, 1}, {2, 1}, {4, 1}})));
  const std::vector<Index> s{0, 2}, d{1, 0};
  g.set_edges<LaneToAgent>(RelationStore<double>::from_edges(3, 2, s, d));
  CHECK_THROWS_WITH_AS(g.set_edges<AgentNear>(RelationStore<double>::from_edges(3, 2, s, d)),
                       "relation agent->near->agent: built for 3 sources and 2 destinations, but the graph has 2 "
                       "'agent' and 2 'agent' nodes",
                       GraphError);
  // Relations never set follow the node counts, so they need no setting.
  g.validate();
  CHECK(g.edges<AgentNear>().offsets().size() == 3);
  g.set_edges<LaneNext>(RelationStore<double>::from_edges(3, 3, std::vector<Index>{0, 1}, std::vector<Index>{1, 2}));
  g.validate();
  // Edges that no longer fit after the nodes changed are reported.
  Graph h = g;
  h.set_nodes<Lane>(NodeStore<double>::with_coordinates(coords({{0, 1}})));
  CHECK_THROWS_WITH_AS(h.validate(),
                       "relation lane->candidate->agent: built for 3 sources and 2 destinations, but the graph has 1 "
                       "'lane' and 2 'agent' nodes",
                       GraphError);
  // Mutating a node store behind the graph's back is caught by validate().
  g.nodes<Lane>().coordinates().conservativeResize(2, 2);
  CHECK_THROWS_WITH_AS(g.validate(), "node type 'lane': 2 coordinate rows for 3 nodes", GraphError);
}
