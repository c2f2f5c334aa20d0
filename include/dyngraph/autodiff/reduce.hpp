#pragma once
/// \file
/// Sums and means: per row (-> rows x 1), per column (-> 1 x cols) and in total (-> 1 x 1), and the weighted
/// (masked) mean of all entries. Means of an empty extent (or of zero total weight) are 0 (not NaN), so empty
/// graphs and fully masked batches give finite losses; their gradient is 0. Backward accumulates (+=).

#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {
namespace detail {

enum class ReduceAxis { Rows, Cols, All };

// The axis is a template argument, so that a file that only takes means of all entries (a loss) instantiates
// that branch alone, not the row- and column-wise Eigen expressions of the others.
template <ReduceAxis axis, class Scalar>
Var<Scalar> reduce_sum(Var<Scalar> a, bool mean, const char* op) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, op);
  const Index r = a.rows(), c = a.cols();
  const Index out_rows = axis == ReduceAxis::Rows ? r : 1;
  const Index out_cols = axis == ReduceAxis::Cols ? c : 1;
  const Index count = axis == ReduceAxis::Rows ? c : axis == ReduceAxis::Cols ? r : r * c;
  const Scalar factor = !mean ? Scalar(1) : count == 0 ? Scalar(0) : Scalar(1) / Scalar(count);
  const Index out = t.push_op(out_rows, out_cols, {a.id});
  {
    const auto& x = t.value(a.id);
    auto& y = t.value_mut(out);
    if constexpr (axis == ReduceAxis::Rows)
      y.col(0) = x.rowwise().sum() * factor;
    else if constexpr (axis == ReduceAxis::Cols)
      y.row(0) = x.colwise().sum() * factor;
    else
      y(0, 0) = x.sum() * factor;
  }
  if (t.requires_grad(out)) {
    t.set_backward(out, [ia = a.id, out, factor](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      auto& ga = tp.grad_acc(ia);
      if constexpr (axis == ReduceAxis::Rows)
        ga.colwise() += g.col(0) * factor;
      else if constexpr (axis == ReduceAxis::Cols)
        ga.rowwise() += g.row(0) * factor;
      else
        ga.array() += g(0, 0) * factor;
    });
  }
  return t.var(out);
}

}  // namespace detail

/// Sum of each row: rows x cols -> rows x 1.
template <class Scalar>
Var<Scalar> row_sums(Var<Scalar> a) {
  return detail::reduce_sum<detail::ReduceAxis::Rows>(a, false, "row_sums");
}
/// Sum of each column: rows x cols -> 1 x cols.
template <class Scalar>
Var<Scalar> col_sums(Var<Scalar> a) {
  return detail::reduce_sum<detail::ReduceAxis::Cols>(a, false, "col_sums");
}
/// Sum of all entries -> 1 x 1.
template <class Scalar>
Var<Scalar> sum(Var<Scalar> a) {
  return detail::reduce_sum<detail::ReduceAxis::All>(a, false, "sum");
}
/// Mean of each row -> rows x 1 (0 when cols == 0).
template <class Scalar>
Var<Scalar> row_means(Var<Scalar> a) {
  return detail::reduce_sum<detail::ReduceAxis::Rows>(a, true, "row_means");
}
/// Mean of each column -> 1 x cols (0 when rows == 0).
template <class Scalar>
Var<Scalar> col_means(Var<Scalar> a) {
  return detail::reduce_sum<detail::ReduceAxis::Cols>(a, true, "col_means");
}
/// Mean of all entries -> 1 x 1 (0 when empty).
template <class Scalar>
Var<Scalar> mean(Var<Scalar> a) {
  return detail::reduce_sum<detail::ReduceAxis::All>(a, true, "mean");
}

/// Weighted mean of all entries -> 1 x 1: sum(a .* weights) / sum(weights), or 0 when sum(weights) == 0.
/// weights: a constant of a's shape with finite entries >= 0 (typically a 0/1 validity mask); the backward
/// closure keeps it (moved in; Eigen expressions convert). Entries of weight 0 are skipped, so padding may hold anything (even NaN).
/// Sums accumulate in double. Gradient: d/da += weights / sum(weights) (0 when the sum is 0). Throws
/// dyngraph::Error on a shape mismatch or a negative or non-finite weight.
template <class Scalar>
Var<Scalar> masked_mean(Var<Scalar> a, std::type_identity_t<RowMatrix<Scalar>> weights) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "masked_mean");
  if (weights.rows() != a.rows() || weights.cols() != a.cols())
    dyngraph::detail::throw_message<Error>({"masked_mean: weights are ", weights.rows(), "x", weights.cols(),
                                            " but the values are ", a.rows(), "x", a.cols()});
  double total = 0.0, weighted_sum = 0.0;
  const Scalar* x = t.value(a.id).data();
  for (Index k = 0; k < weights.size(); ++k) {
    const Scalar w = weights.data()[k];
    if (!(w >= Scalar(0)) || !std::isfinite(w))
      dyngraph::detail::throw_message<Error>(
          {"masked_mean: weight ", k, " (row-major) is ", w, ", expected a finite value >= 0"});
    if (w == Scalar(0)) continue;
    total += double(w);
    weighted_sum += double(w) * double(x[k]);
  }
  const Index out = t.push_op(1, 1, {a.id});
  t.value_mut(out)(0, 0) = total > 0.0 ? static_cast<Scalar>(weighted_sum / total) : Scalar(0);
  if (t.requires_grad(out)) {
    const Scalar factor = total > 0.0 ? static_cast<Scalar>(1.0 / total) : Scalar(0);
    t.set_backward(out, [ia = a.id, out, factor, w = std::move(weights)](Tape<Scalar>& tp) {
      tp.grad_acc(ia).noalias() += (tp.grad(out)(0, 0) * factor) * w;
    });
  }
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_REDUCE(PREFIX, Scalar) \
  PREFIX template Var<Scalar> row_sums<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> col_sums<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> sum<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> row_means<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> col_means<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> mean<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> masked_mean<Scalar>(Var<Scalar>, std::type_identity_t<RowMatrix<Scalar>>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_REDUCE)

}  // namespace dyngraph::ad
