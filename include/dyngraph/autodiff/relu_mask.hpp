#pragma once
/// \file
/// The ReLU of the fused tape nodes (linear_relu, relu_gather_add_rows, ...), forward and backward, in one
/// place: detail::relu_value is max(x, 0) of one value; detail::relu_masked_grad zeroes a node's gradient where
/// its (already rectified) output is not positive, in place, and returns it. For operation authors only.

#include "dyngraph/autodiff/tape.hpp"

namespace dyngraph::ad::detail {

/// max(x, 0): 0 for -0 and NaN, as relu.
template <class Scalar>
Scalar relu_value(Scalar x) {
  return x > Scalar(0) ? x : Scalar(0);
}

/// The gradient of node `out`, whose value is a ReLU's output, masked to the entries where that output is
/// positive (the gradient at exactly 0 is 0, as relu's). The mask is applied to the node's own gradient in
/// place: the reverse sweep consumes an operation node's gradient after its backward closure, so no one reads
/// the unmasked values again. Call it from out's backward closure only.
template <class Scalar>
const RowMatrix<Scalar>& relu_masked_grad(Tape<Scalar>& tp, Index out) {
  RowMatrix<Scalar>& g = tp.grad_acc(out);
  const Scalar* y = tp.value(out).data();
  Scalar* gv = g.data();
  for (Index k = 0; k < g.size(); ++k)
    if (!(y[k] > Scalar(0))) gv[k] = Scalar(0);
  return g;
}

}  // namespace dyngraph::ad::detail
