#pragma once
/// \file
/// Batching: several graphs of one schema as one disjoint union (block-diagonal adjacency), with the offsets to
/// find each graph's nodes and edges and the way back. This is how a model processes many scenarios at once.

#include <algorithm>
#include <array>
#include <iterator>
#include <ranges>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "dyngraph/core/hetero_graph.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph {

namespace detail {

/// The union of one node type's stores (one per graph, in order) for collate: sets `offsets` (G + 1 row
/// offsets) and `original_ids`; `type_name` names the type in errors.
template <class Scalar>
NodeStore<Scalar> collate_nodes(std::span<const NodeStore<Scalar>* const> stores, std::string_view type_name,
                                std::vector<Index>& offsets, std::vector<NodeId>& original_ids);

/// The union of one relation's stores (one per graph, in order) for collate, given the node offsets of its
/// source and destination types: sets `offsets` (G + 1 edge offsets); `relation_name` names it in errors.
template <class Scalar>
RelationStore<Scalar> collate_edges(std::span<const RelationStore<Scalar>* const> stores,
                                    const std::string& relation_name, std::span<const Index> src_offsets,
                                    std::span<const Index> dst_offsets, std::vector<Index>& offsets);

/// collate for any schema: the union of G graphs' stores, given graph-major (`nodes[g * T + t]` is graph g's
/// store of node type t, `edges[g * R + r]` its store of relation r; T = type_names.size(), R =
/// relation_types.size()). Writes the union's stores into `out_nodes` / `out_edges` (T and R entries) and its
/// offsets and original ids (one entry per type or relation, as Batch keeps them). Throws GraphError as collate,
/// node types first, in schema order. A Scalar template, so that dyngraph::compiled compiles it once for every
/// schema.
template <class Scalar>
void collate_stores(std::span<const NodeStore<Scalar>* const> nodes,
                    std::span<const RelationStore<Scalar>* const> edges,
                    std::span<const std::string_view> type_names, std::span<const SchemaRelation> relation_types,
                    std::span<NodeStore<Scalar>> out_nodes, std::span<RelationStore<Scalar>> out_edges,
                    std::span<std::vector<Index>> node_offsets, std::span<std::vector<Index>> edge_offsets,
                    std::span<std::vector<NodeId>> original_ids);

}  // namespace detail

/// The disjoint union of G graphs. Node rows of graph g of type T are
/// [node_offsets<T>()[g], node_offsets<T>()[g+1]) in `graph`; likewise edges with edge_offsets<R>() (each graph's
/// edges stay contiguous because destinations of later graphs have larger indices). Node ids in `graph` are
/// renumbered 0..N-1 (ids of different graphs may collide); the originals are kept for split().
template <SchemaType S, class Scalar = float>
class Batch {
public:
  using graph_type = HeteroGraph<S, Scalar>;

  /// The union; feed this to a model.
  graph_type graph;

  Index num_graphs() const noexcept { return static_cast<Index>(node_offsets_[0].size()) - 1; }

  template <class T>
  std::span<const Index> node_offsets() const {
    return node_offsets_[S::template node_index<T>()];
  }
  template <class R>
  std::span<const Index> edge_offsets() const {
    return edge_offsets_[S::template relation_index<R>()];
  }
  /// Which graph node row i (of type T) came from. O(log G).
  template <class T>
  Index graph_of_node(Index i) const {
    const auto& off = node_offsets_[S::template node_index<T>()];
    return static_cast<Index>(std::upper_bound(off.begin(), off.end(), i) - off.begin()) - 1;
  }
  /// The rows of a per-node matrix (one row per node of type T in `graph`, e.g. a model's output) that belong
  /// to graph g. A view into `m`.
  template <class T, class Derived>
  auto rows_of(const Eigen::MatrixBase<Derived>& m, Index g) const {
    const auto off = node_offsets<T>();
    return m.middleRows(off[static_cast<std::size_t>(g)],
                        off[static_cast<std::size_t>(g) + 1] - off[static_cast<std::size_t>(g)]);
  }

