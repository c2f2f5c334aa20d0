#pragma once
/// \file
/// Losses and selection: smooth L1 (Huber with beta, torch semantics), cross-entropy of logits against class
/// indices, and winner-take-all selection over modes. All return unreduced values (apply mean/sum yourself),
/// so empty batches stay well defined. Backward accumulates (+=).

#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// Elementwise torch.nn.functional.smooth_l1_loss(a, b, reduction='none', beta): with d = a - b,
/// 0.5 d^2 / beta if |d| < beta, else |d| - 0.5 beta; beta == 0 gives |d|. Broadcasts like sub.
/// Units: those of a (metres for positions).
template <class Scalar>
Var<Scalar> smooth_l1(Var<Scalar> a, Var<Scalar> b, Scalar beta = Scalar(1)) {
  if (!(beta >= Scalar(0))) throw Error("smooth_l1: beta must be >= 0");
  auto slope = [beta](Scalar x, Scalar y, Scalar) {
    const Scalar d = x - y;
    if (std::abs(d) < beta) return d / beta;
    return d > Scalar(0) ? Scalar(1) : d < Scalar(0) ? Scalar(-1) : Scalar(0);
  };
  return detail::binary_elementwise(
      a, b, "smooth_l1",
      [beta](Scalar x, Scalar y) {
        const Scalar d = std::abs(x - y);
        return d < beta ? Scalar(0.5) * d * d / beta : d - Scalar(0.5) * beta;
      },
      slope, [slope](Scalar x, Scalar y, Scalar z) { return -slope(x, y, z); });
}

/// Per-row cross-entropy -log softmax(logits)(i, target[i]): logits N x C, target N indices in [0, C) ->
/// N x 1 (torch.nn.functional.cross_entropy with reduction='none').
template <class Scalar>
Var<Scalar> cross_entropy(Var<Scalar> logits, std::span<const Index> target) {
  Tape<Scalar>& t = *logits.tape;
  t.check_var(logits, "cross_entropy");
  const Index n = logits.rows(), c = logits.cols();
  if (static_cast<Index>(target.size()) != n)
    dyngraph::detail::throw_message<Error>({"cross_entropy: ", target.size(), " targets for ", n, " rows of logits"});
  detail::check_indices(target, c, "cross_entropy", "target");
  const Index out = t.push_op(n, 1, {logits.id});
  {
    const Scalar* x = t.value(logits.id).data();
    Scalar* y = t.value_mut(out).data();
    for (Index i = 0; i < n; ++i) {
      const Scalar* xi = x + i * c;
      Scalar m = xi[0];
      for (Index j = 1; j < c; ++j) m = std::max(m, xi[j]);
      Scalar s = 0;
      for (Index j = 0; j < c; ++j) s += std::exp(xi[j] - m);
      y[i] = m + std::log(s) - xi[target[static_cast<std::size_t>(i)]];
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = logits.id, out, tgt = std::vector<Index>(target.begin(), target.end()), n,
                         c](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* x = tp.value(ia).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (Index i = 0; i < n; ++i) {
        const Scalar* xi = x + i * c;
        Scalar m = xi[0];
        for (Index j = 1; j < c; ++j) m = std::max(m, xi[j]);
        Scalar s = 0;
        for (Index j = 0; j < c; ++j) s += std::exp(xi[j] - m);
        for (Index j = 0; j < c; ++j) ga[i * c + j] += g[i] * std::exp(xi[j] - m) / s;
        ga[i * c + tgt[static_cast<std::size_t>(i)]] -= g[i];
      }
    });
  return t.var(out);
}

/// Index of the smallest entry of each row (the first one on ties): N x K -> N indices. K must be >= 1.
template <class Scalar>
std::vector<Index> argmin_rows(const RowMatrix<Scalar>& m) {
  if (m.cols() == 0 && m.rows() > 0) throw Error("argmin_rows: rows have no entries");
  std::vector<Index> arg(static_cast<std::size_t>(m.rows()), 0);
  for (Index i = 0; i < m.rows(); ++i)
    for (Index j = 1; j < m.cols(); ++j)
      if (m(i, j) < m(i, arg[static_cast<std::size_t>(i)])) arg[static_cast<std::size_t>(i)] = j;
  return arg;
}

/// Winner-take-all over modes: costs N x K (one cost per mode) -> N x 1 holding the smallest cost of each row.
/// Only the chosen mode (argmin_rows, first on ties) receives the gradient; the other modes get none.
/// Use argmin_rows(costs.value()) to pick the matching predictions.
template <class Scalar>
Var<Scalar> winner_take_all(Var<Scalar> costs) {
  Tape<Scalar>& t = *costs.tape;
  t.check_var(costs, "winner_take_all");
  std::vector<Index> arg = argmin_rows(costs.value());
  const Index n = costs.rows(), k = costs.cols();
  const Index out = t.push_op(n, 1, {costs.id});
  {
    const auto& x = t.value(costs.id);
    auto& y = t.value_mut(out);
    for (Index i = 0; i < n; ++i) y(i, 0) = x(i, arg[static_cast<std::size_t>(i)]);
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = costs.id, out, arg = std::move(arg), k](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (std::size_t i = 0; i < arg.size(); ++i) ga[static_cast<Index>(i) * k + arg[i]] += g[i];
    });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_LOSS(PREFIX, Scalar) \
  PREFIX template Var<Scalar> smooth_l1<Scalar>(Var<Scalar>, Var<Scalar>, Scalar); \
  PREFIX template Var<Scalar> cross_entropy<Scalar>(Var<Scalar>, std::span<const Index>); \
  PREFIX template std::vector<Index> argmin_rows<Scalar>(const RowMatrix<Scalar>&); \
  PREFIX template Var<Scalar> winner_take_all<Scalar>(Var<Scalar>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_LOSS)

}  // namespace dyngraph::ad
