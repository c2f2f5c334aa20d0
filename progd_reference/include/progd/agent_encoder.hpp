#pragma once
/// \file
/// `progd::AgentEncoder` (paper Sec. 3.2, "agent Transformer"): every agent's observed steps are embedded by an
/// MLP, a sinusoidal encoding of the step is added, and L_a Transformer encoder layers attend across the steps
/// of each agent with a key padding mask (missing steps are never attended to). The output at t = 0 (the last
/// observed step) is the agent's motion feature a_i.
///
/// Shapes: history (N * T_o) x kAgentStepFeatureCount (row i * T_o + s: agent i at observed step s), padding
/// N x T_o (true = missing) -> N x d. Parameters: `embed.*`, `layers.<l>.*` (torch TransformerEncoderLayer names).
/// Thread safety: forward is const and reads the parameters only.

#include <string>
#include <vector>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/forecast/scene_inputs.hpp"
#include "dyngraph/nn.hpp"
#include "progd/config.hpp"
#include "progd/explicit_instantiation.hpp"

namespace progd {

namespace ad = dyngraph::ad;
namespace nn = dyngraph::nn;

template <class Scalar = float>
class AgentEncoder : public nn::Module<Scalar> {
public:
  AgentEncoder(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng);

  /// a_i for every agent: N x d (see the file comment). `dropout` null: no dropout (inference).
  ad::Var<Scalar> forward(ad::Tape<Scalar>& tape, const dyngraph::RowMatrix<Scalar>& history,
                          const ad::Mask& padding, nn::Rng* dropout = nullptr) const;

private:
  // Step s of T_o is time s - (T_o - 1): the present is 0, the past negative.
  static std::vector<double> step_positions(Index steps);

  Index steps_;
  nn::MLP<Scalar> embed_;
  nn::SinusoidalTable<Scalar> time_;
  std::vector<nn::TransformerEncoderLayer<Scalar>> layers_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
AgentEncoder<Scalar>::AgentEncoder(ad::ParameterStore<Scalar>& store, std::string prefix, const Config& c, nn::Rng& rng)
    : nn::Module<Scalar>(store, std::move(prefix)),
      steps_(c.observed_steps),
      embed_(store, this->child_name("embed"),
             nn::MLPOptions{dyngraph::forecast::kAgentStepFeatureCount, c.hidden, c.hidden, 2}, rng),
      time_(step_positions(c.observed_steps), c.hidden) {
  for (Index l = 0; l < c.agent_encoder.layers; ++l)
    layers_.emplace_back(store, this->child_name("layers." + std::to_string(l)),
                         nn::TransformerEncoderLayerOptions{.d_model = c.hidden,
                                                            .num_heads = c.agent_encoder.heads,
                                                            .dim_feedforward = c.agent_encoder.feedforward,
                                                            .dropout = c.agent_encoder.dropout},
                         rng);
}

template <class Scalar>
ad::Var<Scalar> AgentEncoder<Scalar>::forward(ad::Tape<Scalar>& tape, const dyngraph::RowMatrix<Scalar>& history,
                                              const ad::Mask& padding, nn::Rng* dropout) const {
  const Index n = padding.rows();
  if (history.rows() != n * steps_ || padding.cols() != steps_)
    throw dyngraph::Error("AgentEncoder: history has " + std::to_string(history.rows()) + " rows and the mask " +
                          std::to_string(padding.cols()) + " steps for " + std::to_string(n) + " agents of " +
                          std::to_string(steps_) + " steps");
  ad::Var<Scalar> x = time_.add_to(tape, embed_.forward(tape, tape.constant_ref(history)), n);
  const ad::AttentionMasks masks{.key_padding = &padding};
  for (const auto& layer : layers_) x = layer.forward(tape, x, n, masks, dropout);
  std::vector<Index> present(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) present[static_cast<std::size_t>(i)] = i * steps_ + steps_ - 1;
  return ad::gather_rows(x, present);
}

template <class Scalar>
std::vector<double> AgentEncoder<Scalar>::step_positions(Index steps) {
  std::vector<double> p(static_cast<std::size_t>(steps));
  for (Index s = 0; s < steps; ++s) p[static_cast<std::size_t>(s)] = static_cast<double>(s - (steps - 1));
  return p;
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_AGENT_ENCODER(PREFIX, Scalar) \
  PREFIX template class AgentEncoder<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_AGENT_ENCODER)

}  // namespace progd
