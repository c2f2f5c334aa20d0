#pragma once
/// \file
/// `NodeFeatures<Schema, Scalar>`: one tape variable per node type of a schema (rows = that type's nodes),
/// the input and output of the heterogeneous layers. Also the edge geometry the layers feed to their message
/// functions: `relative_positions` (map or receiver frame, position scale) and `edge_geometry` (the same read
/// from a graph, with the receiver's `heading` attribute).
///
/// Lifetimes: the Vars belong to one tape and die with its reset(). Value type, cheap to copy.

#include <array>
#include <cmath>
#include <string>
#include <string_view>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/core/hetero_graph.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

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

/// The frame of the edge geometry (dx, dy) the layers feed to their message functions.
///   map:      (dx, dy) = c_src - c_dst, the plain difference in the map (scene) frame.
///   receiver: (dx, dy) = R_dst (c_src - c_dst), rotated into the destination's heading: +x straight ahead of
///             the receiver, +y to its left. The heading is the destination store's attribute `heading`.
enum class RelativeFrame { map, receiver };

/// The node attribute that holds headings for RelativeFrame::receiver: N x 2, row i = (cos h_i, sin h_i) of
/// node i's heading angle h_i in the map frame (a unit vector; checked to within 1e-3).
inline constexpr std::string_view heading_attribute = "heading";

/// Per edge of a relation (CSC order): [dx, dy, distance] / position_scale, the position of the sender relative
/// to the receiver. (dx, dy) = c_src - c_dst in the map frame, or, with `dst_heading` (num_dst x 2, rows
/// (cos h, sin h)), rotated into the receiver's frame: dx' = cos h dx + sin h dy, dy' = -sin h dx + cos h dy.
/// distance = |c_src - c_dst| (the same in both frames). Coordinates are metres; position_scale is metres per
/// output unit. src_coords and dst_coords are the coordinates of the relation's source and destination node
/// stores. Returns E x 3. Throws dyngraph::Error if the coordinate or heading rows do not match the relation
/// or the heading is not N x 2.
template <class Scalar>
RowMatrix<Scalar> relative_positions(const RelationStore<Scalar>& edges, const Coordinates& src_coords,
                                     const Coordinates& dst_coords, const RowMatrix<Scalar>* dst_heading = nullptr,
                                     double position_scale = 1.0) {
  if (src_coords.rows() != edges.num_src() || dst_coords.rows() != edges.num_dst())
    dyngraph::detail::throw_message<Error>({"relative_positions: coordinates (", src_coords.rows(), " sources, ",
                                            dst_coords.rows(), " destinations) do not match the relation (",
                                            edges.num_src(), ", ", edges.num_dst(), ")"});
  if (dst_heading != nullptr && (dst_heading->rows() != edges.num_dst() || dst_heading->cols() != 2))
    dyngraph::detail::throw_message<Error>({"relative_positions: the heading is ", dst_heading->rows(), " x ",
                                            dst_heading->cols(), ", expected ", edges.num_dst(),
                                            " x 2 (cos, sin per destination)"});
  const Index n = edges.num_edges();
  const double inv_scale = 1.0 / position_scale;
  RowMatrix<Scalar> out(n, 3);
  const auto src = edges.src();
  const auto dst = edges.dst();
  for (Index e = 0; e < n; ++e) {
    const Index j = src[static_cast<std::size_t>(e)], i = dst[static_cast<std::size_t>(e)];
    double dx = src_coords(j, 0) - dst_coords(i, 0);
    double dy = src_coords(j, 1) - dst_coords(i, 1);
    const double distance = std::sqrt(dx * dx + dy * dy);
    if (dst_heading != nullptr) {
      const double c = (*dst_heading)(i, 0), s = (*dst_heading)(i, 1);
      const double ahead = c * dx + s * dy;
      dy = -s * dx + c * dy;
      dx = ahead;
    }
    out(e, 0) = static_cast<Scalar>(dx * inv_scale);
    out(e, 1) = static_cast<Scalar>(dy * inv_scale);
    out(e, 2) = static_cast<Scalar>(distance * inv_scale);
  }
  return out;
}

