#pragma once
/// \file
/// ProgD's prediction heads (paper Sec. 3.3.3, "Prediction headers"; all MLPs) and the mode head:
///  - marginal head: 2-layer MLP per temporal token -> the position offset of that step from c_i0 plus a given
///    reference motion (the K marginal predictions of agent i, one per mode row);
///  - coarse head (per snapshot p): 2-layer MLP z_ip -> midpoint and last position of the interval, as offsets
///    from c_i,p-1 (4 columns: mid x, y, last x, y);
///  - snapshot-update MLP (per p): the coarse offsets -> d, added to z_ip to give G'_p's agent features;
///  - joint head (per p): 3-layer MLP z'_ip -> the tau positions of the interval as offsets from c_i,p-1;
///  - mode head: max-pool of the final refined features over the agents of each (scenario, mode) block ->
///    2-layer MLP -> one logit per mode (not in the paper: needed for Brier scores and mode ranking).
/// Also `add_origin`: offsets R x 2m plus an origin R x 2 repeated m times (differentiable in both).

#include <string>
#include <vector>

#include "dyngraph/mp/pooling.hpp"
#include "dyngraph/nn.hpp"
#include "progd/explicit_instantiation.hpp"

namespace progd {

namespace ad = dyngraph::ad;
namespace nn = dyngraph::nn;
using dyngraph::Index;

/// A `depth`-layer ReLU MLP in -> hidden -> ... -> out.
inline nn::MLPOptions head_options(Index in, Index hidden, Index out, Index depth) {
  return nn::MLPOptions{.in = in, .hidden = hidden, .out = out, .depth = depth};
}

/// offsets (R x 2m, pairs x, y) + origin (R x 2) added to every pair -> R x 2m absolute positions.
template <class Scalar>
ad::Var<Scalar> add_origin(ad::Tape<Scalar>& tape, ad::Var<Scalar> origin, ad::Var<Scalar> offsets) {
  const Index m = offsets.cols() / 2;
  dyngraph::RowMatrix<Scalar> tile = dyngraph::RowMatrix<Scalar>::Zero(2, 2 * m);
  for (Index k = 0; k < m; ++k) {
    tile(0, 2 * k) = Scalar(1);
    tile(1, 2 * k + 1) = Scalar(1);
  }
  return ad::add(offsets, ad::matmul(origin, tape.constant(std::move(tile))));
}

/// Marginal head: tokens (R * T_f) x d -> R x 2 T_f absolute positions: present position c_i0 (`present`,
/// R x 2) + `reference` (R x 2 T_f, the motion the outputs are offsets from; zeros: the paper) + MLP output.
template <class Scalar = float>
class MarginalHead : public nn::Module<Scalar> {
public:
  MarginalHead(ad::ParameterStore<Scalar>& store, std::string prefix, Index hidden, Index future_steps, nn::Rng& rng)
      : nn::Module<Scalar>(store, std::move(prefix)), steps_(future_steps),
        mlp_(store, this->child_name("mlp"), head_options(hidden, hidden, 2, 2), rng) {}

  ad::Var<Scalar> forward(ad::Tape<Scalar>& tape, ad::Var<Scalar> tokens, ad::Var<Scalar> present,
                          ad::Var<Scalar> reference) const;

private:
  Index steps_;
  nn::MLP<Scalar> mlp_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
ad::Var<Scalar> MarginalHead<Scalar>::forward(ad::Tape<Scalar>& tape, ad::Var<Scalar> tokens, ad::Var<Scalar> present,
                                              ad::Var<Scalar> reference) const {
  const ad::Var<Scalar> offsets = ad::reshape(mlp_.forward(tape, tokens), tokens.rows() / steps_, 2 * steps_);
  return add_origin(tape, present, ad::add(offsets, reference));
}

/// Mode head: refined features R x d, block of each row (R entries in [0, B K), b-major) -> B x K logits.
template <class Scalar = float>
class ModeHead : public nn::Module<Scalar> {
public:
  ModeHead(ad::ParameterStore<Scalar>& store, std::string prefix, Index hidden, Index modes, nn::Rng& rng)
      : nn::Module<Scalar>(store, std::move(prefix)), modes_(modes),
        mlp_(store, this->child_name("mlp"), head_options(hidden, hidden, 1, 2), rng) {}

  ad::Var<Scalar> forward(ad::Tape<Scalar>& tape, ad::Var<Scalar> refined, std::span<const Index> block_of_row,
                          Index num_scenarios) const;

private:
  Index modes_;
  nn::MLP<Scalar> mlp_;
};

// The bodies are outside the class, so they are not inline: with dyngraph::progd_compiled (extern
// instantiation, below) a translation unit that uses the block does not compile them again.
template <class Scalar>
ad::Var<Scalar> ModeHead<Scalar>::forward(ad::Tape<Scalar>& tape, ad::Var<Scalar> refined,
                                          std::span<const Index> block_of_row, Index num_scenarios) const {
  const ad::Var<Scalar> pooled =
      dyngraph::mp::pool_rows(refined, block_of_row, num_scenarios * modes_, dyngraph::mp::Pool::Max);
  return ad::reshape(mlp_.forward(tape, pooled), num_scenarios, modes_);
}

// The float instantiations of this header: extern with PROGD_COMPILED, defined once in the
// dyngraph::progd_compiled library (see progd/explicit_instantiation.hpp).
#define PROGD_INSTANTIATIONS_HEADS(PREFIX, Scalar) \
  PREFIX template ad::Var<Scalar> add_origin<Scalar>(ad::Tape<Scalar>&, ad::Var<Scalar>, ad::Var<Scalar>); \
  PREFIX template class MarginalHead<Scalar>; \
  PREFIX template class ModeHead<Scalar>;
PROGD_EXTERN_FLOAT(PROGD_INSTANTIATIONS_HEADS)

}  // namespace progd
