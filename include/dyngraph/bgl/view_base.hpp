#pragma once
/// \file
/// The machinery shared by the Boost.Graph views (RelationView, FlatView): the edge descriptor, adjacency
/// tables built once at construction, iterators, and the free functions BGL calls (out_edges, source, target,
/// out_degree, adjacent_vertices, vertices, num_vertices, in_edges, in_degree, degree, get(vertex_index, g)).
///
/// Concepts modelled: IncidenceGraph, AdjacencyGraph, VertexListGraph, and for Direction::directed also
/// BidirectionalGraph. Not EdgeListGraph, not MutableGraph, no edge or vertex property maps beyond
/// vertex_index (an identity map over 0..V-1, so algorithms need no extra index argument).

#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>
#include <vector>

#include <boost/graph/graph_traits.hpp>
#include <boost/graph/properties.hpp>
#include <boost/iterator/counting_iterator.hpp>
#include <boost/iterator/iterator_facade.hpp>
#include <boost/property_map/property_map.hpp>

#include "dyngraph/util/types.hpp"

namespace dyngraph::bgl {

/// directed: out-edges follow the edges src -> dst. undirected: every edge is incident to both ends (listed in
/// both adjacency lists, a self loop twice in its node's list), as BGL's undirected algorithms
/// (connected_components) require.
enum class Direction { directed, undirected };

/// Edge descriptor: seen from `source` (the vertex whose out-edges produced it), to `target`; `relation` is the
/// schema index of its relation and `position` its index in that relation's CSC arrays (so
/// graph.edges_at(relation).edge_attr().row(position) is its attribute row). Equal iff same relation and
/// position (an undirected edge seen from either end is the same edge).
struct Edge {
  Index source = -1;
  Index target = -1;
  Index relation = -1;
  Index position = -1;
  friend bool operator==(const Edge& a, const Edge& b) { return a.relation == b.relation && a.position == b.position; }
};

namespace detail {

/// Per-vertex lists in CSR form: the slots of vertex u are [offsets[u], offsets[u+1]); slot k leads to vertex
/// `other[k]` through edge (relation[k], position[k]).
struct AdjacencyTable {
  std::vector<Index> offsets{0};
  std::vector<Index> other;
  std::vector<Index> relation;
  std::vector<Index> position;

  /// Counting-sort construction from (vertex, other, relation, position) records: fill `count` first, then
  /// place. Slots of one vertex keep insertion order.
  void start(Index num_vertices) { offsets.assign(static_cast<std::size_t>(num_vertices) + 1, 0); }
  void count(Index u) { ++offsets[static_cast<std::size_t>(u) + 1]; }
  void allocate() {
    for (std::size_t i = 1; i < offsets.size(); ++i) offsets[i] += offsets[i - 1];
    const auto n = static_cast<std::size_t>(offsets.back());
    other.resize(n);
    relation.resize(n);
    position.resize(n);
    cursor_.assign(offsets.begin(), offsets.end() - 1);
  }
  void place(Index u, Index v, Index rel, Index pos) {
    const auto k = static_cast<std::size_t>(cursor_[static_cast<std::size_t>(u)]++);
    other[k] = v;
    relation[k] = rel;
    position[k] = pos;
  }
  void finish() { std::vector<Index>().swap(cursor_); }

private:
  std::vector<Index> cursor_;
};

/// Iterates the slots of one vertex, yielding Edge descriptors. `outgoing`: (vertex -> other), else
/// (other -> vertex), for in-edges.
class EdgeIterator : public boost::iterator_facade<EdgeIterator, Edge, std::random_access_iterator_tag, Edge> {
public:
  EdgeIterator() = default;
  EdgeIterator(const AdjacencyTable* table, Index vertex, Index slot, bool outgoing)
      : table_(table), vertex_(vertex), slot_(slot), outgoing_(outgoing) {}

private:
  friend class boost::iterator_core_access;
  Edge dereference() const {
    const auto k = static_cast<std::size_t>(slot_);
    const Index o = table_->other[k];
    return outgoing_ ? Edge{vertex_, o, table_->relation[k], table_->position[k]}
                     : Edge{o, vertex_, table_->relation[k], table_->position[k]};
  }
  bool equal(const EdgeIterator& x) const { return slot_ == x.slot_; }
  void increment() { ++slot_; }
  void decrement() { --slot_; }
  void advance(std::ptrdiff_t n) { slot_ += n; }
  std::ptrdiff_t distance_to(const EdgeIterator& x) const { return x.slot_ - slot_; }

