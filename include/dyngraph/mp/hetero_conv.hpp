#pragma once
/// \file
/// `HeteroConv`: the generic heterogeneous message-passing operator over any schema (ProgD's Eq. hgcn,
/// generalised). For every node type T with features x (N_T x in_T):
///
///     z_i = g_T(x_i) + sum over relations r into T of  mask_r(i) * f_r( AGG_r over j in N_r(i) of m_r(e) )
///
///   m_r(e)  message of edge e = (j -> i). MessageKind::Mlp (default): a 2-layer MLP on
///           [x_i, x_j, dx, dy, |c_j - c_i|, edge attributes] with (dx, dy) = c_j - c_i (map frame) or
///           R_i (c_j - c_i) (RelativeFrame::receiver: rotated into i's `heading` attribute), the three geometry
///           columns divided by `position_scale` (metres per unit; the graph itself stays in metres). The first
///           layer runs split by columns of its weight W = [W_i | W_j | W_r]: x W_i^T once per destination node
///           and x W_j^T once per source node, gathered and added per edge, plus
///           [geometry, edge attributes] W_r^T + b per edge, with the ReLU, in one ad::relu_gather_add_blocks node;
///           the same function as the concatenation, with
///           O(N d h) instead of O(E d h) work for the node terms. The node terms of every relation that reads
///           a type's features and g_T's first layer are one ad::linear_blocks node per type (one tape node,
///           no copies of weight slices; the relation terms and g_T read its column blocks). MessageKind::SourceLinear: W_r x_j + b_r (no
///           receiver or geometry terms, no edge attributes), which runs the fused kernel (aggregate_neighbors)
///           for sum, mean and max: no E x F matrix is built.
///   AGG_r   sum, mean (divides by the number of messages received), max, or softmax attention
///           (score a_r . m_r(e), softmax over i's in-edges of r, weighted sum of the messages).
///   f_r     a 2-layer MLP message_dim -> hidden -> out_dim; g_T a 2-layer MLP in_T -> hidden -> out_dim.
///   mask_r  1 if i has at least one in-edge of r, else 0: a relation without an incoming edge contributes
///           exactly 0 (f_r(0) would not be 0). Applied in the pass that sums a type's terms (ad::masked_add_n).
///
/// Parameter names under `prefix`: self.<type>.*, message.<relation>.* (Mlp: layers.0.weight is
/// hidden x (in_dst + in_src + 3 + edge_attr_dim), as nn::MLP names it), attention.<relation>.weight,
/// update.<relation>.* (relation names with "->" spelled "__").
/// Node types listed as updated (HeteroConvOptions::updated_types, default all) get an output z_T (types
/// without incoming relations get g_T(x) only); a type that is not updated has no self.<type> parameters, may
/// only send, and its output Var is its input Var unchanged (in_T columns, not out_dim).
/// Thread safety: forward only reads the parameters, so one layer may run on several tapes at once.

#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/autodiff/column_blocks.hpp"
#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/mp/aggregation.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/mlp.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::mp {

/// Message function of a relation (see the file comment).
enum class MessageKind { Mlp, SourceLinear };

struct RelationOptions {
  Aggregation aggregation = Aggregation::Max;
  MessageKind message = MessageKind::Mlp;
  /// Columns of the relation's edge_attr() fed to an Mlp message (0: none; must be 0 for SourceLinear). The
  /// relation store must have exactly this many columns (checked in forward, with or without edges).
  Index edge_attr_dim = 0;
};

struct HeteroConvOptions {
  std::vector<Index> in_dims;              ///< input features per node type, schema order
  Index out_dim = 0;                       ///< output features of every node type
  Index message_dim = 0;                   ///< width of messages (0: out_dim)
  Index hidden = 0;                        ///< hidden width of the MLPs (0: out_dim)
  RelationOptions relation;                ///< options of every relation not listed in `relations`
  std::vector<RelationOptions> relations;  ///< per relation, schema order (empty: all `relation`)
  /// Per node type, schema order: whether it gets an output transform (empty: every type). A relation into a
  /// type that is not updated is an error.
  std::vector<bool> updated_types;
  RelativeFrame relative_frame = RelativeFrame::map;  ///< frame of the message geometry (dx, dy)
  double position_scale = 1.0;                        ///< metres per unit of the geometry columns (> 0)
};

