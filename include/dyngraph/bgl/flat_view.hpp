#pragma once
/// \file
/// FlatView<Graph, D>: a HeteroGraph (or Snapshot) flattened into one homogeneous Boost.Graph graph. All node
/// types are concatenated in schema order (vertex = type_offset(type) + node index), all relations' edges join
/// them (edge descriptors keep their relation and CSC position).

#include <array>
#include <cstddef>

#include <boost/graph/graph_traits.hpp>
#include <boost/graph/properties.hpp>

#include "dyngraph/bgl/view_base.hpp"

namespace dyngraph::bgl {

/// Copies the structure of every relation into adjacency tables at construction: O(V + E) time and memory;
/// later changes to the graph are not seen. Keeps a pointer to the graph for graph(): must not outlive it.
/// Out-edges of a vertex list relation by relation in schema order, each in its CSC order. Immutable; const
/// use (all BGL queries) is safe from many threads.
template <class Graph, Direction D = Direction::directed>
class FlatView : public detail::ViewBase<D> {
  using S = typename Graph::schema;

public:
  explicit FlatView(const Graph& graph) : graph_(&graph) {
    std::size_t t = 0;
    S::for_each_node_type([&](auto tag) {
      using T = typename decltype(tag)::type;
      offsets_[t + 1] = offsets_[t] + graph.template num_nodes<T>();
      ++t;
    });
    this->build(offsets_[S::num_node_types], [&](auto&& add) {
      S::for_each_relation([&](auto tag) {
        using R = typename decltype(tag)::type;
        const auto& store = graph.template edges<R>();
        const Index so = type_offset<typename R::Src>();
        const Index dof = type_offset<typename R::Dst>();
        const auto rel = static_cast<Index>(S::template relation_index<R>());
        const auto src = store.src();
        const auto dst = store.dst();
        for (std::size_t k = 0; k < src.size(); ++k) add(so + src[k], dof + dst[k], rel, static_cast<Index>(k));
      });
    });
  }

  /// First vertex of node type T (schema order); its nodes are [type_offset<T>(), type_offset<T>() + n_T).
  template <class T>
  Index type_offset() const {
    return offsets_[S::template node_index<T>()];
  }
  /// Vertex of node `index` of type T.
  template <class T>
  Index vertex(Index index) const {
    return type_offset<T>() + index;
  }
  /// Schema index of the node type of vertex v.
  std::size_t node_type_of(Index v) const {
    std::size_t t = 0;
    while (v >= offsets_[t + 1]) ++t;
    return t;
  }
  /// Index of vertex v inside its node type's store.
  Index local_index(Index v) const { return v - offsets_[node_type_of(v)]; }

  const Graph& graph() const { return *graph_; }

private:
  const Graph* graph_;
  std::array<Index, S::num_node_types + 1> offsets_{};
};

/// FlatView of `graph`, e.g. flat_view(g) or flat_view<Direction::undirected>(g).
template <Direction D = Direction::directed, class Graph>
FlatView<Graph, D> flat_view(const Graph& graph) {
  return FlatView<Graph, D>(graph);
}

}  // namespace dyngraph::bgl

namespace boost {
template <class Graph, dyngraph::bgl::Direction D>
struct graph_traits<dyngraph::bgl::FlatView<Graph, D>> : dyngraph::bgl::detail::view_traits<D> {};

template <class Graph, dyngraph::bgl::Direction D>
struct property_map<dyngraph::bgl::FlatView<Graph, D>, vertex_index_t> {
  using type = typed_identity_property_map<dyngraph::Index>;
  using const_type = type;
};
}  // namespace boost
