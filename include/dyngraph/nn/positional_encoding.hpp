#pragma once
/// \file
/// Positional encodings added to a sequence (one position per row): the fixed sinusoidal table of
/// "Attention Is All You Need" and a learned table (`weight` max_len x dim, init N(0, 1) like nn.Embedding).

#include <cmath>
#include <span>
#include <string>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/module.hpp"

namespace dyngraph::nn {

/// positions.size() x dim table: column 2i holds sin(pos / base^(2i / dim)), column 2i + 1 the cosine of the
/// same angle. Positions may be fractional (e.g. time in seconds or steps).
template <class Scalar>
RowMatrix<Scalar> sinusoidal_encoding(std::span<const double> positions, Index dim, double base = 10000.0) {
  RowMatrix<Scalar> pe(static_cast<Index>(positions.size()), dim);
  for (Index i = 0; i < pe.rows(); ++i)
    for (Index j = 0; j < dim; ++j) {
      const double angle = positions[static_cast<std::size_t>(i)] / std::pow(base, double(j - j % 2) / double(dim));
      pe(i, j) = static_cast<Scalar>(j % 2 == 0 ? std::sin(angle) : std::cos(angle));
    }
  return pe;
}

/// x + sinusoidal_encoding(positions): x is n x dim with n == positions.size(). No parameters.
template <class Scalar>
Var<Scalar> add_sinusoidal_encoding(Tape<Scalar>& tape, Var<Scalar> x, std::span<const double> positions,
                                    double base = 10000.0) {
  if (static_cast<Index>(positions.size()) != x.rows())
    throw Error("add_sinusoidal_encoding: " + std::to_string(positions.size()) + " positions for " +
                std::to_string(x.rows()) + " rows");
  return ad::add(x, tape.constant(sinusoidal_encoding<Scalar>(positions, x.cols(), base)));
}

/// Learned absolute positions: x + weight[positions].
template <class Scalar>
class LearnedPositionalEncoding : public Module<Scalar> {
public:
  LearnedPositionalEncoding(ParameterStore<Scalar>& store, std::string prefix, Index max_len, Index dim, Rng& rng)
      : Module<Scalar>(store, std::move(prefix)) {
    weight_ = &this->add_parameter("weight", normal_init<Scalar>(max_len, dim, 1.0, rng));
  }
  /// x: n x dim, positions: n integers in [0, max_len) -> n x dim.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x, std::span<const Index> positions) const {
    return ad::add(x, ad::gather_rows(tape.param(*weight_), positions));
  }

private:
  Parameter<Scalar>* weight_ = nullptr;
};

}  // namespace dyngraph::nn