namespace detail {

/// The modules of one relation of a HeteroConv (see the file comment).
template <class Scalar>
struct HeteroConvRelation {
  std::optional<nn::Linear<Scalar>> message_first;   // Mlp: the first layer; SourceLinear: the message
  std::optional<nn::Linear<Scalar>> message_second;  // Mlp only
  std::optional<nn::Linear<Scalar>> attention;
  std::optional<nn::MLP<Scalar>> update;
};

/// The 2-layer MLP (f_r, g_T) of a HeteroConv with options `o`: in -> o.hidden -> out.
inline nn::MLPOptions hetero_conv_mlp_options(const HeteroConvOptions& o, Index in, Index out) {
  nn::MLPOptions m;
  m.in = in;
  m.hidden = o.hidden;
  m.out = out;
  m.depth = 2;
  return m;
}

// The schema-independent parts of HeteroConv, one relation at a time: Scalar templates, so that
// dyngraph::compiled compiles them once for every schema (HeteroConv itself is a template on the user's schema).

/// Registers the parameters of `relation` (R::name()) of the layer `prefix` with options `o` (message dim and
/// hidden already resolved); `dst_type` names its destination type, `dst_updated` says whether that type is
/// updated, in_dst/in_src are the input features of its destination and source types. Throws dyngraph::Error
/// for a relation into a type that is not updated and for edge attributes on a SourceLinear relation.
template <class Scalar>
HeteroConvRelation<Scalar> make_hetero_conv_relation(ad::ParameterStore<Scalar>& store, const std::string& prefix,
                                                     const std::string& relation, const RelationOptions& ro,
                                                     const HeteroConvOptions& o, const std::string& dst_type,
                                                     bool dst_updated, Index in_dst, Index in_src, nn::Rng& rng);

/// The width of a relation's edge attributes must be what its message reads: checked whenever the store has
/// edges or columns, so that a store built with a distance column fails the same way with or without edges.
/// Throws dyngraph::Error naming the layer `prefix` and the relation.
template <class Scalar>
void check_hetero_conv_edge_attributes(const RelationStore<Scalar>& edges, const RelationOptions& ro,
                                       const std::string& prefix, const std::string& relation);

/// The node terms of an Mlp message's first layer, x_dst W_i^T and x_src W_j^T (hidden columns each): column
/// blocks of the destination's and the source's ad::linear_blocks products, starting at the given columns.
template <class Scalar>
struct MessageNodeTerms {
  ad::Var<Scalar> receiver;
  Index receiver_col = 0;
  ad::Var<Scalar> sender;
  Index sender_col = 0;
};

/// The term of one relation with at least one edge for its destination type before its in-edge mask:
/// f_r(AGG_r of m_r(e)), num_dst x out_dim (HeteroConv::forward applies mask_r where it sums the terms). x_src: features of the source type (read by a SourceLinear message); node_terms and
/// geometry (the relation's edge_geometry, E x 3): read by an Mlp message, unused (may be empty) for
/// SourceLinear.
template <class Scalar>
ad::Var<Scalar> hetero_conv_relation_term(ad::Tape<Scalar>& tape, const RelationStore<Scalar>& edges,
                                          const RelationOptions& ro, const HeteroConvRelation<Scalar>& m,
                                          ad::Var<Scalar> x_src, const MessageNodeTerms<Scalar>& node_terms,
                                          const RowMatrix<Scalar>& geometry);

}  // namespace detail

template <class Schema, class Scalar = float>
class HeteroConv : public nn::Module<Scalar> {
public:
  using Features = NodeFeatures<Schema, Scalar>;

