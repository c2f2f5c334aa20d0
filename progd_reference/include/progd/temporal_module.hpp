#pragma once
/// \file
/// `progd::TemporalModule` (paper Sec. 3.3.3, Eq. temp): lifts each mode-specific agent feature h_ik to T_f
/// latent tokens with a Conv1d of kernel size 1 (d -> T_f d, reshaped T_f x d), adds a sinusoidal encoding of
/// the future step t = 1..T_f, and runs one Transformer encoder layer across the T_f tokens of each agent
/// ("cross-time attention"). With the module switched off (ablations 2 and 4) every token is h_ik itself.
///
/// Shapes: h R x d (R = K n replicated agent rows) -> tokens (R * T_f) x d, row r * T_f + t - 1 = x_{r,t}.
/// Parameters: `lift.*` (Conv1d names: weight (T_f d) x d, bias), `attention.*` (torch TransformerEncoderLayer).

#include <string>
#include <vector>

#include "progd/agent_encoder.hpp"
#include "progd/explicit_instantiation.hpp"

namespace progd {

template <class Scalar = float>
class TemporalModule : public nn::Module<Scalar> {
public:
  TemporalModule(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng);

  /// Tokens (R * T_f) x d of R agent rows (see the file comment).
  ad::Var<Scalar> forward(ad::Tape<Scalar>& tape, ad::Var<Scalar> h) const;

private:
  static std::vector<double> future_positions(Index steps);

  Index hidden_, steps_;
  bool enabled_;
  nn::SinusoidalTable<Scalar> time_;
  std::optional<nn::Conv1dK1<Scalar>> lift_;
  std::optional<nn::TransformerEncoderLayer<Scalar>> attention_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
TemporalModule<Scalar>::TemporalModule(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c,
                                       nn::Rng& rng)
    : nn::Module<Scalar>(store, std::move(prefix)),
      hidden_(c.hidden),
      steps_(c.future_steps),
      enabled_(c.decoder.temporal_module),
      time_(future_positions(c.future_steps), c.hidden) {
  if (!enabled_) return;
  lift_.emplace(store, this->child_name("lift"), c.hidden, c.future_steps * c.hidden, rng);
  attention_.emplace(
      store, this->child_name("attention"),
      nn::TransformerEncoderLayerOptions{
          .d_model = c.hidden, .num_heads = c.decoder.heads, .dim_feedforward = c.decoder.feedforward, .dropout = 0.0},
      rng);
}

template <class Scalar>
ad::Var<Scalar> TemporalModule<Scalar>::forward(ad::Tape<Scalar>& tape, ad::Var<Scalar> h) const {
  const Index r = h.rows();
  if (!enabled_) {
    std::vector<Index> repeat(static_cast<std::size_t>(r * steps_));
    for (Index i = 0; i < r * steps_; ++i) repeat[static_cast<std::size_t>(i)] = i / steps_;
    return ad::gather_rows(h, repeat);
  }
  const ad::Var<Scalar> tokens = ad::reshape(lift_->forward(tape, h), r * steps_, hidden_);
  return attention_->forward(tape, time_.add_to(tape, tokens, r), r);
}

template <class Scalar>
std::vector<double> TemporalModule<Scalar>::future_positions(Index steps) {
  std::vector<double> p(static_cast<std::size_t>(steps));
  for (Index t = 0; t < steps; ++t) p[static_cast<std::size_t>(t)] = static_cast<double>(t + 1);
  return p;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_TEMPORAL_MODULE(PREFIX, Scalar) \
  PREFIX template class TemporalModule<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_TEMPORAL_MODULE)

}  // namespace progd
