#pragma once
/// \file
/// Softmax and log-softmax over each row (the last dimension, like torch's dim=-1), numerically stable
/// (max-shifted). A row of all -inf gives NaN as in torch. Backward accumulates (+=).

#include <algorithm>
#include <cmath>
#include <limits>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// y(i, :) = exp(x(i, :) - max) / sum: rows x cols -> rows x cols.
template <class Scalar>
Var<Scalar> softmax_rows(Var<Scalar> a) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "softmax_rows");
  const Index rows = a.rows(), cols = a.cols();
  const Index out = t.push_op(rows, cols, {a.id});
  {
    const Scalar* x = t.value(a.id).data();
    Scalar* y = t.value_mut(out).data();
    for (Index i = 0; i < rows; ++i) {
      const Scalar* xi = x + i * cols;
      Scalar* yi = y + i * cols;
      Scalar m = -std::numeric_limits<Scalar>::infinity();
      for (Index j = 0; j < cols; ++j) m = std::max(m, xi[j]);
      Scalar s = 0;
      for (Index j = 0; j < cols; ++j) {
        yi[j] = std::exp(xi[j] - m);
        s += yi[j];
      }
      const Scalar inv = Scalar(1) / s;
      for (Index j = 0; j < cols; ++j) yi[j] *= inv;
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out, rows, cols](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* y = tp.value(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (Index i = 0; i < rows; ++i) {
        const Index o = i * cols;
        Scalar dot = 0;
        for (Index j = 0; j < cols; ++j) dot += g[o + j] * y[o + j];
        for (Index j = 0; j < cols; ++j) ga[o + j] += y[o + j] * (g[o + j] - dot);
      }
    });
  return t.var(out);
}

/// y(i, :) = x(i, :) - logsumexp(x(i, :)): rows x cols -> rows x cols.
template <class Scalar>
Var<Scalar> log_softmax_rows(Var<Scalar> a) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "log_softmax_rows");
  const Index rows = a.rows(), cols = a.cols();
  const Index out = t.push_op(rows, cols, {a.id});
  {
    const Scalar* x = t.value(a.id).data();
    Scalar* y = t.value_mut(out).data();
    for (Index i = 0; i < rows; ++i) {
      const Scalar* xi = x + i * cols;
      Scalar m = -std::numeric_limits<Scalar>::infinity();
      for (Index j = 0; j < cols; ++j) m = std::max(m, xi[j]);
      Scalar s = 0;
      for (Index j = 0; j < cols; ++j) s += std::exp(xi[j] - m);
      const Scalar lse = m + std::log(s);
      for (Index j = 0; j < cols; ++j) y[i * cols + j] = xi[j] - lse;
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out, rows, cols](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* y = tp.value(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (Index i = 0; i < rows; ++i) {
        const Index o = i * cols;
        Scalar gs = 0;
        for (Index j = 0; j < cols; ++j) gs += g[o + j];
        for (Index j = 0; j < cols; ++j) ga[o + j] += g[o + j] - std::exp(y[o + j]) * gs;
      }
    });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_SOFTMAX(PREFIX, Scalar) \
  PREFIX template Var<Scalar> softmax_rows<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> log_softmax_rows<Scalar>(Var<Scalar>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SOFTMAX)

}  // namespace dyngraph::ad
