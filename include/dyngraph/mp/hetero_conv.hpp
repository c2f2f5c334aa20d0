#pragma once
/// \file
/// `HeteroConv`: the generic heterogeneous message-passing operator over any schema (ProgD's Eq. hgcn,
/// generalised). For every node type T with features x (N_T x in_T):
///
///     z_i = g_T(x_i) + sum over relations r into T of  mask_r(i) * f_r( AGG_r over j in N_r(i) of m_r(e) )
///
///   m_r(e)  message of edge e = (j -> i). MessageKind::Mlp (default): a 2-layer MLP on
///           [x_i, x_j, dx, dy, |c_j - c_i|, edge attributes] with (dx, dy) = c_j - c_i in metres (map frame,
///           not rotated). MessageKind::SourceLinear: W_r x_j + b_r (no receiver or geometry terms), which runs
///           the fused kernel (aggregate_neighbors) for sum, mean and max: no E x F matrix is built.
///   AGG_r   sum, mean (divides by the number of messages received), max, or softmax attention
///           (score a_r . m_r(e), softmax over i's in-edges of r, weighted sum of the messages).
///   f_r     a 2-layer MLP message_dim -> hidden -> out_dim; g_T a 2-layer MLP in_T -> hidden -> out_dim.
///   mask_r  1 if i has at least one in-edge of r, else 0: a relation without an incoming edge contributes
///           exactly 0 (f_r(0) would not be 0).
///
/// Parameter names under `prefix`: self.<type>.*, message.<relation>.*, attention.<relation>.weight,
/// update.<relation>.* (relation names with "->" spelled "__").
/// Every node type gets an output (types without incoming relations get g_T(x) only).
/// Thread safety: forward only reads the parameters, so one layer may run on several tapes at once.

#include <optional>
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
  Index edge_attr_dim = 0;  ///< columns of the relation's edge_attr() fed to an Mlp message (0: none)
};

struct HeteroConvOptions {
  std::vector<Index> in_dims;              ///< input features per node type, schema order
  Index out_dim = 0;                       ///< output features of every node type
  Index message_dim = 0;                   ///< width of messages (0: out_dim)
  Index hidden = 0;                        ///< hidden width of the MLPs (0: out_dim)
  RelationOptions relation;                ///< options of every relation not listed in `relations`
  std::vector<RelationOptions> relations;  ///< per relation, schema order (empty: all `relation`)
};

template <class Schema, class Scalar = float>
class HeteroConv : public nn::Module<Scalar> {
public:
  using Features = NodeFeatures<Schema, Scalar>;

