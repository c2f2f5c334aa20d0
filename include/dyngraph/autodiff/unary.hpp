#pragma once
/// \file
/// Elementwise unary functions: relu, gelu (exact erf form, torch's default), tanh, sigmoid, exp, log, sqrt,
/// square. Each returns a matrix of the input's shape; backward accumulates (+=) into the input's gradient (a
/// first contribution to an operation's node assigns it, with the same values: Tape::grad_target).

#include <cmath>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// max(x, 0). The gradient at exactly 0 is 0 (as in torch).
template <class Scalar>
Var<Scalar> relu(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "relu", [](Scalar x) { return x > Scalar(0) ? x : Scalar(0); },
      [](Scalar x, Scalar) { return x > Scalar(0) ? Scalar(1) : Scalar(0); });
}

/// x * Phi(x) = 0.5 x (1 + erf(x / sqrt 2)), torch.nn.GELU(approximate='none').
template <class Scalar>
Var<Scalar> gelu(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "gelu",
      [](Scalar x) { return Scalar(0.5) * x * (Scalar(1) + std::erf(x * Scalar(0.70710678118654752440))); },
      [](Scalar x, Scalar) {
        const Scalar cdf = Scalar(0.5) * (Scalar(1) + std::erf(x * Scalar(0.70710678118654752440)));
        const Scalar pdf = Scalar(0.39894228040143267794) * std::exp(Scalar(-0.5) * x * x);
        return cdf + x * pdf;
      });
}

/// tanh(x).
template <class Scalar>
Var<Scalar> tanh(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "tanh", [](Scalar x) { return std::tanh(x); }, [](Scalar, Scalar y) { return Scalar(1) - y * y; });
}

/// 1 / (1 + exp(-x)), computed without overflow for large |x|.
template <class Scalar>
Var<Scalar> sigmoid(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "sigmoid",
      [](Scalar x) {
        if (x >= Scalar(0)) return Scalar(1) / (Scalar(1) + std::exp(-x));
        const Scalar e = std::exp(x);
        return e / (Scalar(1) + e);
      },
      [](Scalar, Scalar y) { return y * (Scalar(1) - y); });
}

/// exp(x).
template <class Scalar>
Var<Scalar> exp(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "exp", [](Scalar x) { return std::exp(x); }, [](Scalar, Scalar y) { return y; });
}

/// Natural logarithm (x > 0 expected; log(0) = -inf as in torch).
template <class Scalar>
Var<Scalar> log(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "log", [](Scalar x) { return std::log(x); }, [](Scalar x, Scalar) { return Scalar(1) / x; });
}

/// sqrt(x) (x >= 0 expected; the gradient at 0 is +inf as in torch).
template <class Scalar>
Var<Scalar> sqrt(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "sqrt", [](Scalar x) { return std::sqrt(x); }, [](Scalar, Scalar y) { return Scalar(0.5) / y; });
}

/// x * x.
template <class Scalar>
Var<Scalar> square(Var<Scalar> a) {
  return detail::unary_elementwise(
      a, "square", [](Scalar x) { return x * x; }, [](Scalar x, Scalar) { return Scalar(2) * x; });
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_UNARY(PREFIX, Scalar) \
  PREFIX template Var<Scalar> relu<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> gelu<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> tanh<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> sigmoid<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> exp<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> log<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> sqrt<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> square<Scalar>(Var<Scalar>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_UNARY)

}  // namespace dyngraph::ad
