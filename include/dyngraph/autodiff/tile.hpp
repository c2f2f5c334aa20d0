#pragma once
/// \file
/// add_tiled_rows: adds one constant block to every consecutive block of rows of a variable (the same L x C
/// table added to each of `batch` stacked sequences of length L, e.g. a positional encoding), without copying
/// the table onto the tape.

#include <string>
#include <type_traits>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// y = x + [table; table; ...]: x is (n * L) x C, table L x C (a constant) -> (n * L) x C, row i of y is
/// row i of x plus row i mod L of the table. One tape node; the table is read in place during this call only
/// (nothing of it is kept), so it may be destroyed afterwards. Backward passes the gradient to x unchanged
/// (+=); the table gets none. Throws dyngraph::Error if the columns differ or x's rows are not a multiple of
/// L (L == 0 only with x of 0 rows).
template <class Scalar>
Var<Scalar> add_tiled_rows(Var<Scalar> x, const std::type_identity_t<RowMatrix<Scalar>>& table) {
  Tape<Scalar>& t = *x.tape;
  t.check_var(x, "add_tiled_rows");
  const Index rows = x.rows(), cols = x.cols(), period = table.rows();
  if (table.cols() != cols || (period == 0 ? rows != 0 : rows % period != 0))
    dyngraph::detail::throw_message<Error>(
        {"add_tiled_rows: a ", table.rows(), "x", table.cols(), " table does not tile ", rows, "x", cols});
  const Index out = t.push_op(rows, cols, {x.id});
  {
    const Scalar* px = t.value(x.id).data();
    const Scalar* pt = table.data();
    Scalar* py = t.value_mut(out).data();
    const Index block = period * cols;
    for (Index start = 0; start < rows * cols; start += block)
      for (Index k = 0; k < block; ++k) py[start + k] = px[start + k] + pt[k];
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ix = x.id, out](Tape<Scalar>& tp) { tp.grad_acc(ix).noalias() += tp.grad(out); });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_TILE(PREFIX, Scalar) \
  PREFIX template Var<Scalar> add_tiled_rows<Scalar>(Var<Scalar>, const std::type_identity_t<RowMatrix<Scalar>>&);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_TILE)

}  // namespace dyngraph::ad