  /// Undoes collate: the G graphs, with their original node ids, edges and attributes.
  std::vector<graph_type> split() const {
    std::vector<graph_type> out(static_cast<std::size_t>(num_graphs()));
    S::for_each_node_type([&](auto tag) {
      using T = typename decltype(tag)::type;
      const auto& all = graph.template nodes<T>();
      const auto& off = node_offsets_[S::template node_index<T>()];
      const auto& ids = original_ids_[S::template node_index<T>()];
      for (std::size_t g = 0; g < out.size(); ++g) {
        const Index a = off[g], n = off[g + 1] - off[g];
        NodeStore<Scalar> store(std::vector<NodeId>(ids.begin() + a, ids.begin() + a + n),
                                all.coordinates().middleRows(a, n), all.features().middleRows(a, n));
        for (const auto& [name, m] : all.attributes()) store.set_attribute(name, m.middleRows(a, n));
        out[g].template set_nodes<T>(std::move(store));
      }
    });
    S::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      const auto& all = graph.template edges<R>();
      const auto& eoff = edge_offsets_[S::template relation_index<R>()];
      const auto& soff = node_offsets_[S::template node_index<typename R::Src>()];
      const auto& doff = node_offsets_[S::template node_index<typename R::Dst>()];
      for (std::size_t g = 0; g < out.size(); ++g) {
        const Index e0 = eoff[g], ne = eoff[g + 1] - eoff[g];
        std::vector<Index> src(static_cast<std::size_t>(ne)), dst(static_cast<std::size_t>(ne));
        for (Index k = 0; k < ne; ++k) {
          src[static_cast<std::size_t>(k)] = all.src()[static_cast<std::size_t>(e0 + k)] - soff[g];
          dst[static_cast<std::size_t>(k)] = all.dst()[static_cast<std::size_t>(e0 + k)] - doff[g];
        }
        // Edges are already in (dst, src) order, so from_edges keeps them in place.
        out[g].template set_edges<R>(RelationStore<Scalar>::from_edges(
            soff[g + 1] - soff[g], doff[g + 1] - doff[g], src, dst, all.edge_attr().middleRows(e0, ne)));
      }
    });
    return out;
  }

  template <std::ranges::forward_range Graphs>
  friend auto collate(const Graphs& graphs);

private:
  // collate's work, for any schema (detail::collate_stores), on the G graphs' stores given graph-major.
  void collate_from(std::span<const NodeStore<Scalar>* const> nodes,
                    std::span<const RelationStore<Scalar>* const> edges) {
    detail::collate_stores<Scalar>(nodes, edges, S::type_names(), S::relation_types(), graph.nodes_, graph.edges_,
                                   node_offsets_, edge_offsets_, original_ids_);
  }

  std::array<std::vector<Index>, S::num_node_types> node_offsets_;
  std::array<std::vector<Index>, S::num_relations> edge_offsets_;
  std::array<std::vector<NodeId>, S::num_node_types> original_ids_;
};

/// Collates a range of graphs (HeteroGraph or Snapshot, one schema and scalar) into a Batch. Feature and edge
/// attribute widths and the attribute names of each node type must agree across graphs (the edge attributes of
/// a graph without edges of the relation are not compared); throws GraphError naming the graph, node type or
/// relation otherwise. An empty range gives a batch of 0 graphs.
template <std::ranges::forward_range Graphs>
auto collate(const Graphs& graphs) {
  using G = std::ranges::range_value_t<Graphs>;
  if constexpr (!std::is_lvalue_reference_v<std::ranges::range_reference_t<const Graphs>>) {
    // The range makes its graphs on the fly: keep them, so that the stores below stay alive.
    std::vector<G> kept;
    for (auto&& g : graphs) kept.push_back(std::forward<decltype(g)>(g));
    return collate(kept);
  } else {
    using S = typename G::schema;
    using Scalar = typename G::scalar;
    Batch<S, Scalar> batch;
    // The work is done by the Scalar-only function collate_stores (compiled once with dyngraph::compiled); what
    // depends on the schema is only which stores it gets.
    std::vector<const NodeStore<Scalar>*> nodes;
    std::vector<const RelationStore<Scalar>*> edges;
    for (const auto& g : graphs) {
      for (std::size_t t = 0; t < S::num_node_types; ++t) nodes.push_back(&g.nodes_at(t));
      for (std::size_t r = 0; r < S::num_relations; ++r) edges.push_back(&g.edges_at(r));
    }
    batch.collate_from(nodes, edges);
    return batch;
  }
}

