#pragma once
/// \file
/// Shape operations: transpose, reshape (row-major order), concat of rows or columns, and slices.
/// Each copies into a new node; backward accumulates (+=) the matching block of the gradient.

#include <string>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// a^T: rows x cols -> cols x rows.
template <class Scalar>
Var<Scalar> transpose(Var<Scalar> a) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "transpose");
  const Index out = t.push_op(a.cols(), a.rows(), {a.id});
  t.value_mut(out) = t.value(a.id).transpose();
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out](Tape<Scalar>& tp) { tp.grad_acc(ia) += tp.grad(out).transpose(); });
  return t.var(out);
}

/// The same entries in row-major order viewed as rows x cols (rows * cols must equal a's size).
template <class Scalar>
Var<Scalar> reshape(Var<Scalar> a, Index rows, Index cols) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "reshape");
  if (rows < 0 || cols < 0 || rows * cols != a.rows() * a.cols())
    dyngraph::detail::throw_message<Error>({"reshape: cannot view ", a.rows(), "x", a.cols(), " as ", rows, "x", cols});
  const Index out = t.push_op(rows, cols, {a.id});
  {
    const auto& x = t.value(a.id);
    auto& y = t.value_mut(out);
    for (Index k = 0; k < x.size(); ++k) y.data()[k] = x.data()[k];
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      auto& ga = tp.grad_acc(ia);
      for (Index k = 0; k < g.size(); ++k) ga.data()[k] += g.data()[k];
    });
  return t.var(out);
}

/// Stacks the parts vertically (all with the same number of columns) -> (sum of rows) x cols.
/// Throws on an empty list.
template <class Scalar>
Var<Scalar> concat_rows(const std::vector<Var<Scalar>>& parts) {
  if (parts.empty()) throw Error("concat_rows: no parts");
  Tape<Scalar>& t = *parts[0].tape;
  std::vector<Index> ids;
  Index rows = 0;
  const Index cols = parts[0].cols();
  for (const auto& p : parts) {
    t.check_var(p, "concat_rows");
    if (p.cols() != cols)
      dyngraph::detail::throw_message<Error>({"concat_rows: part has ", p.cols(), " columns, expected ", cols});
    ids.push_back(p.id);
    rows += p.rows();
  }
  const Index out = t.push_op(rows, cols, ids);
  {
    auto& y = t.value_mut(out);
    Index r = 0;
    for (Index id : ids) {
      const auto& x = t.value(id);
      y.middleRows(r, x.rows()) = x;
      r += x.rows();
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ids, out](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      Index r = 0;
      for (Index id : ids) {
        const Index n = tp.value(id).rows();
        if (tp.requires_grad(id)) tp.grad_acc(id) += g.middleRows(r, n);
        r += n;
      }
    });
  return t.var(out);
}

/// Places the parts side by side (all with the same number of rows) -> rows x (sum of cols).
/// Throws on an empty list.
template <class Scalar>
Var<Scalar> concat_cols(const std::vector<Var<Scalar>>& parts) {
  if (parts.empty()) throw Error("concat_cols: no parts");
  Tape<Scalar>& t = *parts[0].tape;
  std::vector<Index> ids;
  Index cols = 0;
  const Index rows = parts[0].rows();
  for (const auto& p : parts) {
    t.check_var(p, "concat_cols");
    if (p.rows() != rows)
      dyngraph::detail::throw_message<Error>({"concat_cols: part has ", p.rows(), " rows, expected ", rows});
    ids.push_back(p.id);
    cols += p.cols();
  }
  const Index out = t.push_op(rows, cols, ids);
  {
    auto& y = t.value_mut(out);
    Index c = 0;
    for (Index id : ids) {
      const auto& x = t.value(id);
      y.middleCols(c, x.cols()) = x;
      c += x.cols();
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ids, out](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      Index c = 0;
      for (Index id : ids) {
        const Index n = tp.value(id).cols();
        if (tp.requires_grad(id)) tp.grad_acc(id) += g.middleCols(c, n);
        c += n;
      }
    });
  return t.var(out);
}

/// The block of `rows` x `cols` starting at (row0, col0). Throws if it does not fit.
template <class Scalar>
Var<Scalar> slice(Var<Scalar> a, Index row0, Index rows, Index col0, Index cols) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "slice");
  if (row0 < 0 || rows < 0 || col0 < 0 || cols < 0 || row0 + rows > a.rows() || col0 + cols > a.cols())
    dyngraph::detail::throw_message<Error>(
        {"slice: block (", row0, ", ", col0, ") of ", rows, "x", cols, " does not fit in ", a.rows(), "x", a.cols()});
  const Index out = t.push_op(rows, cols, {a.id});
  // Plain loops over the row-major storage: row i of the block starts at entry first + i * stride of a.
  const Index stride = a.cols(), first = row0 * stride + col0;
  {
    const Scalar* x = t.value(a.id).data();
    Scalar* y = t.value_mut(out).data();
    for (Index i = 0; i < rows; ++i)
      for (Index j = 0; j < cols; ++j) y[i * cols + j] = x[first + i * stride + j];
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out, first, stride, rows, cols](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (Index i = 0; i < rows; ++i)
        for (Index j = 0; j < cols; ++j) ga[first + i * stride + j] += g[i * cols + j];
    });
  return t.var(out);
}
/// Rows [row0, row0 + rows) -> rows x cols.
template <class Scalar>
Var<Scalar> slice_rows(Var<Scalar> a, Index row0, Index rows) {
  return slice(a, row0, rows, 0, a.cols());
}
/// Columns [col0, col0 + cols) -> rows x cols.
template <class Scalar>
Var<Scalar> slice_cols(Var<Scalar> a, Index col0, Index cols) {
  return slice(a, 0, a.rows(), col0, cols);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_SHAPE(PREFIX, Scalar) \
  PREFIX template Var<Scalar> transpose<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> reshape<Scalar>(Var<Scalar>, Index, Index); \
  PREFIX template Var<Scalar> concat_rows<Scalar>(const std::vector<Var<Scalar>>&); \
  PREFIX template Var<Scalar> concat_cols<Scalar>(const std::vector<Var<Scalar>>&); \
  PREFIX template Var<Scalar> slice<Scalar>(Var<Scalar>, Index, Index, Index, Index); \
  PREFIX template Var<Scalar> slice_rows<Scalar>(Var<Scalar>, Index, Index); \
  PREFIX template Var<Scalar> slice_cols<Scalar>(Var<Scalar>, Index, Index);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SHAPE)

}  // namespace dyngraph::ad