  /// Throws dyngraph::Error on inconsistent options: list sizes that differ from the schema, out_dim <= 0,
  /// position_scale not finite and > 0, edge attributes on a SourceLinear relation, a relation into a node
  /// type that is not updated.
  HeteroConv(ad::ParameterStore<Scalar>& store, std::string prefix, HeteroConvOptions options, nn::Rng& rng)
      : nn::Module<Scalar>(store, std::move(prefix)), o_(std::move(options)) {
    if (o_.in_dims.size() != Schema::num_node_types)
      dyngraph::detail::throw_message<Error>({"HeteroConv '", this->prefix(), "': in_dims has ", o_.in_dims.size(),
                                              " entries, the schema has ", Schema::num_node_types, " node types"});
    if (o_.out_dim <= 0)
      dyngraph::detail::throw_message<Error>({"HeteroConv '", this->prefix(), "': out_dim must be > 0"});
    check_position_scale(o_.position_scale, "HeteroConv '" + this->prefix() + "'");
    if (o_.message_dim == 0) o_.message_dim = o_.out_dim;
    if (o_.hidden == 0) o_.hidden = o_.out_dim;
    if (o_.relations.empty()) o_.relations.assign(Schema::num_relations, o_.relation);
    if (o_.relations.size() != Schema::num_relations)
      dyngraph::detail::throw_message<Error>({"HeteroConv '", this->prefix(), "': relations has ", o_.relations.size(),
                                              " entries, the schema has ", Schema::num_relations, " relations"});
    if (o_.updated_types.empty()) o_.updated_types.assign(Schema::num_node_types, true);
    if (o_.updated_types.size() != Schema::num_node_types)
      dyngraph::detail::throw_message<Error>({"HeteroConv '", this->prefix(), "': updated_types has ",
                                              o_.updated_types.size(), " entries, the schema has ",
                                              Schema::num_node_types, " node types"});
    const auto meta = Schema::metadata();
    self_.resize(Schema::num_node_types);
    for (std::size_t t = 0; t < Schema::num_node_types; ++t)
      if (o_.updated_types[t])
        self_[t].emplace(store, this->child_name("self." + meta.node_types[t]),
                         detail::hetero_conv_mlp_options(o_, o_.in_dims[t], o_.out_dim), rng);
    std::size_t r = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      const std::size_t di = Schema::template node_index<typename R::Dst>();
      rel_.push_back(detail::make_hetero_conv_relation<Scalar>(
          store, this->prefix(), R::name(), o_.relations[r], o_, meta.node_types[di], o_.updated_types[di],
          o_.in_dims[di], o_.in_dims[Schema::template node_index<typename R::Src>()], rng));
      ++r;
    });
  }

  /// One layer on graph `g` with input features `x` (x.get<T>() is N_T x in_T) -> N_T x out_dim per updated
  /// type (the input Var for the others). Coordinates, headings and edges are read from `g` during the call;
  /// the tape keeps copies of what backward needs.
  /// Throws dyngraph::Error if a feature width or a relation's edge attribute width differs from the options
  /// (the attribute width is checked whenever the relation has edges or attribute columns), or if the
  /// receiver frame is asked for and a destination type lacks a valid `heading` attribute.
  Features forward(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, const Features& x) const {
    constexpr std::size_t npos = static_cast<std::size_t>(-1);
    // Every first layer that reads the features of one node type runs as ONE product per type
    // (ad::linear_blocks): g_T's first layer (bias and ReLU fused) and, for each Mlp relation with edges, the
    // receiver block x_dst W_i^T and the sender block x_src W_j^T of its first message layer. The relation
    // terms and g_T's second layer read the blocks of that product.
    std::array<std::vector<ad::WeightBlock<Scalar>>, Schema::num_node_types> blocks;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      if (x.at(t).cols() != o_.in_dims[t])
        dyngraph::detail::throw_message<Error>({"HeteroConv '", this->prefix(), "': features of node type ",
                                                Schema::metadata().node_types[t], " have ", x.at(t).cols(),
                                                " columns, expected ", o_.in_dims[t]});
      if (!self_[t]) continue;
      const nn::Linear<Scalar>& first = self_[t]->layer(0);
      blocks[t].push_back({tape.param(first.weight()), 0, tape.param(*first.bias()), true});
    }
    std::vector<std::array<std::size_t, 2>> message_blocks(Schema::num_relations, {npos, npos});  // receiver, sender
    for_each_relation_store(g, [&](auto tag, std::size_t si, std::size_t di, const RelationStore<Scalar>& edges,
                                   std::size_t ri) {
      detail::check_hetero_conv_edge_attributes(edges, o_.relations[ri], this->prefix(), decltype(tag)::type::name());
      if (edges.num_edges() == 0 || o_.relations[ri].message != MessageKind::Mlp) return;
      const ad::Var<Scalar> w = tape.param(rel_[ri].message_first->weight());
      message_blocks[ri][0] = blocks[di].size();
      blocks[di].push_back({w, 0});
      message_blocks[ri][1] = blocks[si].size();
      blocks[si].push_back({w, o_.in_dims[di]});
    });
    std::array<ad::Var<Scalar>, Schema::num_node_types> products;
    std::array<std::vector<Index>, Schema::num_node_types> columns;  // first column of each block in products[t]
    std::array<std::vector<ad::Var<Scalar>>, Schema::num_node_types> terms;
    // row_masks[t][i]: mask_r of term i of type t (num_dst x 1, held in in_edge_masks[r]), or null when the
    // term covers every row (g_T's term, a relation whose every destination has an in-edge).
    std::array<std::vector<const RowMatrix<Scalar>*>, Schema::num_node_types> row_masks;
    std::array<RowMatrix<Scalar>, Schema::num_relations> in_edge_masks;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      if (blocks[t].empty()) continue;
      const std::span<const ad::WeightBlock<Scalar>> type_blocks(blocks[t]);
      products[t] = ad::linear_blocks(x.at(t), type_blocks);
      columns[t] = ad::linear_blocks_offsets(type_blocks);
      if (!self_[t]) continue;
      terms[t].push_back(self_[t]->layer(1).forward(tape, ad::slice_cols(products[t], 0, o_.hidden)));
      row_masks[t].push_back(nullptr);
    }
    for_each_relation_store(g, [&](auto tag, std::size_t si, std::size_t di, const RelationStore<Scalar>& edges,
                                   std::size_t ri) {
      using R = typename decltype(tag)::type;
      const RelationOptions& ro = o_.relations[ri];
      if (edges.num_edges() == 0) return;  // every destination is isolated: the term is exactly 0
      RowMatrix<Scalar> geometry;
      detail::MessageNodeTerms<Scalar> node_terms;
      if (ro.message == MessageKind::Mlp) {
        geometry = edge_geometry<R>(g, o_.relative_frame, o_.position_scale);
        node_terms = {products[di], columns[di][message_blocks[ri][0]], products[si], columns[si][message_blocks[ri][1]]};
      }
      terms[di].push_back(detail::hetero_conv_relation_term(tape, edges, ro, rel_[ri], x.at(si), node_terms, geometry));
      in_edge_masks[ri] = has_in_edges(edges);
      row_masks[di].push_back(in_edge_masks[ri].minCoeff() < Scalar(1) ? &in_edge_masks[ri] : nullptr);
    });
    // The terms' sum with each relation's in-edge mask applied in the same pass (ad::masked_add_n).
    Features out;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      if (terms[t].empty()) {
        out.at(t) = x.at(t);
        continue;
      }
      out.at(t) = terms[t].size() == 1 && row_masks[t][0] == nullptr
                      ? terms[t][0]
                      : ad::masked_add_n(std::span<const ad::Var<Scalar>>(terms[t]),
                                         std::span<const RowMatrix<Scalar>* const>(row_masks[t]));
    }
    return out;
  }

  const HeteroConvOptions& options() const noexcept { return o_; }