template <class Scalar>
void detail::collate_stores(std::span<const NodeStore<Scalar>* const> nodes,
                            std::span<const RelationStore<Scalar>* const> edges,
                            std::span<const std::string_view> type_names,
                            std::span<const SchemaRelation> relation_types, std::span<NodeStore<Scalar>> out_nodes,
                            std::span<RelationStore<Scalar>> out_edges, std::span<std::vector<Index>> node_offsets,
                            std::span<std::vector<Index>> edge_offsets,
                            std::span<std::vector<NodeId>> original_ids) {
  const std::size_t num_types = type_names.size(), num_relations = relation_types.size();
  const std::size_t num_graphs = num_types == 0 ? 0 : nodes.size() / num_types;  // no node types, no relations
  std::vector<const NodeStore<Scalar>*> type_stores(num_graphs);
  for (std::size_t t = 0; t < num_types; ++t) {
    for (std::size_t g = 0; g < num_graphs; ++g) type_stores[g] = nodes[g * num_types + t];
    out_nodes[t] = collate_nodes<Scalar>(type_stores, type_names[t], node_offsets[t], original_ids[t]);
  }
  std::vector<const RelationStore<Scalar>*> relation_stores(num_graphs);
  for (std::size_t r = 0; r < num_relations; ++r) {
    const SchemaRelation& rt = relation_types[r];
    for (std::size_t g = 0; g < num_graphs; ++g) relation_stores[g] = edges[g * num_relations + r];
    out_edges[r] = collate_edges<Scalar>(relation_stores, rt.name, node_offsets[rt.src_type],
                                         node_offsets[rt.dst_type], edge_offsets[r]);
  }
}

template <class Scalar>
NodeStore<Scalar> detail::collate_nodes(std::span<const NodeStore<Scalar>* const> stores, std::string_view type_name,
                                        std::vector<Index>& offsets, std::vector<NodeId>& original_ids) {
  offsets.assign(1, 0);
  Index feature_cols = -1;
  for (const NodeStore<Scalar>* st : stores) {
    if (feature_cols < 0) feature_cols = st->features().cols();
    if (st->features().cols() != feature_cols)
      detail::throw_message<GraphError>({"collate: node type '", type_name, "' has ", st->features().cols(),
                                         " feature columns in graph ", offsets.size() - 1, " but ", feature_cols,
                                         " in graph 0"});
    offsets.push_back(offsets.back() + st->size());
  }
  const Index n = offsets.back();
  Coordinates coords(n, 2);
  RowMatrix<Scalar> features(n, std::max<Index>(feature_cols, 0));
  original_ids.reserve(static_cast<std::size_t>(n));
  for (std::size_t g = 0; g < stores.size(); ++g) {
    const NodeStore<Scalar>& st = *stores[g];
    coords.middleRows(offsets[g], st.size()) = st.coordinates();
    features.middleRows(offsets[g], st.size()) = st.features();
    original_ids.insert(original_ids.end(), st.ids().begin(), st.ids().end());
  }
  auto store = NodeStore<Scalar>::with_coordinates(std::move(coords), std::move(features));
  // Attributes: the first graph's names must be present, with the same widths, in all graphs.
  if (!stores.empty()) {
    const NodeStore<Scalar>& first = *stores.front();
    for (const auto& [name, m0] : first.attributes()) {
      RowMatrix<Scalar> all(n, m0.cols());
      for (std::size_t g = 0; g < stores.size(); ++g) {
        const NodeStore<Scalar>& st = *stores[g];
        if (!st.has_attribute(name) || st.attribute(name).cols() != m0.cols())
          detail::throw_message<GraphError>({"collate: node type '", type_name, "': attribute '", name,
                                             "' is missing or has a different width in graph ", g});
        all.middleRows(offsets[g], st.size()) = st.attribute(name);
      }
      store.set_attribute(name, std::move(all));
    }
    for (std::size_t g = 0; g < stores.size(); ++g)
      if (stores[g]->attributes().size() != first.attributes().size())
        detail::throw_message<GraphError>(
            {"collate: node type '", type_name, "': graph ", g, " has attributes that graph 0 lacks"});
  }
  return store;
}

