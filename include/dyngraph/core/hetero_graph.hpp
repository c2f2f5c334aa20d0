#pragma once
/// \file
/// HeteroGraph: one graph over a compile-time schema — a NodeStore per node type and a RelationStore per
/// relation, addressed by tag (`g.nodes<Agent>()`, `g.edges<LaneToAgent>()`).

#include <array>
#include <string>
#include <string_view>
#include <type_traits>

#include "dyngraph/core/node_store.hpp"
#include "dyngraph/core/relation_store.hpp"
#include "dyngraph/core/schema.hpp"
#include "dyngraph/util/error_message.hpp"

namespace dyngraph {

namespace detail {
/// The error of HeteroGraph's size check, built here so that each relation's check is a compare and a call
/// (its message pieces inlined per relation were 0.6 kB of code each). Throws GraphError.
[[noreturn, gnu::cold, gnu::noinline]] inline void throw_relation_size_error(std::string_view src,
                                                                             std::string_view rel,
                                                                             std::string_view dst, Index store_src,
                                                                             Index store_dst, Index ns, Index nd) {
  throw_message<GraphError>({"relation ", src, "->", rel, "->", dst, ": built for ", store_src, " sources and ",
                             store_dst, " destinations, but the graph has ", ns, " '", src, "' and ", nd, " '", dst,
                             "' nodes"});
}
}  // namespace detail

/// All node and edge stores of one graph. `S` is a Schema; `Scalar` the feature type (float to train,
/// double to check gradients). Value type: copying copies all stores. Const access is thread-safe.
template <SchemaType S, class Scalar = float>
class HeteroGraph {
public:
  using schema = S;
  using scalar = Scalar;

  template <class T>
  NodeStore<Scalar>& nodes() {
    return nodes_[S::template node_index<T>()];
  }
  template <class T>
  const NodeStore<Scalar>& nodes() const {
    return nodes_[S::template node_index<T>()];
  }
  template <class R>
  RelationStore<Scalar>& edges() {
    return edges_[S::template relation_index<R>()];
  }
  template <class R>
  const RelationStore<Scalar>& edges() const {
    return edges_[S::template relation_index<R>()];
  }

  template <class T>
  Index num_nodes() const {
    return nodes<T>().size();
  }
  template <class R>
  Index num_edges() const {
    return edges<R>().num_edges();
  }

  /// Replaces the nodes of type T. Relations of T that have no edges are resized to the new node counts (so
  /// unused relations need no setting); relations with edges are checked again by validate().
  template <class T>
  void set_nodes(NodeStore<Scalar> store) {
    nodes<T>() = std::move(store);
    S::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      if constexpr (std::is_same_v<typename R::Src, T> || std::is_same_v<typename R::Dst, T>) {
        if (edges<R>().num_edges() == 0)
          edges<R>() = RelationStore<Scalar>::from_edges(num_nodes<typename R::Src>(), num_nodes<typename R::Dst>(),
                                                         {}, {});
      }
    });
  }
  /// Replaces the edges of R. Throws GraphError naming R if its node counts differ from the node stores'.
  template <class R>
  void set_edges(RelationStore<Scalar> store) {
    check_sizes<R>(store);
    edges<R>() = std::move(store);
  }

  /// Runtime access by schema position, for I/O and logging (index from S::node_index_by_name).
  const NodeStore<Scalar>& nodes_at(std::size_t type_index) const { return nodes_.at(type_index); }
  const RelationStore<Scalar>& edges_at(std::size_t relation_index) const { return edges_.at(relation_index); }

  /// Checks every store and that each relation's source/destination counts match its node stores.
  /// Throws GraphError naming the node type or relation and the offending index.
  void validate() const {
    S::for_each_node_type([&](auto tag) {
      using T = typename decltype(tag)::type;
      nodes<T>().validate(T::name);
    });
    S::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      check_sizes<R>(edges<R>());
      edges<R>().validate(R::name());
    });
  }

  static Metadata metadata() { return S::metadata(); }

private:
  // collate writes the union's stores directly (each relation's store is built for its node stores' sizes).
  template <SchemaType, class>
  friend class Batch;

  template <class R>
  void check_sizes(const RelationStore<Scalar>& store) const {
    const Index ns = num_nodes<typename R::Src>(), nd = num_nodes<typename R::Dst>();
    if (store.num_src() != ns || store.num_dst() != nd)
      detail::throw_relation_size_error(R::Src::name, R::Rel::name, R::Dst::name, store.num_src(), store.num_dst(),
                                        ns, nd);
  }

  std::array<NodeStore<Scalar>, S::num_node_types> nodes_{};
  std::array<RelationStore<Scalar>, S::num_relations> edges_{};
};

}  // namespace dyngraph
