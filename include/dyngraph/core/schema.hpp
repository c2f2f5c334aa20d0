#pragma once
/// \file
/// Compile-time schema of a heterogeneous graph: node-type tags and typed relations (Src, Rel, Dst).
///
/// A tag is an empty struct with a runtime name, used for I/O and logging:
/// \code
///   struct Agent { static constexpr std::string_view name = "agent"; };
///   struct Near  { static constexpr std::string_view name = "near"; };
///   using AgentNear = dyngraph::Relation<Agent, Near, Agent>;
///   using MySchema  = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<AgentNear>>;
/// \endcode
/// Asking a graph for a node type or relation that is not in its schema is a compile error with a readable
/// static_assert message.

#include <array>
#include <concepts>
#include <cstddef>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "dyngraph/core/type_list.hpp"

namespace dyngraph {

/// A node-type or relation tag: any type with `static constexpr std::string_view name`.
template <class T>
concept Tag = requires {
  { T::name } -> std::convertible_to<std::string_view>;
};

namespace detail {

/// "src->rel->dst". Not inlined: a relation's name is built for errors and I/O, and every Relation::name() call
/// site (one per relation of a schema, in every per-relation template) would otherwise carry the three appends.
[[gnu::noinline]] inline std::string relation_name(std::string_view src, std::string_view rel, std::string_view dst) {
  std::string out;
  out.reserve(src.size() + rel.size() + dst.size() + 4);
  out.append(src).append("->").append(rel).append("->").append(dst);
  return out;
}

}  // namespace detail

/// A typed relation from node type `SrcT` to node type `DstT`, named by the tag `RelT`.
template <Tag SrcT, Tag RelT, Tag DstT>
struct Relation {
  using Src = SrcT;
  using Rel = RelT;
  using Dst = DstT;
  /// "src->rel->dst", e.g. "lane->candidate->agent".
  static std::string name() { return detail::relation_name(Src::name, Rel::name, Dst::name); }
};

/// Anything shaped like Relation<Src, Rel, Dst>.
template <class R>
concept RelationType = requires {
  typename R::Src;
  typename R::Rel;
  typename R::Dst;
} && Tag<typename R::Src> && Tag<typename R::Rel> && Tag<typename R::Dst>;

/// The node types of a schema.
template <Tag... Ts>
struct NodeTypes {};
/// The relations of a schema.
template <RelationType... Rs>
struct Relations {};

/// Runtime description of a schema: node type names and (src, rel, dst) name triples, in schema order.
struct Metadata {
  std::vector<std::string> node_types;
  std::vector<std::array<std::string, 3>> relations;
};

/// A relation of a schema at run time (Schema::relation_types()): its name (R::name()) and the schema indices of
/// its source and destination node types. What the Scalar templates behind the schema templates (collate,
/// HeteroConv) get instead of the relation's type.
struct SchemaRelation {
  std::string name;
  std::size_t src_type = 0;
  std::size_t dst_type = 0;
};

template <class Nodes, class Rels>
struct Schema {
  static_assert(sizeof(Nodes) == 0,
                "dyngraph::Schema takes exactly Schema<NodeTypes<...>, Relations<...>>");
};

/// The schema: a fixed set of node types and relations, all queries at compile time.
template <class... Ns, class... Rs>
struct Schema<NodeTypes<Ns...>, Relations<Rs...>> {
  using node_types = TypeList<Ns...>;
  using relations = TypeList<Rs...>;
  static constexpr std::size_t num_node_types = sizeof...(Ns);
  static constexpr std::size_t num_relations = sizeof...(Rs);

  template <class T>
  static constexpr bool has_node_type = (std::is_same_v<T, Ns> || ...);
  template <class R>
  static constexpr bool has_relation = (std::is_same_v<R, Rs> || ...);

  static_assert(detail::all_distinct<Ns...>(), "dyngraph::Schema: a node type is listed twice in NodeTypes<...>");
  static_assert(detail::all_distinct<Rs...>(), "dyngraph::Schema: a relation is listed twice in Relations<...>");
  static_assert(((has_node_type<typename Rs::Src> && has_node_type<typename Rs::Dst>) && ...),
                "dyngraph::Schema: a relation's source or destination node type is not listed in NodeTypes<...>");

  /// Position of node type T in NodeTypes<...>. A T outside the schema is a compile error.
  template <class T>
  static constexpr std::size_t node_index() {
    static_assert(has_node_type<T>,
                  "dyngraph: this node type is not part of the graph's schema (a typo in a node tag?)");
    return detail::index_in<T, Ns...>();
  }
  /// Position of relation R in Relations<...>. An R outside the schema is a compile error.
  template <class R>
  static constexpr std::size_t relation_index() {
    static_assert(has_relation<R>,
                  "dyngraph: this relation is not part of the graph's schema (a typo in a relation type?)");
    return detail::index_in<R, Rs...>();
  }

  template <class T>
  struct is_into {
    template <class R>
    struct pred : std::is_same<typename R::Dst, T> {};
  };
  template <class T>
  struct is_from {
    template <class R>
    struct pred : std::is_same<typename R::Src, T> {};
  };
  /// The relations whose destination is T (what a message-passing layer aggregates for T), as a TypeList.
  template <class T>
  using relations_into = filter_types<is_into<T>::template pred, Rs...>;
  /// The relations whose source is T, as a TypeList.
  template <class T>
  using relations_from = filter_types<is_from<T>::template pred, Rs...>;

  /// True when some relation delivers messages to T. Node types for which this is false keep their input
  /// features through message passing (PyG's "unused destination" case, decided at compile time).
  template <class T>
  static constexpr bool is_destination = relations_into<T>::size > 0;

  /// Calls `f(std::type_identity<T>{})` for every node type, in schema order.
  template <class F>
  static constexpr void for_each_node_type(F&& f) {
    (f(std::type_identity<Ns>{}), ...);
  }
  /// Calls `f(std::type_identity<R>{})` for every relation, in schema order.
  template <class F>
  static constexpr void for_each_relation(F&& f) {
    (f(std::type_identity<Rs>{}), ...);
  }

  /// The node types' names, in schema order.
  static constexpr std::array<std::string_view, sizeof...(Ns)> type_names() { return {Ns::name...}; }
  /// The relations at run time (name, source and destination type indices), in schema order.
  static std::array<SchemaRelation, sizeof...(Rs)> relation_types() {
    return {SchemaRelation{Rs::name(), node_index<typename Rs::Src>(), node_index<typename Rs::Dst>()}...};
  }

  /// Runtime names, for logging and I/O.
  static Metadata metadata() {
    return Metadata{{std::string(Ns::name)...},
                    {std::array<std::string, 3>{std::string(Rs::Src::name), std::string(Rs::Rel::name),
                                                std::string(Rs::Dst::name)}...}};
  }
  /// Names of the node types that no relation points into.
  static std::vector<std::string> unused_destinations() {
    std::vector<std::string> out;
    ((is_destination<Ns> ? void() : out.push_back(std::string(Ns::name))), ...);
    return out;
  }
  /// Position of the node type with this runtime name, or num_node_types if none.
  static std::size_t node_index_by_name(std::string_view name) {
    constexpr std::array<std::string_view, sizeof...(Ns)> names = type_names();
    for (std::size_t i = 0; i < names.size(); ++i)
      if (names[i] == name) return i;
    return num_node_types;
  }
};

/// True for instantiations of Schema<NodeTypes<...>, Relations<...>>.
template <class S>
concept SchemaType = requires {
  typename S::node_types;
  typename S::relations;
  { S::num_node_types } -> std::convertible_to<std::size_t>;
};

}  // namespace dyngraph
