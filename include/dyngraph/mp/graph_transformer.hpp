#pragma once
/// \file
/// `GraphTransformerLayer<Schema, Dst>`: multi-head attention of the nodes of type Dst over their in-edges,
/// with ONE softmax over all in-edges of a destination across every relation into Dst (plus an optional
/// self-loop), then the post-norm Transformer block (torch.nn.TransformerEncoderLayer order):
///
///     q_i = W_q x_i;   for an edge e = (j -> i) of relation r:
///     k_e = W_k x_j + P_k [dx, dy, dist] + t_k[r],   v_e = W_v x_j + P_v [dx, dy, dist] + t_v[r]
///     alpha_e,h = softmax over all in-edges e' of i of  q_i,h . k_e',h / sqrt(d / heads)
///     a_i = W_o (sum_e alpha_e v_e) + b_o
///     y_i = LN2(u_i + FF(u_i)),  u_i = LN1(x_i + a_i),  FF = Linear(d, ff) -> ReLU -> Linear(ff, d)
///
/// (dx, dy) = c_j - c_i (map frame) or R_i (c_j - c_i) (RelativeFrame::receiver: rotated into the `heading`
/// attribute of the Dst store), dist = |c_j - c_i|, all three divided by `position_scale` (metres per unit; the
/// graph stays in metres); t_k, t_v are learned per-relation (edge-type) embeddings, the self-loop being one
/// more type with zero relative position. W_k x and W_v x are computed once per sender node, so the d x d
/// projections cost O(N d^2), not O(E d^2); ad::edge_attention forms each edge's key and value from them, the
/// type embedding and the position term as it uses them (no E x d matrix is recorded). All node types that send into Dst must have d_model
/// features (W_k, W_v are shared). A destination without in-edges (and no self-loop) attends to nothing: its
/// attention output is b_o. Parameters under `prefix`: query, key, value, key_position, value_position,
/// key_type, value_type, out, norm1, norm2, ff.
/// Lifetimes: the store must outlive the layer and the tapes it records on. Thread safety: forward only reads the
/// parameters.

#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/nn/layer_norm.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/mlp.hpp"

namespace dyngraph::mp {

struct GraphTransformerOptions {
  Index d_model = 0;
  Index heads = 1;         ///< must divide d_model
  Index ff_dim = 0;        ///< feed-forward width (0: 2 * d_model)
  bool self_loops = true;  ///< every destination also attends to itself
  RelativeFrame relative_frame = RelativeFrame::map;  ///< frame of the position encoding's (dx, dy)
  double position_scale = 1.0;                        ///< metres per unit of [dx, dy, dist] (> 0)
};

template <class Schema, class Dst, class Scalar = float>
class GraphTransformerLayer : public nn::Module<Scalar> {
public:
  using Features = NodeFeatures<Schema, Scalar>;
  static constexpr std::size_t dst_index = Schema::template node_index<Dst>();
  static constexpr Index num_types = static_cast<Index>(Schema::template relations_into<Dst>::size) + 1;

  GraphTransformerLayer(ad::ParameterStore<Scalar>& store, std::string prefix, GraphTransformerOptions o, nn::Rng& rng)
      : nn::Module<Scalar>(store, std::move(prefix)),
        o_(check(o, this->prefix())),
        query_(store, this->child_name("query"), o_.d_model, o_.d_model, rng),
        key_(store, this->child_name("key"), o_.d_model, o_.d_model, rng),
        value_(store, this->child_name("value"), o_.d_model, o_.d_model, rng),
        key_pos_(store, this->child_name("key_position"), 3, o_.d_model, rng, false),
        value_pos_(store, this->child_name("value_position"), 3, o_.d_model, rng, false),
        key_type_(&this->add_parameter("key_type", nn::normal_init<Scalar>(num_types, o_.d_model, 0.02, rng))),
        value_type_(&this->add_parameter("value_type", nn::normal_init<Scalar>(num_types, o_.d_model, 0.02, rng))),
        out_(store, this->child_name("out"), o_.d_model, o_.d_model, rng),
        norm1_(store, this->child_name("norm1"), o_.d_model),
        norm2_(store, this->child_name("norm2"), o_.d_model),
        ff_(store, this->child_name("ff"), nn::MLPOptions{o_.d_model, o_.ff_dim, o_.d_model, 2}, rng) {}

