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
///           [geometry, edge attributes] W_r^T + b per edge, with the ReLU, in one ad::relu_gather_add_rows node;
///           the same function as the concatenation, with
///           O(N d h) instead of O(E d h) work for the node terms. MessageKind::SourceLinear: W_r x_j + b_r (no
///           receiver or geometry terms, no edge attributes), which runs the fused kernel (aggregate_neighbors)
///           for sum, mean and max: no E x F matrix is built.
///   AGG_r   sum, mean (divides by the number of messages received), max, or softmax attention
///           (score a_r . m_r(e), softmax over i's in-edges of r, weighted sum of the messages).
///   f_r     a 2-layer MLP message_dim -> hidden -> out_dim; g_T a 2-layer MLP in_T -> hidden -> out_dim.
///   mask_r  1 if i has at least one in-edge of r, else 0: a relation without an incoming edge contributes
///           exactly 0 (f_r(0) would not be 0).
///
/// Parameter names under `prefix`: self.<type>.*, message.<relation>.* (Mlp: layers.0.weight is
/// hidden x (in_dst + in_src + 3 + edge_attr_dim), as nn::MLP names it), attention.<relation>.weight,
/// update.<relation>.* (relation names with "->" spelled "__").
/// Node types listed as updated (HeteroConvOptions::updated_types, default all) get an output z_T (types
/// without incoming relations get g_T(x) only); a type that is not updated has no self.<type> parameters, may
/// only send, and its output Var is its input Var unchanged (in_T columns, not out_dim).
/// Thread safety: forward only reads the parameters, so one layer may run on several tapes at once.

#include <optional>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/mp/aggregation.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/mlp.hpp"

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
      throw Error("HeteroConv '" + this->prefix() + "': in_dims has " + std::to_string(o_.in_dims.size()) +
                  " entries, the schema has " + std::to_string(Schema::num_node_types) + " node types");
    if (o_.out_dim <= 0) throw Error("HeteroConv '" + this->prefix() + "': out_dim must be > 0");
    check_position_scale(o_.position_scale, "HeteroConv '" + this->prefix() + "'");
    if (o_.message_dim == 0) o_.message_dim = o_.out_dim;
    if (o_.hidden == 0) o_.hidden = o_.out_dim;
    if (o_.relations.empty()) o_.relations.assign(Schema::num_relations, o_.relation);
    if (o_.relations.size() != Schema::num_relations)
      throw Error("HeteroConv '" + this->prefix() + "': relations has " + std::to_string(o_.relations.size()) +
                  " entries, the schema has " + std::to_string(Schema::num_relations) + " relations");
    if (o_.updated_types.empty()) o_.updated_types.assign(Schema::num_node_types, true);
    if (o_.updated_types.size() != Schema::num_node_types)
      throw Error("HeteroConv '" + this->prefix() + "': updated_types has " +
                  std::to_string(o_.updated_types.size()) + " entries, the schema has " +
                  std::to_string(Schema::num_node_types) + " node types");
    const auto meta = Schema::metadata();
    self_.resize(Schema::num_node_types);
    for (std::size_t t = 0; t < Schema::num_node_types; ++t)
      if (o_.updated_types[t])
        self_[t].emplace(store, this->child_name("self." + meta.node_types[t]), mlp_options(o_.in_dims[t], o_.out_dim),
                         rng);
    std::size_t r = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      const RelationOptions& ro = o_.relations[r];
      const std::string name = parameter_safe_name(R::name());
      const std::size_t di = Schema::template node_index<typename R::Dst>();
      if (!o_.updated_types[di])
        throw Error("HeteroConv '" + this->prefix() + "': relation " + R::name() + " goes into node type " +
                    meta.node_types[di] + ", which updated_types excludes");
      if (ro.message == MessageKind::SourceLinear && ro.edge_attr_dim != 0)
        throw Error("HeteroConv '" + this->prefix() + "': relation " + R::name() +
                    " has SourceLinear messages, which take no edge attributes (edge_attr_dim = " +
                    std::to_string(ro.edge_attr_dim) + ")");
      const Index in_src = o_.in_dims[Schema::template node_index<typename R::Src>()];
      const Index in_dst = o_.in_dims[di];
      // The Mlp message is nn::MLP's layers under nn::MLP's names, built here layer by layer so that forward can
      // split the first weight by columns.
      const std::string message = this->child_name("message." + name);
      RelationModules m;
      if (ro.message == MessageKind::Mlp) {
        m.message_first.emplace(store, ad::join_name(message, "layers.0"), in_dst + in_src + 3 + ro.edge_attr_dim,
                                o_.hidden, rng);
        m.message_second.emplace(store, ad::join_name(message, "layers.1"), o_.hidden, o_.message_dim, rng);
      } else {
        m.message_first.emplace(store, message, in_src, o_.message_dim, rng);
      }
      if (ro.aggregation == Aggregation::Softmax)
        m.attention.emplace(store, this->child_name("attention." + name), o_.message_dim, 1, rng, false);
      m.update.emplace(store, this->child_name("update." + name), mlp_options(o_.message_dim, o_.out_dim), rng);
      rel_.push_back(std::move(m));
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
    Features out;
    std::array<std::vector<ad::Var<Scalar>>, Schema::num_node_types> terms;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      if (x.at(t).cols() != o_.in_dims[t])
        throw Error("HeteroConv '" + this->prefix() + "': features of node type " + Schema::metadata().node_types[t] +
                    " have " + std::to_string(x.at(t).cols()) + " columns, expected " + std::to_string(o_.in_dims[t]));
      if (self_[t]) terms[t].push_back(self_[t]->forward(tape, x.at(t)));
    }
    std::size_t r = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      constexpr std::size_t di = Schema::template node_index<typename R::Dst>();
      const RelationStore<Scalar>& edges = g.template edges<R>();
      const std::size_t ri = r++;
      check_edge_attributes<R>(edges, o_.relations[ri]);
      if (edges.num_edges() == 0) return;  // every destination is isolated: the term is exactly 0
      const ad::Var<Scalar> agg = aggregate<R>(tape, g, ri, x);
      ad::Var<Scalar> h = rel_[ri].update->forward(tape, agg);
      const RowMatrix<Scalar> mask = has_in_edges(edges);
      if (mask.minCoeff() < Scalar(1)) h = ad::mul(h, tape.constant(mask));
      terms[di].push_back(h);
    });
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      if (terms[t].empty()) {
        out.at(t) = x.at(t);
        continue;
      }
      out.at(t) = terms[t].size() == 1 ? terms[t][0] : ad::add_n(std::span<const ad::Var<Scalar>>(terms[t]));
    }
    return out;
  }

  const HeteroConvOptions& options() const noexcept { return o_; }

