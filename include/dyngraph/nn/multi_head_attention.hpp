#pragma once
/// \file
/// `MultiHeadAttention` (torch.nn.MultiheadAttention(embed_dim, num_heads, batch_first=True), kdim = vdim =
/// embed_dim). Parameters as in torch's state_dict: `in_proj_weight` 3E x E (rows: W_q, W_k, W_v; xavier
/// uniform), `in_proj_bias` 1 x 3E (zeros), `out_proj.weight` E x E (U(+-1/sqrt E)), `out_proj.bias` 1 x E
/// (zeros). Many independent sequences go through one call: `batch` sequences of equal (padded) length
/// stacked by rows, so query is (batch * L) x E and key/value are (batch * S) x E. Masks use torch's boolean
/// convention (true = blocked); see ad::AttentionMasks. Returns the attention output only (no weights).

#include <string>

#include "dyngraph/autodiff/attention.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

using ad::AttentionMasks;

template <class Scalar>
class MultiHeadAttention : public Module<Scalar> {
public:
  MultiHeadAttention(ParameterStore<Scalar>& store, std::string prefix, Index embed_dim, Index num_heads, Rng& rng)
      : Module<Scalar>(store, std::move(prefix)), embed_(embed_dim), heads_(num_heads) {
    if (num_heads < 1 || embed_dim % num_heads != 0)
      dyngraph::detail::throw_message<Error>(
          {"MultiHeadAttention '", this->prefix(), "': num_heads must divide embed_dim"});
    const double in_bound = xavier_uniform_bound(embed_dim, 3 * embed_dim);
    in_w_ = &this->add_parameter("in_proj_weight", uniform_init<Scalar>(3 * embed_dim, embed_dim, in_bound, rng));
    in_b_ = &this->add_parameter("in_proj_bias", RowMatrix<Scalar>::Zero(1, 3 * embed_dim));
    out_w_ = &this->add_parameter("out_proj.weight", uniform_init<Scalar>(embed_dim, embed_dim,
                                                                         default_uniform_bound(embed_dim), rng));
    out_b_ = &this->add_parameter("out_proj.bias", RowMatrix<Scalar>::Zero(1, embed_dim));
  }

  /// Attention of query over key/value for `batch` sequences: (batch * L) x E, (batch * S) x E twice ->
  /// (batch * L) x E. Passing the same Var three times (self-attention) uses one packed projection.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> query, Var<Scalar> key, Var<Scalar> value, Index batch,
                      const AttentionMasks& masks = {}) const {
    for (const Var<Scalar>* v : {&query, &key, &value})
      if (v->cols() != embed_)
        dyngraph::detail::throw_message<Error>(
            {"MultiHeadAttention '", this->prefix(), "': inputs must have ", embed_, " columns, got ", v->cols()});
    const Index E = embed_;
    const Var<Scalar> w = tape.param(*in_w_), b = tape.param(*in_b_);
    Var<Scalar> attn;
    if (query.id == key.id && key.id == value.id) {
      const Var<Scalar> qkv = ad::linear(query, w, b);
      attn = ad::scaled_dot_product_attention(
          qkv, qkv, qkv, {.batch = batch, .heads = heads_, .embed_dim = E, .q_col = 0, .k_col = E, .v_col = 2 * E},
          masks);
    } else {
      auto project = [&](Var<Scalar> x, Index part) {
        return ad::linear(x, ad::slice_rows(w, part * E, E), ad::slice_cols(b, part * E, E));
      };
      attn = ad::scaled_dot_product_attention(project(query, 0), project(key, 1), project(value, 2),
                                              {.batch = batch, .heads = heads_}, masks);
    }
    return ad::linear(attn, tape.param(*out_w_), tape.param(*out_b_));
  }

  Index embed_dim() const noexcept { return embed_; }
  Index num_heads() const noexcept { return heads_; }

private:
  Index embed_, heads_;
  Parameter<Scalar>* in_w_ = nullptr;
  Parameter<Scalar>* in_b_ = nullptr;
  Parameter<Scalar>* out_w_ = nullptr;
  Parameter<Scalar>* out_b_ = nullptr;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_MULTI_HEAD_ATTENTION(PREFIX, Scalar) \
  PREFIX template class MultiHeadAttention<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_MULTI_HEAD_ATTENTION)

}  // namespace dyngraph::nn
