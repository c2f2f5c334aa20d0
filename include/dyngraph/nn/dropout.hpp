#pragma once
/// \file
/// `Dropout` (torch.nn.Dropout): in training mode zeroes each entry with probability p and scales the kept
/// ones by 1 / (1 - p); in eval mode (and with p = 0) it is the identity. Seeded: the mask sequence is a
/// function of the seed and the number of calls. Not thread-safe in training mode (it advances its RNG).

#include <cstdint>
#include <random>
#include <string>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/nn/module.hpp"

namespace dyngraph::nn {

template <class Scalar>
class Dropout {
public:
  explicit Dropout(double p = 0.5, std::uint64_t seed = 0) : p_(p), rng_(seed) {
    if (!(p >= 0.0 && p <= 1.0)) throw Error("Dropout: p must be in [0, 1], got " + std::to_string(p));
  }
  /// x -> same shape.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x) {
    if (!training_ || p_ == 0.0) return x;
    std::bernoulli_distribution keep(1.0 - p_);
    const Scalar kept = p_ < 1.0 ? static_cast<Scalar>(1.0 / (1.0 - p_)) : Scalar(0);
    RowMatrix<Scalar> mask(x.rows(), x.cols());
    for (Index k = 0; k < mask.size(); ++k) mask.data()[k] = keep(rng_) ? kept : Scalar(0);
    return ad::mul(x, tape.constant(std::move(mask)));
  }
  void train(bool on = true) noexcept { training_ = on; }
  void eval() noexcept { training_ = false; }
  bool training() const noexcept { return training_; }
  double p() const noexcept { return p_; }

private:
  double p_;
  std::mt19937_64 rng_;
  bool training_ = true;
};

}  // namespace dyngraph::nn
