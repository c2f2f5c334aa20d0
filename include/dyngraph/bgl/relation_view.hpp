#pragma once
/// \file
/// RelationView<Graph, R, D>: one relation of a HeteroGraph (or Snapshot) whose source and destination node
/// types are the same, as a Boost.Graph graph over that type's nodes (vertex v = node v). Out-edges come from
/// the relation's CSR mirror (built once here), in-edges (directed) from its CSC arrays.

#include <boost/graph/graph_traits.hpp>
#include <boost/graph/properties.hpp>

#include "dyngraph/bgl/view_base.hpp"
#include "dyngraph/core/relation_store.hpp"

namespace dyngraph::bgl {

/// Copies the relation's structure into adjacency tables at construction: O(V + E) time and memory; later
/// changes to the graph are not seen. Keeps a pointer to the graph for graph(): must not outlive it.
/// Immutable; const use (all BGL queries) is safe from many threads.
template <class Graph, class R, Direction D = Direction::directed>
class RelationView : public detail::ViewBase<D> {
  static_assert(std::is_same_v<typename R::Src, typename R::Dst>,
                "dyngraph::bgl::RelationView: the relation must join a node type to itself (R::Src == R::Dst); "
                "use FlatView for relations between different node types");

public:
  using relation = R;
  using node_type = typename R::Src;
  static constexpr Index relation_index = static_cast<Index>(Graph::schema::template relation_index<R>());

  explicit RelationView(const Graph& graph) : graph_(&graph) {
    const auto& store = graph.template edges<R>();
    const Index n = graph.template num_nodes<node_type>();
    const CsrMirror csr = store.csr();
    this->build(n, [&](auto&& add) {
      for (Index s = 0; s < n; ++s)
        for (Index k = csr.offsets[static_cast<std::size_t>(s)]; k < csr.offsets[static_cast<std::size_t>(s) + 1]; ++k)
          add(s, csr.dst[static_cast<std::size_t>(k)], relation_index, csr.csc_edge[static_cast<std::size_t>(k)]);
    });
  }

  const Graph& graph() const { return *graph_; }

private:
  const Graph* graph_;
};

/// RelationView over relation R of `graph`, e.g. relation_view<AgentNear>(g) or
/// relation_view<LaneNext, Direction::undirected>(g).
template <class R, Direction D = Direction::directed, class Graph>
RelationView<Graph, R, D> relation_view(const Graph& graph) {
  return RelationView<Graph, R, D>(graph);
}

}  // namespace dyngraph::bgl

namespace boost {
template <class Graph, class R, dyngraph::bgl::Direction D>
struct graph_traits<dyngraph::bgl::RelationView<Graph, R, D>> : dyngraph::bgl::detail::view_traits<D> {};

template <class Graph, class R, dyngraph::bgl::Direction D>
struct property_map<dyngraph::bgl::RelationView<Graph, R, D>, vertex_index_t> {
  using type = typed_identity_property_map<dyngraph::Index>;
  using const_type = type;
};
}  // namespace boost