  const AdjacencyTable* table_ = nullptr;
  Index vertex_ = 0;
  Index slot_ = 0;
  bool outgoing_ = true;
};

struct directed_traversal_tag : virtual boost::bidirectional_graph_tag,  // implies incidence_graph_tag
                                virtual boost::adjacency_graph_tag,
                                virtual boost::vertex_list_graph_tag {};
struct undirected_traversal_tag : virtual boost::incidence_graph_tag,
                                  virtual boost::adjacency_graph_tag,
                                  virtual boost::vertex_list_graph_tag {};

/// Owns the adjacency tables of a view. Derived views fill them in their constructors.
template <Direction D>
class ViewBase {
public:
  static constexpr Direction direction = D;
  Index num_vertices() const { return static_cast<Index>(out_.offsets.size()) - 1; }
  const AdjacencyTable& out_table() const { return out_; }
  const AdjacencyTable& in_table() const { return in_; }

protected:
  /// Calls add(u, v, relation, position) for each edge twice: a counting pass and a placing pass.
  template <class ForEachEdge>
  void build(Index num_vertices, ForEachEdge&& for_each_edge) {
    out_.start(num_vertices);
    if constexpr (D == Direction::directed) in_.start(num_vertices);
    for_each_edge([&](Index u, Index v, Index, Index) {
      out_.count(u);
      if constexpr (D == Direction::directed) in_.count(v);
      else out_.count(v);
    });
    out_.allocate();
    if constexpr (D == Direction::directed) in_.allocate();
    for_each_edge([&](Index u, Index v, Index rel, Index pos) {
      out_.place(u, v, rel, pos);
      if constexpr (D == Direction::directed) in_.place(v, u, rel, pos);
      else out_.place(v, u, rel, pos);
    });
    out_.finish();
    in_.finish();
  }

private:
  AdjacencyTable out_;
  AdjacencyTable in_;  // directed only: in-edges per vertex
};

/// graph_traits members shared by both views.
template <Direction D>
struct view_traits {
  using vertex_descriptor = Index;
  using edge_descriptor = Edge;
  using directed_category =
      std::conditional_t<D == Direction::directed, boost::bidirectional_tag, boost::undirected_tag>;
  using edge_parallel_category = boost::allow_parallel_edge_tag;
  using traversal_category = std::conditional_t<D == Direction::directed, directed_traversal_tag, undirected_traversal_tag>;
  using out_edge_iterator = EdgeIterator;
  using in_edge_iterator = EdgeIterator;
  using adjacency_iterator = const Index*;
  using vertex_iterator = boost::counting_iterator<Index>;
  using degree_size_type = Index;
  using vertices_size_type = Index;
  using edges_size_type = Index;
  static vertex_descriptor null_vertex() { return -1; }
};

}  // namespace detail

// ---- free functions found by ADL for every view (derived-to-base deduction on ViewBase<D>)

template <Direction D>
std::pair<detail::EdgeIterator, detail::EdgeIterator> out_edges(Index u, const detail::ViewBase<D>& g) {
  const auto& t = g.out_table();
  return {detail::EdgeIterator(&t, u, t.offsets[static_cast<std::size_t>(u)], true),
          detail::EdgeIterator(&t, u, t.offsets[static_cast<std::size_t>(u) + 1], true)};
}
template <Direction D>
Index out_degree(Index u, const detail::ViewBase<D>& g) {
  const auto& o = g.out_table().offsets;
  return o[static_cast<std::size_t>(u) + 1] - o[static_cast<std::size_t>(u)];
}
template <Direction D>
std::pair<const Index*, const Index*> adjacent_vertices(Index u, const detail::ViewBase<D>& g) {
  const auto& t = g.out_table();
  return {t.other.data() + t.offsets[static_cast<std::size_t>(u)], t.other.data() + t.offsets[static_cast<std::size_t>(u) + 1]};
}
template <Direction D>
std::pair<detail::EdgeIterator, detail::EdgeIterator> in_edges(Index v, const detail::ViewBase<D>& g)
  requires(D == Direction::directed)
{
  const auto& t = g.in_table();
  return {detail::EdgeIterator(&t, v, t.offsets[static_cast<std::size_t>(v)], false),
          detail::EdgeIterator(&t, v, t.offsets[static_cast<std::size_t>(v) + 1], false)};
}
template <Direction D>
Index in_degree(Index v, const detail::ViewBase<D>& g)
  requires(D == Direction::directed)
{
  const auto& o = g.in_table().offsets;
  return o[static_cast<std::size_t>(v) + 1] - o[static_cast<std::size_t>(v)];
}
/// directed: in + out degree; undirected: the number of incident edge ends (a self loop counts twice).
template <Direction D>
Index degree(Index v, const detail::ViewBase<D>& g) {
  if constexpr (D == Direction::directed) return in_degree(v, g) + out_degree(v, g);
  else return out_degree(v, g);
}
template <Direction D>
Index source(const Edge& e, const detail::ViewBase<D>&) {
  return e.source;
}
template <Direction D>
Index target(const Edge& e, const detail::ViewBase<D>&) {
  return e.target;
}
template <Direction D>
std::pair<boost::counting_iterator<Index>, boost::counting_iterator<Index>> vertices(const detail::ViewBase<D>& g) {
  return {boost::counting_iterator<Index>(0), boost::counting_iterator<Index>(g.num_vertices())};
}
template <Direction D>
Index num_vertices(const detail::ViewBase<D>& g) {
  return g.num_vertices();
}
/// Vertex indices are the descriptors themselves (0..V-1).
template <Direction D>
boost::typed_identity_property_map<Index> get(boost::vertex_index_t, const detail::ViewBase<D>&) {
  return {};
}

}  // namespace dyngraph::bgl