private:
  // f(tag, source type, destination type, the relation's edges in g, relation index) for every relation, schema
  // order (decltype(tag)::type is the relation).
  template <class F>
  static void for_each_relation_store(const HeteroGraph<Schema, Scalar>& g, const F& f) {
    std::size_t ri = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      f(tag, Schema::template node_index<typename R::Src>(), Schema::template node_index<typename R::Dst>(),
        g.template edges<R>(), ri++);
    });
  }

  HeteroConvOptions o_;
  std::vector<std::optional<nn::MLP<Scalar>>> self_;  // per node type; empty for types not updated
  std::vector<detail::HeteroConvRelation<Scalar>> rel_;  // per relation, schema order
};

template <class Scalar>
detail::HeteroConvRelation<Scalar> detail::make_hetero_conv_relation(
    ad::ParameterStore<Scalar>& store, const std::string& prefix, const std::string& relation,
    const RelationOptions& ro, const HeteroConvOptions& o, const std::string& dst_type, bool dst_updated,
    Index in_dst, Index in_src, nn::Rng& rng) {
  if (!dst_updated)
    dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': relation ", relation, " goes into node type ",
                                            dst_type, ", which updated_types excludes"});
  if (ro.message == MessageKind::SourceLinear && ro.edge_attr_dim != 0)
    dyngraph::detail::throw_message<Error>(
        {"HeteroConv '", prefix, "': relation ", relation,
         " has SourceLinear messages, which take no edge attributes (edge_attr_dim = ", ro.edge_attr_dim, ")"});
  const std::string name = parameter_safe_name(relation);
  // The Mlp message is nn::MLP's layers under nn::MLP's names, built here layer by layer so that the forward pass
  // can split the first weight by columns.
  const std::string message = ad::join_name(prefix, "message." + name);
  HeteroConvRelation<Scalar> m;
  if (ro.message == MessageKind::Mlp) {
    m.message_first.emplace(store, ad::join_name(message, "layers.0"), in_dst + in_src + 3 + ro.edge_attr_dim,
                            o.hidden, rng);
    m.message_second.emplace(store, ad::join_name(message, "layers.1"), o.hidden, o.message_dim, rng);
  } else {
    m.message_first.emplace(store, message, in_src, o.message_dim, rng);
  }
  if (ro.aggregation == Aggregation::Softmax)
    m.attention.emplace(store, ad::join_name(prefix, "attention." + name), o.message_dim, 1, rng, false);
  m.update.emplace(store, ad::join_name(prefix, "update." + name), hetero_conv_mlp_options(o, o.message_dim, o.out_dim),
                   rng);
  return m;
}

