#pragma once
/// \file
/// Sums and means: per row (-> rows x 1), per column (-> 1 x cols) and in total (-> 1 x 1).
/// Means of an empty extent are 0 (not NaN), so empty graphs give finite losses; their gradient is 0.
/// Backward accumulates (+=).

#include "dyngraph/autodiff/tape.hpp"

namespace dyngraph::ad {
namespace detail {

enum class ReduceAxis { Rows, Cols, All };

template <class Scalar>
Var<Scalar> reduce_sum(Var<Scalar> a, ReduceAxis axis, bool mean, const char* op) {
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
    if (axis == ReduceAxis::Rows)
      y.col(0) = x.rowwise().sum() * factor;
    else if (axis == ReduceAxis::Cols)
      y.row(0) = x.colwise().sum() * factor;
    else
      y(0, 0) = x.sum() * factor;
  }
  if (t.requires_grad(out)) {
    t.set_backward(out, [ia = a.id, out, axis, factor](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      auto& ga = tp.grad_acc(ia);
      if (axis == ReduceAxis::Rows)
        ga.colwise() += g.col(0) * factor;
      else if (axis == ReduceAxis::Cols)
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
  return detail::reduce_sum(a, detail::ReduceAxis::Rows, false, "row_sums");
}
/// Sum of each column: rows x cols -> 1 x cols.
template <class Scalar>
Var<Scalar> col_sums(Var<Scalar> a) {
  return detail::reduce_sum(a, detail::ReduceAxis::Cols, false, "col_sums");
}
/// Sum of all entries -> 1 x 1.
template <class Scalar>
Var<Scalar> sum(Var<Scalar> a) {
  return detail::reduce_sum(a, detail::ReduceAxis::All, false, "sum");
}
/// Mean of each row -> rows x 1 (0 when cols == 0).
template <class Scalar>
Var<Scalar> row_means(Var<Scalar> a) {
  return detail::reduce_sum(a, detail::ReduceAxis::Rows, true, "row_means");
}
/// Mean of each column -> 1 x cols (0 when rows == 0).
template <class Scalar>
Var<Scalar> col_means(Var<Scalar> a) {
  return detail::reduce_sum(a, detail::ReduceAxis::Cols, true, "col_means");
}
/// Mean of all entries -> 1 x 1 (0 when empty).
template <class Scalar>
Var<Scalar> mean(Var<Scalar> a) {
  return detail::reduce_sum(a, detail::ReduceAxis::All, true, "mean");
}

}  // namespace dyngraph::ad
