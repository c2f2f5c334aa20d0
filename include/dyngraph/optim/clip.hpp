#pragma once
/// \file
/// Gradient clipping by global norm (torch.nn.utils.clip_grad_norm_ with norm_type 2): the L2 norm of all
/// gradients of a store taken together; if it exceeds max_norm, every gradient is scaled by
/// max_norm / (norm + 1e-6). Parameters without a gradient are ignored.
///
/// Thread safety: both functions split their work over the intra-op threads (parallel/intra_op.hpp; on the
/// calling thread alone inside a parallel::SingleThreadedScope) and need exclusive access to the store's
/// gradients, as any write to a store does.

#include <cmath>
#include <cstddef>
#include <vector>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::optim {

namespace detail {

/// Lanes of the gradient norm's sum of squares: element i of a chunk goes to lane i mod 16.
inline constexpr Index norm_lanes = 16;

/// The sum of squares of g[0, n) in double: element i into lane i mod norm_lanes (independent chains the
/// compiler vectorises), then the lanes added pairwise (lane 2j + lane 2j+1, then pairs of those, ...).
template <class Scalar>
double sum_of_squares_in_lanes(const Scalar* g, Index n) {
  double lane[norm_lanes] = {};
  Index i = 0;
  for (; i + norm_lanes <= n; i += norm_lanes)
    for (Index l = 0; l < norm_lanes; ++l) lane[l] += static_cast<double>(g[i + l]) * static_cast<double>(g[i + l]);
  for (Index l = 0; i < n; ++i, ++l) lane[l] += static_cast<double>(g[i]) * static_cast<double>(g[i]);
  for (Index width = norm_lanes / 2; width >= 1; width /= 2)
    for (Index l = 0; l < width; ++l) lane[l] = lane[2 * l] + lane[2 * l + 1];
  return lane[0];
}

}  // namespace detail

/// The global L2 norm of the gradients of `store`: the square root of a sum of squares accumulated in double.
/// Summation order (fixed by the parameters' shapes alone, so the result is the same bit for bit at any
/// intra-op thread count): each gradient chunk (ad::gradient_chunk elements of one parameter, see
/// ParameterStore::for_each_gradient_chunk) is summed by detail::sum_of_squares_in_lanes (16 lanes, added
/// pairwise), and the chunk sums are added one after the other in chunk order (registration order, then element
/// order). Chunks are summed concurrently on the intra-op threads. A float gradient's squares are exact in
/// double, so the relative error is at most about (gradient_chunk / 16 + 4 + chunks) * 2^-53.
template <class Scalar>
double global_grad_norm(const ad::ParameterStore<Scalar>& store) {
  std::vector<double> chunk_sums(static_cast<std::size_t>(store.gradient_chunks()));
  store.for_each_gradient_chunk([&](const ad::Parameter<Scalar>& p, Index chunk, Index begin, Index end) {
    chunk_sums[static_cast<std::size_t>(chunk)] = detail::sum_of_squares_in_lanes(p.grad.data() + begin, end - begin);
  });
  double sum_squared = 0;
  for (const double s : chunk_sums) sum_squared += s;
  return std::sqrt(sum_squared);
}

/// The factor clip_grad_norm multiplies every gradient by, for gradients of global norm `norm`:
/// static_cast<Scalar>(max_norm / (norm + 1e-6)) when that quotient is below 1, else 1 (gradients untouched).
/// Throws dyngraph::Error unless max_norm > 0. For a clipped optimizer step without the rescale pass:
/// optimizer.step(store, clip_scale<Scalar>(global_grad_norm(store), max_norm)) (optimizer.hpp).
template <class Scalar>
Scalar clip_scale(double norm, double max_norm) {
  if (!(max_norm > 0)) throw Error("clip_grad_norm: max_norm must be > 0");
  const double coef = max_norm / (norm + 1e-6);
  return coef < 1.0 ? static_cast<Scalar>(coef) : Scalar(1);
}

/// Scales the gradients of `store` in place so that their global norm is at most `max_norm` (> 0).
/// Returns the norm before clipping. Gradients are untouched when the norm is already <= max_norm; otherwise
/// every element is multiplied by clip_scale, split over the intra-op threads in gradient chunks
/// (element-wise, so the same at any thread count).
template <class Scalar>
double clip_grad_norm(ad::ParameterStore<Scalar>& store, double max_norm) {
  const double norm = global_grad_norm(store);
  const Scalar scale = clip_scale<Scalar>(norm, max_norm);
  if (scale != Scalar(1)) {
    store.for_each_gradient_chunk([scale](ad::Parameter<Scalar>& p, Index, Index begin, Index end) {
      Scalar* g = p.grad.data();
      for (Index i = begin; i < end; ++i) g[i] *= scale;
    });
  }
  return norm;
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_OPTIM_CLIP(PREFIX, Scalar) \
  PREFIX template double global_grad_norm<Scalar>(const ad::ParameterStore<Scalar>&); \
  PREFIX template Scalar clip_scale<Scalar>(double, double); \
  PREFIX template double clip_grad_norm<Scalar>(ad::ParameterStore<Scalar>&, double);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_CLIP)

}  // namespace dyngraph::optim