template <class Scalar>
RelationStore<Scalar> detail::collate_edges(std::span<const RelationStore<Scalar>* const> stores,
                                            const std::string& relation_name, std::span<const Index> src_offsets,
                                            std::span<const Index> dst_offsets, std::vector<Index>& offsets) {
  offsets.assign(1, 0);
  Index attr_cols = -1;
  for (const RelationStore<Scalar>* e : stores) {
    if (e->num_edges() > 0) {
      if (attr_cols < 0) attr_cols = e->edge_attr().cols();
      if (e->edge_attr().cols() != attr_cols)
        throw GraphError("collate: relation " + relation_name + " has edge attributes of different widths");
    }
    offsets.push_back(offsets.back() + e->num_edges());
  }
  // No graph has an edge of the relation: the union keeps the first graph's attribute width (split() gives it
  // back, and a layer reading the attributes sees the width it was built for).
  if (attr_cols < 0 && !stores.empty()) attr_cols = stores.front()->edge_attr().cols();
  const Index ne = offsets.back();
  std::vector<Index> src(static_cast<std::size_t>(ne)), dst(static_cast<std::size_t>(ne));
  RowMatrix<Scalar> attr(ne, std::max<Index>(attr_cols, 0));
  for (std::size_t g = 0; g < stores.size(); ++g) {
    const RelationStore<Scalar>& e = *stores[g];
    for (Index k = 0; k < e.num_edges(); ++k) {
      src[static_cast<std::size_t>(offsets[g] + k)] = e.src()[static_cast<std::size_t>(k)] + src_offsets[g];
      dst[static_cast<std::size_t>(offsets[g] + k)] = e.dst()[static_cast<std::size_t>(k)] + dst_offsets[g];
    }
    if (e.num_edges() > 0) attr.middleRows(offsets[g], e.num_edges()) = e.edge_attr();
  }
  return RelationStore<Scalar>::from_edges(src_offsets.back(), dst_offsets.back(), src, dst, std::move(attr));
}

// The float and double instantiations of this header's Scalar-only functions: extern with DYNGRAPH_COMPILED,
// defined once in the dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_CORE_BATCH(PREFIX, Scalar)                                                        \
  PREFIX template void detail::collate_stores<Scalar>(                                                            \
      std::span<const NodeStore<Scalar>* const>, std::span<const RelationStore<Scalar>* const>,                   \
      std::span<const std::string_view>, std::span<const SchemaRelation>, std::span<NodeStore<Scalar>>,           \
      std::span<RelationStore<Scalar>>, std::span<std::vector<Index>>, std::span<std::vector<Index>>,             \
      std::span<std::vector<NodeId>>);                                                                            \
  PREFIX template NodeStore<Scalar> detail::collate_nodes<Scalar>(std::span<const NodeStore<Scalar>* const>,     \
                                                                  std::string_view, std::vector<Index>&,         \
                                                                  std::vector<NodeId>&);                         \
  PREFIX template RelationStore<Scalar> detail::collate_edges<Scalar>(                                           \
      std::span<const RelationStore<Scalar>* const>, const std::string&, std::span<const Index>,                 \
      std::span<const Index>, std::vector<Index>&);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_BATCH)

}  // namespace dyngraph
