#pragma once
/// \file
/// `Dropout` (torch.nn.Dropout) with the randomness passed per call, so the layer itself is immutable and
/// one const layer may run on several threads, each with its own generator. With a generator (training) it
/// zeroes each entry with probability p and scales the kept ones by 1 / (1 - p); without one (nullptr, eval
/// mode) and with p = 0 it is the identity and draws nothing. The mask is drawn entry by entry in row-major
/// order from `rng`, so it is a function of the generator's state (the same seed gives the same masks).
/// Dropout is applied whenever a generator is given, also inside a NoGradGuard.

#include <random>
#include <string>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

template <class Scalar>
class Dropout {
public:
  /// Throws dyngraph::Error unless p is in [0, 1].
  explicit Dropout(double p = 0.5) : p_(p) {
    if (!(p >= 0.0 && p <= 1.0)) throw Error("Dropout: p must be in [0, 1], got " + std::to_string(p));
  }
  /// x -> same shape. rng == nullptr (eval) or p == 0 returns x itself; otherwise x times a constant mask whose
  /// rows() * cols() entries are drawn from *rng (which advances). The gradient is the mask.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x, Rng* rng) const {
    if (rng == nullptr || p_ == 0.0) return x;
    std::bernoulli_distribution keep(1.0 - p_);
    const Scalar kept = p_ < 1.0 ? static_cast<Scalar>(1.0 / (1.0 - p_)) : Scalar(0);
    RowMatrix<Scalar> mask(x.rows(), x.cols());
    for (Index k = 0; k < mask.size(); ++k) mask.data()[k] = keep(*rng) ? kept : Scalar(0);
    return ad::mul(x, tape.constant(std::move(mask)));
  }
  double p() const noexcept { return p_; }

private:
  double p_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_DROPOUT(PREFIX, Scalar) \
  PREFIX template class Dropout<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_DROPOUT)

}  // namespace dyngraph::nn
