#pragma once
/// \file
/// Layer normalisation over each row (torch.nn.functional.layer_norm over the last dimension): biased
/// variance, y = (x - mean) / sqrt(var + eps) * gamma + beta. The backward recomputes the row statistics
/// instead of storing them. Backward accumulates (+=), except that a first contribution to x's
/// gradient assigns it (Tape::grad_target).

#include <cmath>
#include <optional>
#include <string>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// x: rows x cols (cols >= 1), gamma and beta: 1 x cols -> rows x cols.
template <class Scalar>
Var<Scalar> layer_norm(Var<Scalar> x, Var<Scalar> gamma, Var<Scalar> beta, Scalar eps = Scalar(1e-5)) {
  Tape<Scalar>& t = *x.tape;
  t.check_var(x, "layer_norm");
  t.check_var(gamma, "layer_norm");
  t.check_var(beta, "layer_norm");
  const Index rows = x.rows(), cols = x.cols();
  if (cols == 0) throw Error("layer_norm: rows must have at least one column");
  if (gamma.rows() != 1 || gamma.cols() != cols || beta.rows() != 1 || beta.cols() != cols)
    dyngraph::detail::throw_message<Error>({"layer_norm: gamma and beta must be 1x", cols});
  const Index out = t.push_op(rows, cols, {x.id, gamma.id, beta.id});
  // Mean and 1/std of row i of xs (cols entries).
  auto stats = [cols, eps](const Scalar* xi, Scalar& mu, Scalar& rstd) {
    Scalar s = 0;
    for (Index j = 0; j < cols; ++j) s += xi[j];
    mu = s / Scalar(cols);
    Scalar v = 0;
    for (Index j = 0; j < cols; ++j) v += (xi[j] - mu) * (xi[j] - mu);
    rstd = Scalar(1) / std::sqrt(v / Scalar(cols) + eps);
  };
  {
    const Scalar* px = t.value(x.id).data();
    const Scalar* pg = t.value(gamma.id).data();
    const Scalar* pb = t.value(beta.id).data();
    Scalar* py = t.value_mut(out).data();
    parallel::parallel_ranges(rows, 1, rows * cols >= parallel::min_parallel_elements, [&](Index i0, Index i1) {
      for (Index i = i0; i < i1; ++i) {
        Scalar mu, rstd;
        stats(px + i * cols, mu, rstd);
        for (Index j = 0; j < cols; ++j) py[i * cols + j] = (px[i * cols + j] - mu) * rstd * pg[j] + pb[j];
      }
    });
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ix = x.id, ig = gamma.id, ib = beta.id, out, rows, cols, stats](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* px = tp.value(ix).data();
      const Scalar* pg = tp.value(ig).data();
      Scalar* gg = tp.requires_grad(ig) ? tp.grad_acc(ig).data() : nullptr;
      Scalar* gb = tp.requires_grad(ib) ? tp.grad_acc(ib).data() : nullptr;
      // x's gradient takes one term per entry: assigned when it is the first contribution (Tape::grad_target).
      // Asked after gamma's and beta's, so that an x which is also gamma or beta (one row) adds to their terms.
      const auto target_x = tp.requires_grad(ix) ? std::optional(tp.grad_target(ix)) : std::nullopt;
      Scalar* gx = target_x ? target_x->grad.data() : nullptr;
      const bool assign_x = target_x && target_x->assign;
      for (Index i = 0; i < rows; ++i) {
        const Scalar* xi = px + i * cols;
        const Scalar* gi = g + i * cols;
        Scalar mu, rstd;
        stats(xi, mu, rstd);
        Scalar mean_gh = 0, mean_gh_xh = 0;
        for (Index j = 0; j < cols; ++j) {
          const Scalar xh = (xi[j] - mu) * rstd;
          const Scalar gh = gi[j] * pg[j];
          mean_gh += gh;
          mean_gh_xh += gh * xh;
          if (gg != nullptr) gg[j] += gi[j] * xh;
          if (gb != nullptr) gb[j] += gi[j];
        }
        mean_gh /= Scalar(cols);
        mean_gh_xh /= Scalar(cols);
        if (gx != nullptr)
          for (Index j = 0; j < cols; ++j) {
            const Scalar xh = (xi[j] - mu) * rstd;
            detail::add_grad_term(gx[i * cols + j], assign_x, rstd * (gi[j] * pg[j] - mean_gh - xh * mean_gh_xh));
          }
      }
    });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_LAYER_NORM(PREFIX, Scalar) \
  PREFIX template Var<Scalar> layer_norm<Scalar>(Var<Scalar>, Var<Scalar>, Var<Scalar>, Scalar);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_LAYER_NORM)

}  // namespace dyngraph::ad
