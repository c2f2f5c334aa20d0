#pragma once
/// \file
/// `NodeFeatures<Schema, Scalar>`: one tape variable per node type of a schema (rows = that type's nodes),
/// the input and output of the heterogeneous layers. Also `relative_positions`, the edge geometry the layers
/// feed to their message functions.
///
/// Lifetimes: the Vars belong to one tape and die with its reset(). Value type, cheap to copy.

#include <array>
#include <cmath>
#include <string>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/core/hetero_graph.hpp"

namespace dyngraph::mp {

template <class Schema, class Scalar>
class NodeFeatures {
public:
  /// The variable of node type T (compile error if T is not in the schema).
  template <class T>
  ad::Var<Scalar>& get() {
    return vars_[Schema::template node_index<T>()];
  }
  template <class T>
  const ad::Var<Scalar>& get() const {
    return vars_[Schema::template node_index<T>()];
  }
  /// By node-type index (schema order); throws std::out_of_range past the end.
  ad::Var<Scalar>& at(std::size_t type_index) { return vars_.at(type_index); }
  const ad::Var<Scalar>& at(std::size_t type_index) const { return vars_.at(type_index); }

private:
  std::array<ad::Var<Scalar>, Schema::num_node_types> vars_{};
};

/// The node features of every type of `g` as constant leaves that read the stores in place (no copy);
/// `g` must outlive the tape's use of them.
template <class Schema, class Scalar>
NodeFeatures<Schema, Scalar> input_features(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g) {
  NodeFeatures<Schema, Scalar> f;
  Schema::for_each_node_type([&](auto tag) {
    using T = typename decltype(tag)::type;
    f.template get<T>() = tape.constant_ref(g.template nodes<T>().features());
  });
  return f;
}

/// Per edge of a relation (CSC order): [dx, dy, distance] with (dx, dy) = c_src - c_dst in metres, the
/// position of the sender relative to the receiver (a plain difference in the map frame, not rotated).
/// src_coords and dst_coords are the coordinates of the relation's source and destination node stores.
/// Returns E x 3. Throws dyngraph::Error if the coordinate counts do not match the relation.
template <class Scalar>
RowMatrix<Scalar> relative_positions(const RelationStore<Scalar>& edges, const Coordinates& src_coords,
                                     const Coordinates& dst_coords) {
  if (src_coords.rows() != edges.num_src() || dst_coords.rows() != edges.num_dst())
    throw Error("relative_positions: coordinates (" + std::to_string(src_coords.rows()) + " sources, " +
                std::to_string(dst_coords.rows()) + " destinations) do not match the relation (" +
                std::to_string(edges.num_src()) + ", " + std::to_string(edges.num_dst()) + ")");
  const Index n = edges.num_edges();
  RowMatrix<Scalar> out(n, 3);
  const auto src = edges.src();
  const auto dst = edges.dst();
  for (Index e = 0; e < n; ++e) {
    const double dx = src_coords(src[static_cast<std::size_t>(e)], 0) - dst_coords(dst[static_cast<std::size_t>(e)], 0);
    const double dy = src_coords(src[static_cast<std::size_t>(e)], 1) - dst_coords(dst[static_cast<std::size_t>(e)], 1);
    out(e, 0) = static_cast<Scalar>(dx);
    out(e, 1) = static_cast<Scalar>(dy);
    out(e, 2) = static_cast<Scalar>(std::sqrt(dx * dx + dy * dy));
  }
  return out;
}

/// Per destination node of a relation: 1 if it has at least one in-edge, else 0 -> num_dst x 1.
template <class Scalar>
RowMatrix<Scalar> has_in_edges(const RelationStore<Scalar>& edges) {
  RowMatrix<Scalar> m(edges.num_dst(), 1);
  const auto off = edges.offsets();
  for (Index d = 0; d < edges.num_dst(); ++d)
    m(d, 0) = off[static_cast<std::size_t>(d + 1)] > off[static_cast<std::size_t>(d)] ? Scalar(1) : Scalar(0);
  return m;
}

/// A relation's name usable inside a parameter name: "agent->near->agent" -> "agent__near__agent".
inline std::string parameter_safe_name(std::string name) {
  std::string out;
  for (std::size_t i = 0; i < name.size(); ++i) {
    if (name.compare(i, 2, "->") == 0) {
      out += "__";
      ++i;
    } else {
      const char c = name[i];
      const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
      out += ok ? c : '_';
    }
  }
  return out;
}

}  // namespace dyngraph::mp