private:
  struct RelationModules {
    std::optional<nn::Linear<Scalar>> message_first;   // Mlp: the first layer; SourceLinear: the message
    std::optional<nn::Linear<Scalar>> message_second;  // Mlp only
    std::optional<nn::Linear<Scalar>> attention;
    std::optional<nn::MLP<Scalar>> update;
  };

  nn::MLPOptions mlp_options(Index in, Index out) const {
    nn::MLPOptions m;
    m.in = in;
    m.hidden = o_.hidden;
    m.out = out;
    m.depth = 2;
    return m;
  }

  // The width of R's edge attributes must be what its message reads: checked whenever the store has edges or
  // columns, so that a store built with a distance column fails the same way with or without edges.
  template <class R>
  void check_edge_attributes(const RelationStore<Scalar>& edges, const RelationOptions& ro) const {
    const Index found = edges.edge_attr().cols();
    if ((edges.num_edges() == 0 && found == 0) || found == ro.edge_attr_dim) return;
    throw Error("HeteroConv '" + this->prefix() + "': relation " + R::name() + " has " + std::to_string(found) +
                " edge attribute columns, expected " + std::to_string(ro.edge_attr_dim) +
                " (RelationOptions::edge_attr_dim); build it with to_relation_store(list, DistanceAttribute::none) "
                "if the columns are not message inputs");
  }

  // m_r(e) for every edge of R with an Mlp message (see the file comment): E x message_dim.
  template <class R>
  ad::Var<Scalar> mlp_messages(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, std::size_t ri,
                               const Features& x) const {
    constexpr std::size_t si = Schema::template node_index<typename R::Src>();
    constexpr std::size_t di = Schema::template node_index<typename R::Dst>();
    const RelationStore<Scalar>& edges = g.template edges<R>();
    const nn::Linear<Scalar>& first = *rel_[ri].message_first;
    const Index in_dst = o_.in_dims[di], in_src = o_.in_dims[si], edge_cols = 3 + o_.relations[ri].edge_attr_dim;
    RowMatrix<Scalar> edge_inputs(edges.num_edges(), edge_cols);  // [geometry, edge attributes]
    edge_inputs.leftCols(3) = edge_geometry<R>(g, o_.relative_frame, o_.position_scale);
    edge_inputs.rightCols(edge_cols - 3) = edges.edge_attr();
    const ad::Var<Scalar> w = tape.param(first.weight());
    const ad::Var<Scalar> receiver = ad::linear(x.at(di), ad::slice_cols(w, 0, in_dst));    // N_dst x hidden
    const ad::Var<Scalar> sender = ad::linear(x.at(si), ad::slice_cols(w, in_dst, in_src));  // N_src x hidden
    const ad::Var<Scalar> per_edge = ad::linear(tape.constant(std::move(edge_inputs)),
                                                ad::slice_cols(w, in_dst + in_src, edge_cols), tape.param(*first.bias()));
    const ad::Var<Scalar> hidden = ad::relu_gather_add_rows(receiver, edges.dst(), sender, edges.src(), per_edge);
    return rel_[ri].message_second->forward(tape, hidden);
  }

  // AGG_r of relation R (index ri): num_dst x message_dim.
  template <class R>
  ad::Var<Scalar> aggregate(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, std::size_t ri,
                            const Features& x) const {
    constexpr std::size_t si = Schema::template node_index<typename R::Src>();
    const RelationStore<Scalar>& edges = g.template edges<R>();
    const RelationOptions& ro = o_.relations[ri];
    const RelationModules& m = rel_[ri];
    const Index nd = edges.num_dst();
    if (ro.message == MessageKind::SourceLinear && ro.aggregation != Aggregation::Softmax)
      return aggregate_neighbors(m.message_first->forward(tape, x.at(si)), edges, ro.aggregation);
    const ad::Var<Scalar> msg = ro.message == MessageKind::SourceLinear
                                    ? ad::gather_rows(m.message_first->forward(tape, x.at(si)), edges.src())
                                    : mlp_messages<R>(tape, g, ri, x);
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
  }

  HeteroConvOptions o_;
  std::vector<std::optional<nn::MLP<Scalar>>> self_;  // per node type; empty for types not updated
  std::vector<RelationModules> rel_;
};

}  // namespace dyngraph::mp
