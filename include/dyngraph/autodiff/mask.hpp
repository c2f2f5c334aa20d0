#pragma once
/// \file
/// masked_fill: replaces the entries where a boolean mask is true by a constant (torch.Tensor.masked_fill).
/// The mask broadcasts like elementwise operands (rows x cols, 1 x cols, rows x 1 or 1 x 1). Filled entries
/// pass no gradient; the others pass it unchanged (+=).

#include <string>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// Row-major boolean mask; true marks the entries to fill.
using Mask = Eigen::Array<bool, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// y = mask ? value : a, same shape as a (the mask must broadcast to it). value may be -inf (attention masks).
template <class Scalar>
Var<Scalar> masked_fill(Var<Scalar> a, const Mask& mask, Scalar value) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "masked_fill");
  const Index rows = a.rows(), cols = a.cols();
  if ((mask.rows() != rows && mask.rows() != 1) || (mask.cols() != cols && mask.cols() != 1))
    dyngraph::detail::throw_message<Error>(
        {"masked_fill: a ", mask.rows(), "x", mask.cols(), " mask does not broadcast to ", rows, "x", cols});
  const detail::BroadcastView vm = detail::broadcast_view(mask.rows(), mask.cols(), rows, cols);
  const Index out = t.push_op(rows, cols, {a.id});
  {
    const Scalar* x = t.value(a.id).data();
    Scalar* y = t.value_mut(out).data();
    const bool* m = mask.data();
    for (Index i = 0; i < rows; ++i)
      for (Index j = 0; j < cols; ++j)
        y[i * cols + j] = m[i * vm.row_stride + j * vm.col_stride] ? value : x[i * cols + j];
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out, mask, vm, rows, cols](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      const bool* m = mask.data();
      for (Index i = 0; i < rows; ++i)
        for (Index j = 0; j < cols; ++j)
          if (!m[i * vm.row_stride + j * vm.col_stride]) ga[i * cols + j] += g[i * cols + j];
    });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_MASK(PREFIX, Scalar) \
  PREFIX template Var<Scalar> masked_fill<Scalar>(Var<Scalar>, const Mask&, Scalar);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_MASK)

}  // namespace dyngraph::ad