  /// Updates the Dst features of x on graph g: N_Dst x d_model -> N_Dst x d_model (other types unchanged).
  /// Throws dyngraph::Error if a feature width differs from d_model, or if the receiver frame is asked for and
  /// the Dst store lacks a valid `heading` attribute (only read when some relation into Dst has edges).
  Features forward(ad::Tape<Scalar>& tape, const HeteroGraph<Schema, Scalar>& g, const Features& x) const {
    const ad::Var<Scalar> xd = x.at(dst_index);
    const Index n = xd.rows();
    if (xd.cols() != o_.d_model)
      throw Error("GraphTransformerLayer '" + this->prefix() + "': destination features have " +
                  std::to_string(xd.cols()) + " columns, expected " + std::to_string(o_.d_model));
    // Every attended edge e: its sender's row in the stacked per-sender projections, its edge type, its
    // destination and its geometry row (zero for self-loops).
    std::vector<ad::Var<Scalar>> sender_keys, sender_values;
    std::array<Index, Schema::num_node_types> sender_offset;
    sender_offset.fill(-1);
    Index num_senders = 0;
    std::vector<Index> sender_row, type_of_edge, dst;
    std::vector<RowMatrix<Scalar>> geometry;
    auto add_edges = [&](std::size_t src_type, std::span<const Index> src, std::span<const Index> d, Index type) {
      if (sender_offset[src_type] < 0) {
        sender_offset[src_type] = num_senders;
        num_senders += x.at(src_type).rows();
        sender_keys.push_back(key_.forward(tape, x.at(src_type)));
        sender_values.push_back(value_.forward(tape, x.at(src_type)));
      }
      for (Index j : src) sender_row.push_back(sender_offset[src_type] + j);
      type_of_edge.insert(type_of_edge.end(), src.size(), type);
      dst.insert(dst.end(), d.begin(), d.end());
    };
    Index type = 0;
    Schema::for_each_relation([&](auto tag) {
      using R = typename decltype(tag)::type;
      if constexpr (std::is_same_v<typename R::Dst, Dst>) {
        constexpr std::size_t si = Schema::template node_index<typename R::Src>();
        const RelationStore<Scalar>& edges = g.template edges<R>();
        if (edges.num_edges() > 0) {
          if (x.at(si).cols() != o_.d_model)
            throw Error("GraphTransformerLayer '" + this->prefix() + "': source features of " + R::name() + " have " +
                        std::to_string(x.at(si).cols()) + " columns, expected " + std::to_string(o_.d_model));
          add_edges(si, edges.src(), edges.dst(), type);
          geometry.push_back(edge_geometry<R>(g, o_.relative_frame, o_.position_scale));
        }
        ++type;
      }
    });
    std::vector<Index> self(static_cast<std::size_t>(n));
    for (Index i = 0; i < n; ++i) self[static_cast<std::size_t>(i)] = i;
    if (o_.self_loops && n > 0) {
      add_edges(dst_index, self, self, type);
      geometry.push_back(RowMatrix<Scalar>::Zero(n, 3));
    }

    const Index d = o_.d_model;
    ad::Var<Scalar> attended;
    if (dst.empty()) {
      attended = tape.constant(RowMatrix<Scalar>::Zero(n, d));
    } else {
      RowMatrix<Scalar> positions(static_cast<Index>(dst.size()), 3);
      Index row = 0;
      for (const RowMatrix<Scalar>& p : geometry) {
        positions.middleRows(row, p.rows()) = p;
        row += p.rows();
      }
      const ad::Var<Scalar> pos = tape.constant(std::move(positions));
      const Scalar scale = Scalar(1) / std::sqrt(static_cast<Scalar>(d / o_.heads));
      attended = ad::edge_attention<Scalar>(
          query_.forward(tape, xd),
          {stack_rows(sender_keys), tape.param(*key_type_), tape.param(key_pos_.weight())},
          {stack_rows(sender_values), tape.param(*value_type_), tape.param(value_pos_.weight())},
          {dst, sender_row, type_of_edge, pos}, o_.heads, scale);
    }
    const ad::Var<Scalar> u = norm1_.forward(tape, ad::add(xd, out_.forward(tape, attended)));
    Features y = x;
    y.at(dst_index) = norm2_.forward(tape, ad::add(u, ff_.forward(tape, u)));
    return y;
  }

  const GraphTransformerOptions& options() const noexcept { return o_; }

private:
  static GraphTransformerOptions check(GraphTransformerOptions o, const std::string& prefix) {
    if (o.d_model <= 0 || o.heads <= 0 || o.d_model % o.heads != 0)
      throw Error("GraphTransformerLayer '" + prefix + "': d_model must be a positive multiple of heads");
    check_position_scale(o.position_scale, "GraphTransformerLayer '" + prefix + "'");
    if (o.ff_dim == 0) o.ff_dim = 2 * o.d_model;
    return o;
  }

  // The parts one above the other, without a copy for a single part.
  static ad::Var<Scalar> stack_rows(const std::vector<ad::Var<Scalar>>& parts) {
    return parts.size() == 1 ? parts[0] : ad::concat_rows(parts);
  }

  GraphTransformerOptions o_;
  nn::Linear<Scalar> query_, key_, value_, key_pos_, value_pos_;
  ad::Parameter<Scalar>* key_type_;
  ad::Parameter<Scalar>* value_type_;
  nn::Linear<Scalar> out_;
  nn::LayerNorm<Scalar> norm1_, norm2_;
  nn::MLP<Scalar> ff_;
};

}  // namespace dyngraph::mp
