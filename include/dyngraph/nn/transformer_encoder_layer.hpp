#pragma once
/// \file
/// `TransformerEncoderLayer` (torch.nn.TransformerEncoderLayer(..., batch_first=True)) with torch's names:
/// `self_attn.*`, `linear1` (d_model -> dim_feedforward), `linear2`, `norm1`, `norm2`. Post-norm (torch's
/// default): x = norm1(x + SA(x)); x = norm2(x + FF(x)). Pre-norm (norm_first): x = x + SA(norm1(x));
/// x = x + FF(norm2(x)). FF(x) = linear2(dropout(act(linear1(x)))); SA and FF outputs pass dropout1 and
/// dropout2. forward is not const: dropout advances its RNG in training mode. Call eval() for inference.

#include <cstdint>
#include <string>

#include "dyngraph/nn/dropout.hpp"
#include "dyngraph/nn/layer_norm.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/multi_head_attention.hpp"

namespace dyngraph::nn {

struct TransformerEncoderLayerOptions {
  Index d_model = 0;
  Index num_heads = 1;
  Index dim_feedforward = 2048;
  Activation activation = Activation::ReLU;
  bool norm_first = false;
  double dropout = 0.1;
  double layer_norm_eps = 1e-5;
  std::uint64_t dropout_seed = 0;  ///< seeds the three dropouts (seed, seed + 1, seed + 2)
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
        dropout_(opt.dropout, opt.dropout_seed),
        dropout1_(opt.dropout, opt.dropout_seed + 1),
        dropout2_(opt.dropout, opt.dropout_seed + 2) {}

  /// x: (batch * L) x d_model, `batch` sequences of length L -> same shape.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x, Index batch, const AttentionMasks& masks = {}) {
    if (opt_.norm_first) {
      x = ad::add(x, self_attention_block(tape, norm1_.forward(tape, x), batch, masks));
      return ad::add(x, feed_forward_block(tape, norm2_.forward(tape, x)));
    }
    x = norm1_.forward(tape, ad::add(x, self_attention_block(tape, x, batch, masks)));
    return norm2_.forward(tape, ad::add(x, feed_forward_block(tape, x)));
  }

  /// Training mode switches the dropouts on (the default), eval mode off.
  void train(bool on = true) noexcept {
    dropout_.train(on);
    dropout1_.train(on);
    dropout2_.train(on);
  }
  void eval() noexcept { train(false); }
  const TransformerEncoderLayerOptions& options() const noexcept { return opt_; }

private:
  Var<Scalar> self_attention_block(Tape<Scalar>& tape, Var<Scalar> x, Index batch, const AttentionMasks& masks) {
    return dropout1_.forward(tape, self_attn_.forward(tape, x, x, x, batch, masks));
  }
  Var<Scalar> feed_forward_block(Tape<Scalar>& tape, Var<Scalar> x) {
    const Var<Scalar> h = dropout_.forward(tape, activate(opt_.activation, linear1_.forward(tape, x)));
    return dropout2_.forward(tape, linear2_.forward(tape, h));
  }

  TransformerEncoderLayerOptions opt_;
  MultiHeadAttention<Scalar> self_attn_;
  Linear<Scalar> linear1_;
  Linear<Scalar> linear2_;
  LayerNorm<Scalar> norm1_;
  LayerNorm<Scalar> norm2_;
  Dropout<Scalar> dropout_;
  Dropout<Scalar> dropout1_;
  Dropout<Scalar> dropout2_;
};

}  // namespace dyngraph::nn
