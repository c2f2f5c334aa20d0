#include <doctest/doctest.h>

#include <random>
#include <ranges>

#include "core_fixtures.hpp"

using namespace dyngraph;
using namespace core_test;

namespace {
Graph random_graph(std::mt19937& rng, NodeId id_base) {
  auto count = [&](unsigned n) { return static_cast<Index>(rng() % n); };
  const Index na = count(5), nl = count(7);
  std::vector<NodeId> ids;
  Coordinates ca(na, 2);
  for (Index i = 0; i < na; ++i) {
    ids.push_back(id_base + i * 3);
    ca.row(i) << double(rng() % 100), double(rng() % 100);
  }
  Coordinates cl(nl, 2);
  for (Index i = 0; i < nl; ++i) cl.row(i) << double(rng() % 100), -1.0;
  Graph g;
  g.set_nodes<Agent>(NodeStore<double>(ids, ca, RowMatrix<double>::Random(na, 3)));
  auto lanes = NodeStore<double>::with_coordinates(cl, RowMatrix<double>::Random(nl, 2));
  lanes.set_attribute("length", RowMatrix<double>::Random(nl, 1));
  g.set_nodes<Lane>(std::move(lanes));
  auto edges = [&](Index ns, Index nd, Index attr_cols) {
    std::vector<Index> s, d;
    const Index ne = (ns > 0 && nd > 0) ? count(12) : 0;
    for (Index e = 0; e < ne; ++e) {
      s.push_back(count(static_cast<unsigned>(ns)));
      d.push_back(count(static_cast<unsigned>(nd)));
    }
    return RelationStore<double>::from_edges(ns, nd, s, d, RowMatrix<double>::Random(ne, attr_cols));
  };
  g.set_edges<AgentNear>(edges(na, na, 2));
  g.set_edges<LaneToAgent>(edges(nl, na, 1));
  g.set_edges<LaneNext>(edges(nl, nl, 0));
  g.validate();
  return g;
}

void check_equal(const Graph& a, const Graph& b) {
  Traffic::for_each_node_type([&](auto tag) {
    using T = typename decltype(tag)::type;
    const auto &x = a.nodes<T>(), &y = b.nodes<T>();
    REQUIRE(x.size() == y.size());
    CHECK(std::equal(x.ids().begin(), x.ids().end(), y.ids().begin()));
    // Shapes first: with assertions off (NDEBUG) Eigen's == does not compare sizes.
    REQUIRE(x.features().cols() == y.features().cols());
    CHECK(x.coordinates() == y.coordinates());
    CHECK(x.features() == y.features());
    CHECK(x.attributes() == y.attributes());
  });
  Traffic::for_each_relation([&](auto tag) {
    using R = typename decltype(tag)::type;
    const auto &x = a.edges<R>(), &y = b.edges<R>();
    REQUIRE(x.num_edges() == y.num_edges());
    CHECK(std::equal(x.src().begin(), x.src().end(), y.src().begin()));
    CHECK(std::equal(x.offsets().begin(), x.offsets().end(), y.offsets().begin(), y.offsets().end()));
    REQUIRE(x.edge_attr().cols() == y.edge_attr().cols());
    CHECK(x.edge_attr() == y.edge_attr());
  });
}
}  // namespace

TEST_CASE("collate builds the block-diagonal union with offsets") {
  Graph a, b;
  a.set_nodes<Agent>(NodeStore<double>({1, 2}, coords({{0, 0}, {1, 0}})));
  b.set_nodes<Agent>(NodeStore<double>({1, 9, 3}, coords({{5, 5}, {6, 5}, {7, 5}})));
  a.set_edges<AgentNear>(RelationStore<double>::from_edges(2, 2, std::vector<Index>{1}, std::vector<Index>{0}));
  b.set_edges<AgentNear>(
      RelationStore<double>::from_edges(3, 3, std::vector<Index>{0, 2}, std::vector<Index>{1, 1}));
  const std::vector<Graph> graphs{a, b};
  const auto batch = collate(graphs);
  CHECK(batch.num_graphs() == 2);
  const auto off = batch.node_offsets<Agent>();
  CHECK(std::vector<Index>(off.begin(), off.end()) == std::vector<Index>{0, 2, 5});
  const auto& e = batch.graph.edges<AgentNear>();
  // Graph b's edges 0->1 and 2->1 become 2->3 and 4->3.
  CHECK(std::vector<Index>(e.src().begin(), e.src().end()) == std::vector<Index>{1, 2, 4});
  CHECK(std::vector<Index>(e.dst().begin(), e.dst().end()) == std::vector<Index>{0, 3, 3});
  CHECK(batch.graph_of_node<Agent>(1) == 0);
  CHECK(batch.graph_of_node<Agent>(2) == 1);
  CHECK(batch.graph.nodes<Agent>().coordinates()(4, 0) == 7);
  RowMatrix<double> out(5, 1);
  out << 0, 1, 2, 3, 4;
  CHECK(batch.rows_of<Agent>(out, 1)(0, 0) == 2);
  batch.graph.validate();
}

TEST_CASE("split undoes collate on random graphs, including empty ones") {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 30; ++trial) {
    std::vector<Graph> graphs;
    const int count = static_cast<int>(rng() % 5);
    for (int i = 0; i < count; ++i) graphs.push_back(random_graph(rng, 100 * i));
    const auto batch = collate(graphs);
    batch.graph.validate();
    const auto back = batch.split();
    REQUIRE(back.size() == graphs.size());
    for (std::size_t i = 0; i < graphs.size(); ++i) check_equal(graphs[i], back[i]);
  }
}

TEST_CASE("collate rejects graphs whose feature widths differ") {
  Graph a, b;
  a.set_nodes<Agent>(NodeStore<double>({1}, coords({{0, 0}}), RowMatrix<double>::Zero(1, 2)));
  b.set_nodes<Agent>(NodeStore<double>({1}, coords({{0, 0}}), RowMatrix<double>::Zero(1, 3)));
  const std::vector<Graph> graphs{a, b};
  CHECK_THROWS_WITH_AS(collate(graphs),
                       "collate: node type 'agent' has 3 feature columns in graph 1 but 2 in graph 0", GraphError);
}

TEST_CASE("collate works on snapshots of a sequence") {
  std::mt19937 rng(2);
  SnapshotSequence<Traffic, double> seq;
  for (int p = 0; p < 3; ++p) seq.push_back(random_graph(rng, 0), {p * 10 + 1, p * 10 + 10});
  const auto batch = collate(seq.view());
  CHECK(batch.num_graphs() == 3);
  CHECK(batch.graph.num_nodes<Lane>() == seq[0].num_nodes<Lane>() + seq[1].num_nodes<Lane>() + seq[2].num_nodes<Lane>());
}

TEST_CASE("collate works on a range that makes its graphs on the fly") {
  // A transform view yields each graph by value: the batch must equal the one of the stored graphs (this is the
  // path where collate first keeps the graphs, since it works on pointers to their stores).
  std::mt19937 rng(11);
  std::vector<Graph> graphs;
  for (int i = 0; i < 4; ++i) graphs.push_back(random_graph(rng, 100 * i));
  const auto made = graphs | std::views::transform([](const Graph& g) { return g; });
  const auto from_view = collate(made);
  const auto from_vector = collate(graphs);
  REQUIRE(from_view.num_graphs() == 4);
  check_equal(from_view.graph, from_vector.graph);
  const auto back = from_view.split();
  for (std::size_t i = 0; i < graphs.size(); ++i) check_equal(graphs[i], back[i]);
}