  HeteroConv(ad::ParameterStore<Scalar>& store, std::string prefix, HeteroConvOptions options, nn::Rng& rng)
      : nn::Module<Scalar>(store, std::move(prefix)), o_(std::move(options)) {
    if (o_.in_dims.size() != Schema::num_node_types)
      throw Error("HeteroConv '" + this->prefix() + "': in_dims has " + std::to_string(o_.in_dims.size()) +
                  " entries, the schema has " + std::to_string(Schema::num_node_types) + " node types");
    if (o_.out_dim <= 0) throw Error("HeteroConv '" + this->prefix() + "': out_dim must be > 0");
    if (o_.message_dim == 0) o_.message_dim = o_.out_dim;
    if (o_.hidden == 0) o_.hidden = o_.out_dim;
    if (o_.relations.empty()) o_.relations.assign(Schema::num_relations, o_.relation);
    if (o_.relations.size() != Schema::num_relations)
      throw Error("HeteroConv '" + this->prefix() + "': relations has " + std::to_string(o_.relations.size()) +
                  " entries, the schema has " + std::to_string(Schema::num_relations) + " relations");
    const auto meta = Schema::metadata();
    for (std::size_t t = 0; t < Schema::num_node_types; ++t)
      self_.emplace_back(store, this->child_name("self." + meta.node_types[t]), mlp_options(o_.in_dims[t], o_.out_dim),
                         rng);
    std::size_t r = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      const RelationOptions& ro = o_.relations[r];
      const std::string name = parameter_safe_name(R::name());
      const Index in_src = o_.in_dims[Schema::template node_index<typename R::Src>()];
      const Index in_dst = o_.in_dims[Schema::template node_index<typename R::Dst>()];
      RelationModules m;
      if (ro.message == MessageKind::Mlp)
        m.message_mlp.emplace(store, this->child_name("message." + name),
                              mlp_options(in_dst + in_src + 3 + ro.edge_attr_dim, o_.message_dim), rng);
      else
        m.message_linear.emplace(store, this->child_name("message." + name), in_src, o_.message_dim, rng);
      if (ro.aggregation == Aggregation::Softmax)
        m.attention.emplace(store, this->child_name("attention." + name), o_.message_dim, 1, rng, false);
      m.update.emplace(store, this->child_name("update." + name), mlp_options(o_.message_dim, o_.out_dim), rng);
      rel_.push_back(std::move(m));
      ++r;
    });
  }

  /// One layer on graph `g` with input features `x` (x.get<T>() is N_T x in_T) -> N_T x out_dim per type.
  /// Coordinates and edges are read from `g` during the call; the tape keeps copies of what backward needs.
  /// Throws dyngraph::Error if a feature width or a relation's edge attribute width differs from the options.
  Features forward(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, const Features& x) const {
    Features out;
    std::array<std::vector<ad::Var<Scalar>>, Schema::num_node_types> terms;
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      if (x.at(t).cols() != o_.in_dims[t])
        throw Error("HeteroConv '" + this->prefix() + "': features of node type " + Schema::metadata().node_types[t] +
                    " have " + std::to_string(x.at(t).cols()) + " columns, expected " + std::to_string(o_.in_dims[t]));
      terms[t].push_back(self_[t].forward(tape, x.at(t)));
    }
    std::size_t r = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      constexpr std::size_t si = Schema::template node_index<typename R::Src>();
      constexpr std::size_t di = Schema::template node_index<typename R::Dst>();
      const RelationStore<Scalar>& edges = g.template edges<R>();
      const std::size_t ri = r++;
      if (edges.num_edges() == 0) return;  // every destination is isolated: the term is exactly 0
      const ad::Var<Scalar> agg = aggregate(tape, g, ri, edges, si, di, x);
      ad::Var<Scalar> h = rel_[ri].update->forward(tape, agg);
      const RowMatrix<Scalar> mask = has_in_edges(edges);
      if (mask.minCoeff() < Scalar(1)) h = ad::mul(h, tape.constant(mask));
      terms[di].push_back(h);
    });
    for (std::size_t t = 0; t < Schema::num_node_types; ++t) {
      ad::Var<Scalar> z = terms[t][0];
      for (std::size_t k = 1; k < terms[t].size(); ++k) z = ad::add(z, terms[t][k]);
      out.at(t) = z;
    }
    return out;
  }

  const HeteroConvOptions& options() const noexcept { return o_; }

private:
  struct RelationModules {
    std::optional<nn::MLP<Scalar>> message_mlp;
    std::optional<nn::Linear<Scalar>> message_linear;
    std::optional<nn::Linear<Scalar>> attention;
    std::optional<nn::MLP<Scalar>> update;
  };

  static std::string relation_name(std::size_t ri) {
    const auto& n = Schema::metadata().relations[ri];
    return n[0] + "->" + n[1] + "->" + n[2];
  }

  nn::MLPOptions mlp_options(Index in, Index out) const {
    nn::MLPOptions m;
    m.in = in;
    m.hidden = o_.hidden;
    m.out = out;
    m.depth = 2;
    return m;
  }

  // AGG_r of relation ri: num_dst x message_dim.
  template <class Graph>
  ad::Var<Scalar> aggregate(ad::Tape<Scalar>& tape, const Graph& g, std::size_t ri, const RelationStore<Scalar>& edges,
                            std::size_t si, std::size_t di, const Features& x) const {
    const RelationOptions& ro = o_.relations[ri];
    const RelationModules& m = rel_[ri];
    const Index nd = edges.num_dst();
    if (ro.message == MessageKind::SourceLinear && ro.aggregation != Aggregation::Softmax)
      return aggregate_neighbors(m.message_linear->forward(tape, x.at(si)), edges, ro.aggregation);
    ad::Var<Scalar> msg;
    if (ro.message == MessageKind::SourceLinear) {
      msg = ad::gather_rows(m.message_linear->forward(tape, x.at(si)), edges.src());
    } else {
      if (edges.edge_attr().cols() != ro.edge_attr_dim)
        throw Error("HeteroConv '" + this->prefix() + "': relation " + relation_name(ri) + " has " +
                    std::to_string(edges.edge_attr().cols()) + " edge attribute columns, expected " +
                    std::to_string(ro.edge_attr_dim));
      std::vector<ad::Var<Scalar>> parts{
          ad::gather_rows(x.at(di), edges.dst()), ad::gather_rows(x.at(si), edges.src()),
          tape.constant(relative_positions(edges, g.nodes_at(si).coordinates(), g.nodes_at(di).coordinates()))};
      if (ro.edge_attr_dim > 0) parts.push_back(tape.constant(edges.edge_attr()));
      msg = m.message_mlp->forward(tape, ad::concat_cols(parts));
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
  }

  HeteroConvOptions o_;
  std::vector<nn::MLP<Scalar>> self_;
  std::vector<RelationModules> rel_;
};

}  // namespace dyngraph::mp
