#pragma once
/// \file
/// Gradient clipping by global norm (torch.nn.utils.clip_grad_norm_ with norm_type 2): the L2 norm of all
/// gradients of a store taken together; if it exceeds max_norm, every gradient is scaled by
/// max_norm / (norm + 1e-6). Parameters without a gradient are ignored.

#include <cmath>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::optim {

/// The global L2 norm of the gradients of `store` (accumulated in double, in registration order).
template <class Scalar>
double global_grad_norm(const ad::ParameterStore<Scalar>& store) {
  double sum_squared = 0;
  for (const ad::Parameter<Scalar>& p : store) {
    const Scalar* g = p.grad.data();
    for (Index i = 0; i < p.grad.size(); ++i) sum_squared += static_cast<double>(g[i]) * g[i];
  }
  return std::sqrt(sum_squared);
}

/// Scales the gradients of `store` in place so that their global norm is at most `max_norm` (> 0).
/// Returns the norm before clipping. Gradients are untouched when the norm is already <= max_norm.
template <class Scalar>
double clip_grad_norm(ad::ParameterStore<Scalar>& store, double max_norm) {
  if (!(max_norm > 0)) throw Error("clip_grad_norm: max_norm must be > 0");
  const double norm = global_grad_norm(store);
  const double coef = max_norm / (norm + 1e-6);
  if (coef < 1.0)
    for (ad::Parameter<Scalar>& p : store) p.grad *= static_cast<Scalar>(coef);
  return norm;
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_OPTIM_CLIP(PREFIX, Scalar) \
  PREFIX template double global_grad_norm<Scalar>(const ad::ParameterStore<Scalar>&); \
  PREFIX template double clip_grad_norm<Scalar>(ad::ParameterStore<Scalar>&, double);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_CLIP)

}  // namespace dyngraph::optim
