#pragma once
/// \file
/// `TransformerEncoderLayer` (torch.nn.TransformerEncoderLayer(..., batch_first=True)) with torch's names:
/// `self_attn.*`, `linear1` (d_model -> dim_feedforward), `linear2`, `norm1`, `norm2`. Post-norm (torch's
/// default): x = norm1(x + SA(x)); x = norm2(x + FF(x)). Pre-norm (norm_first): x = x + SA(norm1(x));
/// x = x + FF(norm2(x)). FF(x) = linear2(dropout(act(linear1(x)))); SA and FF outputs pass dropout1 and
/// dropout2. forward is const and reads only the parameters, so one layer may run on several tapes (threads) at
/// once. Dropout is on only when forward gets a generator (training); without one (the default) the layer is
/// deterministic (eval mode). With a generator the three dropouts draw, per call, in this fixed order:
/// dropout1 (attention output, (B L) x d_model draws), dropout (feed-forward hidden, (B L) x dim_feedforward),
/// dropout2 (feed-forward output, (B L) x d_model), each in row-major order; the same in both norm orders.

#include <string>

#include "dyngraph/nn/dropout.hpp"
#include "dyngraph/nn/layer_norm.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/multi_head_attention.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

struct TransformerEncoderLayerOptions {
  Index d_model = 0;
  Index num_heads = 1;
  Index dim_feedforward = 2048;
  Activation activation = Activation::ReLU;
  bool norm_first = false;
  double dropout = 0.1;
  double layer_norm_eps = 1e-5;
};

template <class Scalar>
class TransformerEncoderLayer : public Module<Scalar> {
public:
  TransformerEncoderLayer(ParameterStore<Scalar>& store, std::string prefix, const TransformerEncoderLayerOptions& opt,
                          Rng& rng)
      : Module<Scalar>(store, std::move(prefix)),
        opt_(opt),
        self_attn_(store, this->child_name("self_attn"), opt.d_model, opt.num_heads, rng),
        linear1_(store, this->child_name("linear1"), opt.d_model, opt.dim_feedforward, rng),
        linear2_(store, this->child_name("linear2"), opt.dim_feedforward, opt.d_model, rng),
        norm1_(store, this->child_name("norm1"), opt.d_model, opt.layer_norm_eps),
        norm2_(store, this->child_name("norm2"), opt.d_model, opt.layer_norm_eps),
        dropout_(opt.dropout) {}

  /// x: (batch * L) x d_model, `batch` sequences of length L -> same shape. dropout_rng == nullptr: eval mode
  /// (no dropout); otherwise training mode, drawing the dropout masks from *dropout_rng (see the file comment).
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x, Index batch, const AttentionMasks& masks = {},
                      Rng* dropout_rng = nullptr) const {
    if (opt_.norm_first) {
      x = ad::add(x, self_attention_block(tape, norm1_.forward(tape, x), batch, masks, dropout_rng));
      return ad::add(x, feed_forward_block(tape, norm2_.forward(tape, x), dropout_rng));
    }
    x = norm1_.forward(tape, ad::add(x, self_attention_block(tape, x, batch, masks, dropout_rng)));
    return norm2_.forward(tape, ad::add(x, feed_forward_block(tape, x, dropout_rng)));
  }

  const TransformerEncoderLayerOptions& options() const noexcept { return opt_; }

private:
  // dropout1 of torch
  Var<Scalar> self_attention_block(Tape<Scalar>& tape, Var<Scalar> x, Index batch, const AttentionMasks& masks,
                                   Rng* rng) const {
    return dropout_.forward(tape, self_attn_.forward(tape, x, x, x, batch, masks), rng);
  }
  // dropout (hidden), then dropout2 (output) of torch
  Var<Scalar> feed_forward_block(Tape<Scalar>& tape, Var<Scalar> x, Rng* rng) const {
    const Var<Scalar> h = dropout_.forward(tape, activate(opt_.activation, linear1_.forward(tape, x)), rng);
    return dropout_.forward(tape, linear2_.forward(tape, h), rng);
  }

  TransformerEncoderLayerOptions opt_;
  MultiHeadAttention<Scalar> self_attn_;
  Linear<Scalar> linear1_;
  Linear<Scalar> linear2_;
  LayerNorm<Scalar> norm1_;
  LayerNorm<Scalar> norm2_;
  Dropout<Scalar> dropout_;  // torch's dropout, dropout1 and dropout2 share p and hold no state
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_TRANSFORMER_ENCODER_LAYER(PREFIX, Scalar) \
  PREFIX template class TransformerEncoderLayer<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_TRANSFORMER_ENCODER_LAYER)

}  // namespace dyngraph::nn
