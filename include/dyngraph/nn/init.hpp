#pragma once
/// \file
/// Seeded parameter initialisation with PyTorch's default distributions (not PyTorch's random stream:
/// values differ, distributions match). Draws are made in double and rounded to Scalar, so a float and a
/// double model built from the same seed agree up to rounding.

#include <cmath>
#include <random>

#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::nn {

/// The random engine every layer constructor takes (seed it for reproducible models), and the generator
/// dropout draws from in training mode.
using Rng = std::mt19937_64;

/// rows x cols with entries uniform in [-bound, bound].
template <class Scalar>
RowMatrix<Scalar> uniform_init(Index rows, Index cols, double bound, Rng& rng) {
  std::uniform_real_distribution<double> u(-bound, bound);
  RowMatrix<Scalar> m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<Scalar>(u(rng));
  return m;
}

/// rows x cols with entries normal(0, stddev) (torch.nn.init.normal_).
template <class Scalar>
RowMatrix<Scalar> normal_init(Index rows, Index cols, double stddev, Rng& rng) {
  std::normal_distribution<double> n(0.0, stddev);
  RowMatrix<Scalar> m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = static_cast<Scalar>(n(rng));
  return m;
}

/// Bound of torch's default Linear/Conv weight and bias init, kaiming_uniform_(a = sqrt 5): 1 / sqrt(fan_in)
/// (0 when fan_in is 0).
inline double default_uniform_bound(Index fan_in) { return fan_in > 0 ? 1.0 / std::sqrt(double(fan_in)) : 0.0; }

/// Bound of torch.nn.init.xavier_uniform_: sqrt(6 / (fan_in + fan_out)) (0 when both are 0).
inline double xavier_uniform_bound(Index fan_in, Index fan_out) {
  return fan_in + fan_out > 0 ? std::sqrt(6.0 / double(fan_in + fan_out)) : 0.0;
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_INIT(PREFIX, Scalar) \
  PREFIX template RowMatrix<Scalar> uniform_init<Scalar>(Index, Index, double, Rng&); \
  PREFIX template RowMatrix<Scalar> normal_init<Scalar>(Index, Index, double, Rng&);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_INIT)

}  // namespace dyngraph::nn
