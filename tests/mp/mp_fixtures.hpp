#pragma once
// Schemas and small random graphs shared by the message-passing tests.
#include <doctest/doctest.h>

#include <cmath>
#include <random>
#include <vector>

#include "dyngraph/core.hpp"

namespace mp_test {

using dyngraph::Coordinates;
using dyngraph::Index;
using dyngraph::RowMatrix;

struct Agent {
  static constexpr std::string_view name = "agent";
};
struct Lane {
  static constexpr std::string_view name = "lane";
};
struct Near {
  static constexpr std::string_view name = "near";
};
struct On {
  static constexpr std::string_view name = "on";
};
struct Next {
  static constexpr std::string_view name = "next";
};
using AgentNear = dyngraph::Relation<Agent, Near, Agent>;
using LaneToAgent = dyngraph::Relation<Lane, On, Agent>;
using LaneNext = dyngraph::Relation<Lane, Next, Lane>;
using Scene = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<AgentNear, LaneToAgent, LaneNext>>;
using Homo = dyngraph::Schema<dyngraph::NodeTypes<Agent>, dyngraph::Relations<AgentNear>>;
// ProgD's decoder graphs: lanes only send.
using Decoder = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<AgentNear, LaneToAgent>>;

template <class Scalar>
RowMatrix<Scalar> random_matrix(Index r, Index c, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RowMatrix<Scalar> m(r, c);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<Scalar>(u(rng));
  return m;
}

inline Coordinates random_coords(Index n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-5.0, 5.0);
  Coordinates c(n, 2);
  for (Index i = 0; i < c.size(); ++i) c.data()[i] = u(rng);
  return c;
}

template <class Scalar>
dyngraph::RelationStore<Scalar> random_edges(Index ns, Index nd, Index e, std::mt19937_64& rng, Index skip_dst = -1) {
  std::vector<Index> src, dst;
  for (Index k = 0; k < e; ++k) {
    Index d = static_cast<Index>(rng() % static_cast<std::uint64_t>(nd));
    if (d == skip_dst) continue;
    src.push_back(static_cast<Index>(rng() % static_cast<std::uint64_t>(ns)));
    dst.push_back(d);
  }
  return dyngraph::RelationStore<Scalar>::from_edges(ns, nd, src, dst);
}

/// A Scene graph: `na` agents, `nl` lanes with random coordinates and features; agent `isolated` receives no
/// edge of any relation; LaneToAgent has `lane_edges` edges (0 allowed).
template <class Scalar>
dyngraph::HeteroGraph<Scene, Scalar> scene_graph(Index na, Index nl, Index fa, Index fl, Index lane_edges,
                                                 std::uint64_t seed, Index isolated = -1) {
  std::mt19937_64 rng(seed);
  dyngraph::HeteroGraph<Scene, Scalar> g;
  g.template set_nodes<Agent>(
      dyngraph::NodeStore<Scalar>::with_coordinates(random_coords(na, rng), random_matrix<Scalar>(na, fa, rng)));
  g.template set_nodes<Lane>(
      dyngraph::NodeStore<Scalar>::with_coordinates(random_coords(nl, rng), random_matrix<Scalar>(nl, fl, rng)));
  g.template set_edges<AgentNear>(random_edges<Scalar>(na, na, 3 * na, rng, isolated));
  g.template set_edges<LaneToAgent>(random_edges<Scalar>(nl, na, lane_edges, rng, isolated));
  g.template set_edges<LaneNext>(random_edges<Scalar>(nl, nl, 2 * nl, rng));
  return g;
}

/// N x 2 rows (cos h, sin h) of uniformly random angles h: the `heading` attribute of the receiver frame.
template <class Scalar>
RowMatrix<Scalar> random_headings(Index n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-3.14159, 3.14159);
  RowMatrix<Scalar> h(n, 2);
  for (Index i = 0; i < n; ++i) {
    const double a = u(rng);
    h(i, 0) = static_cast<Scalar>(std::cos(a));
    h(i, 1) = static_cast<Scalar>(std::sin(a));
  }
  return h;
}

/// scene_graph plus what the receiver frame and edge attributes need: a random `heading` attribute on both node
/// types and `edge_attr_dim` random edge attribute columns on every relation.
template <class Scalar>
dyngraph::HeteroGraph<Scene, Scalar> oriented_scene_graph(Index na, Index nl, Index fa, Index fl, Index lane_edges,
                                                          std::uint64_t seed, Index edge_attr_dim = 0,
                                                          Index isolated = -1) {
  auto g = scene_graph<Scalar>(na, nl, fa, fl, lane_edges, seed, isolated);
  std::mt19937_64 rng(seed + 1);
  g.template nodes<Agent>().set_attribute("heading", random_headings<Scalar>(na, rng));
  g.template nodes<Lane>().set_attribute("heading", random_headings<Scalar>(nl, rng));
  Scene::for_each_relation([&](auto tag) {
    auto& e = g.template edges<typename decltype(tag)::type>();
    e.edge_attr() = random_matrix<Scalar>(e.num_edges(), edge_attr_dim, rng);
  });
  return g;
}

/// The largest absolute difference between two matrices of the same shape (0 for empty ones).
inline double max_abs_difference(const RowMatrix<double>& a, const RowMatrix<double>& b) {
  REQUIRE(a.rows() == b.rows());
  REQUIRE(a.cols() == b.cols());
  return a.size() == 0 ? 0.0 : (a - b).cwiseAbs().maxCoeff();
}

}  // namespace mp_test