template <class Scalar>
void detail::check_hetero_conv_edge_attributes(const RelationStore<Scalar>& edges, const RelationOptions& ro,
                                               const std::string& prefix, const std::string& relation) {
  const Index found = edges.edge_attr().cols();
  if ((edges.num_edges() == 0 && found == 0) || found == ro.edge_attr_dim) return;
  dyngraph::detail::throw_message<Error>({"HeteroConv '", prefix, "': relation ", relation, " has ", found,
                                          " edge attribute columns, expected ", ro.edge_attr_dim,
                                          " (RelationOptions::edge_attr_dim); build it with to_relation_store(list, "
                                          "DistanceAttribute::none) if the columns are not message inputs"});
}

template <class Scalar>
ad::Var<Scalar> detail::hetero_conv_relation_term(ad::Tape<Scalar>& tape, const RelationStore<Scalar>& edges,
                                                  const RelationOptions& ro, const HeteroConvRelation<Scalar>& m,
                                                  ad::Var<Scalar> x_src, const MessageNodeTerms<Scalar>& node_terms,
                                                  const RowMatrix<Scalar>& geometry) {
  const Index nd = edges.num_dst();
  // AGG_r: num_dst x message_dim.
  const ad::Var<Scalar> agg = [&] {
    if (ro.message == MessageKind::SourceLinear && ro.aggregation != Aggregation::Softmax)
      return aggregate_neighbors(m.message_first->forward(tape, x_src), edges, ro.aggregation);
    ad::Var<Scalar> msg;  // m_r(e): E x message_dim
    if (ro.message == MessageKind::SourceLinear) {
      msg = ad::gather_rows(m.message_first->forward(tape, x_src), edges.src());
    } else {
      const nn::Linear<Scalar>& first = *m.message_first;
      const Index edge_cols = 3 + ro.edge_attr_dim;
      RowMatrix<Scalar> edge_inputs(edges.num_edges(), edge_cols);  // [geometry, edge attributes]
      edge_inputs.leftCols(3) = geometry;
      edge_inputs.rightCols(edge_cols - 3) = edges.edge_attr();
      const ad::Var<Scalar> w = tape.param(first.weight());
      const ad::Var<Scalar> per_edge = ad::linear(tape.constant(std::move(edge_inputs)),
                                                  ad::slice_cols(w, w.cols() - edge_cols, edge_cols), tape.param(*first.bias()));
      const ad::Var<Scalar> hidden =
          ad::relu_gather_add_blocks(node_terms.receiver, node_terms.receiver_col, edges.dst(), node_terms.sender,
                                     node_terms.sender_col, edges.src(), per_edge);
      msg = m.message_second->forward(tape, hidden);
    }
    switch (ro.aggregation) {
      case Aggregation::Sum:
        return ad::scatter_add_rows(msg, edges.dst(), nd);
      case Aggregation::Mean:
        return ad::scatter_mean_rows(msg, edges.dst(), nd);
      case Aggregation::Max:
        return ad::scatter_max_rows(msg, edges.dst(), nd);
      case Aggregation::Softmax:
        break;
    }
    const ad::Var<Scalar> alpha = ad::segment_softmax(m.attention->forward(tape, msg), edges.dst(), nd);
    return ad::scatter_add_rows(ad::mul(msg, alpha), edges.dst(), nd);
  }();
  return m.update->forward(tape, agg);
}

// The float and double instantiations of the schema-independent parts: extern with DYNGRAPH_COMPILED, defined
// once in the dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_MP_HETERO_CONV(PREFIX, Scalar)                                                      \
  PREFIX template detail::HeteroConvRelation<Scalar> detail::make_hetero_conv_relation<Scalar>(                    \
      ad::ParameterStore<Scalar>&, const std::string&, const std::string&, const RelationOptions&,                 \
      const HeteroConvOptions&, const std::string&, bool, Index, Index, nn::Rng&);                                 \
  PREFIX template void detail::check_hetero_conv_edge_attributes<Scalar>(                                          \
      const RelationStore<Scalar>&, const RelationOptions&, const std::string&, const std::string&);               \
  PREFIX template ad::Var<Scalar> detail::hetero_conv_relation_term<Scalar>(                                       \
      ad::Tape<Scalar>&, const RelationStore<Scalar>&, const RelationOptions&,                                     \
      const detail::HeteroConvRelation<Scalar>&, ad::Var<Scalar>, const detail::MessageNodeTerms<Scalar>&,         \
      const RowMatrix<Scalar>&);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_HETERO_CONV)

}  // namespace dyngraph::mp