/// The `heading` attribute of a destination store, checked for RelativeFrame::receiver: throws dyngraph::Error,
/// starting with `where`, if it is missing, not N x 2 or a row is not of unit length (within 1e-3).
template <class Scalar>
const RowMatrix<Scalar>& receiver_heading(const NodeStore<Scalar>& dst, const std::string& where) {
  if (!dst.has_attribute(heading_attribute))
    dyngraph::detail::throw_message<Error>({where, "has no attribute '", heading_attribute, "' (N x 2: cos, sin)"});
  const RowMatrix<Scalar>& heading = dst.attribute(heading_attribute);
  if (heading.cols() != 2 || heading.rows() != dst.size())
    dyngraph::detail::throw_message<Error>({where, "has attribute '", heading_attribute, "' of ", heading.rows(), " x ",
                                            heading.cols(), ", expected ", dst.size(), " x 2 (cos, sin)"});
  for (Index i = 0; i < heading.rows(); ++i) {
    const double length = std::hypot(static_cast<double>(heading(i, 0)), static_cast<double>(heading(i, 1)));
    if (!(std::abs(length - 1.0) <= 1e-3))
      dyngraph::detail::throw_message<Error>({where, "has attribute '", heading_attribute, "' row ", i, " of length ",
                                              length, ", expected a unit vector (cos, sin)"});
  }
  return heading;
}

/// The edge geometry of one relation as the layers use it: relative_positions of `edges` (from the nodes of
/// `src` to those of `dst`) in `frame`, divided by `position_scale`. For RelativeFrame::receiver it reads the
/// `heading` attribute of `dst`; throws dyngraph::Error naming the relation `relation`, the node type `dst_type`
/// and the attribute if it is missing, not N x 2 or not of unit length.
template <class Scalar>
RowMatrix<Scalar> edge_geometry(const RelationStore<Scalar>& edges, const NodeStore<Scalar>& src,
                                const NodeStore<Scalar>& dst, RelativeFrame frame, double position_scale,
                                const std::string& relation, std::string_view dst_type) {
  const RowMatrix<Scalar>* heading =
      frame == RelativeFrame::receiver
          ? &receiver_heading(dst, "edge geometry of " + relation + " in the receiver frame: node type " +
                                       std::string(dst_type) + " ")
          : nullptr;
  return relative_positions(edges, src.coordinates(), dst.coordinates(), heading, position_scale);
}

/// The same for relation R of g.
template <class R, class Schema, class Scalar>
RowMatrix<Scalar> edge_geometry(const HeteroGraph<Schema, Scalar>& g, RelativeFrame frame, double position_scale) {
  return edge_geometry(g.template edges<R>(), g.template nodes<typename R::Src>(), g.template nodes<typename R::Dst>(),
                       frame, position_scale, R::name(), R::Dst::name);
}

/// Throws dyngraph::Error unless position_scale (metres per unit of the geometry columns) is finite and > 0.
/// `layer` names the caller.
inline void check_position_scale(double position_scale, const std::string& layer) {
  if (!(std::isfinite(position_scale) && position_scale > 0.0))
    dyngraph::detail::throw_message<Error>(
        {layer, ": position_scale must be finite and > 0 (metres per unit), got ", position_scale});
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

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_MP_NODE_FEATURES(PREFIX, Scalar) \
  PREFIX template RowMatrix<Scalar> relative_positions<Scalar>(const RelationStore<Scalar>&, const Coordinates&, const Coordinates&, const RowMatrix<Scalar>*, double); \
  PREFIX template RowMatrix<Scalar> has_in_edges<Scalar>(const RelationStore<Scalar>&); \
  PREFIX template const RowMatrix<Scalar>& receiver_heading<Scalar>(const NodeStore<Scalar>&, const std::string&); \
  PREFIX template RowMatrix<Scalar> edge_geometry<Scalar>(const RelationStore<Scalar>&, const NodeStore<Scalar>&, const NodeStore<Scalar>&, RelativeFrame, double, const std::string&, std::string_view);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_NODE_FEATURES)

}  // namespace dyngraph::mp
