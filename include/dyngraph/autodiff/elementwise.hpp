#pragma once
/// \file
/// Elementwise binary operations with broadcasting: add, sub, mul, div, plus scalar forms and operators; add_n
/// (a sum of many same-shape terms as one node) and masked_add_n (the same with 0/1 row masks on the terms).
///
/// Broadcasting: each operand is rows x cols where every dimension either equals the result's or is 1
/// (a 1 x C row broadcasts down the rows, an R x 1 column across the columns, 1 x 1 everywhere). The result
/// dimension is the non-1 one (0 if either operand has 0 there and the other 1). Gradients of a broadcast
/// operand are summed over the broadcast dimension and accumulated (+=); a first contribution that covers a
/// whole gradient assigns it (Tape::grad_target), with the same values.

#include <algorithm>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {
namespace detail {

/// Element strides of an operand viewed at the result's shape (stride 0 along a broadcast dimension).
struct BroadcastView {
  Index row_stride = 0;
  Index col_stride = 0;
};

inline Index broadcast_dim(Index a, Index b, const char* op, const char* dim) {
  if (a == b || b == 1) return a;
  if (a == 1) return b;
  dyngraph::detail::throw_message<Error>({op, ": cannot broadcast ", dim, " ", a, " with ", b});
}

inline BroadcastView broadcast_view(Index rows, Index cols, Index out_rows, Index out_cols) {
  BroadcastView v;
  v.row_stride = (rows == 1 && out_rows != 1) ? 0 : cols;
  v.col_stride = (cols == 1 && out_cols != 1) ? 0 : 1;
  return v;
}

/// Records y = f(a, b) elementwise with broadcasting; backward adds g * dfa(a, b, y) into a's gradient and
/// g * dfb(a, b, y) into b's (each reduced over its broadcast dimensions).
template <class Scalar, class F, class DA, class DB>
Var<Scalar> binary_elementwise(Var<Scalar> a, Var<Scalar> b, const char* op, F f, DA dfa, DB dfb) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, op);
  t.check_var(b, op);
  const Index ar = a.rows(), ac = a.cols(), br = b.rows(), bc = b.cols();
  const Index rows = broadcast_dim(ar, br, op, "rows");
  const Index cols = broadcast_dim(ac, bc, op, "cols");
  const Index out = t.push_op(rows, cols, {a.id, b.id});
  const BroadcastView va = broadcast_view(ar, ac, rows, cols);
  const BroadcastView vb = broadcast_view(br, bc, rows, cols);
  {
    const Scalar* pa = t.value(a.id).data();
    const Scalar* pb = t.value(b.id).data();
    Scalar* py = t.value_mut(out).data();
    if (ar == br && ac == bc) {
      const Index n = rows * cols;
      for (Index k = 0; k < n; ++k) py[k] = f(pa[k], pb[k]);
    } else {
      for (Index i = 0; i < rows; ++i)
        for (Index j = 0; j < cols; ++j)
          py[i * cols + j] = f(pa[i * va.row_stride + j * va.col_stride], pb[i * vb.row_stride + j * vb.col_stride]);
    }
  }
  if (t.requires_grad(out)) {
    t.set_backward(out, [ia = a.id, ib = b.id, out, rows, cols, va, vb, dfa, dfb](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* pa = tp.value(ia).data();
      const Scalar* pb = tp.value(ib).data();
      const Scalar* py = tp.value(out).data();
      // An operand of the result's shape takes one term per entry: its first contribution assigns
      // (Tape::grad_target); a broadcast operand sums over the broadcast dimension, into zeros.
      const auto target = [&](Index id, const BroadcastView& v) -> std::pair<Scalar*, bool> {
        if (!tp.requires_grad(id)) return {nullptr, false};
        if (v.row_stride != cols || v.col_stride != 1) return {tp.grad_acc(id).data(), false};
        const auto t = tp.grad_target(id);
        return {t.grad.data(), t.assign};
      };
      const auto [ga, assign_a] = target(ia, va);
      const auto [gb, assign_b] = target(ib, vb);
      for (Index i = 0; i < rows; ++i)
        for (Index j = 0; j < cols; ++j) {
          const Index k = i * cols + j;
          const Index ka = i * va.row_stride + j * va.col_stride;
          const Index kb = i * vb.row_stride + j * vb.col_stride;
          if (ga != nullptr) add_grad_term(ga[ka], assign_a, g[k] * dfa(pa[ka], pb[kb], py[k]));
          if (gb != nullptr) add_grad_term(gb[kb], assign_b, g[k] * dfb(pa[ka], pb[kb], py[k]));
        }
    });
  }
  return t.var(out);
}

/// Records y = f(a) elementwise; backward adds g * df(a, y) into a's gradient.
template <class Scalar, class F, class D>
Var<Scalar> unary_elementwise(Var<Scalar> a, const char* op, F f, D df) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, op);
  const Index out = t.push_op(a.rows(), a.cols(), {a.id});
  const Index n = t.value(out).size();
  {
    const Scalar* pa = t.value(a.id).data();
    Scalar* py = t.value_mut(out).data();
    for (Index k = 0; k < n; ++k) py[k] = f(pa[k]);
  }
  if (t.requires_grad(out)) {
    t.set_backward(out, [ia = a.id, out, n, df](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* pa = tp.value(ia).data();
      const Scalar* py = tp.value(out).data();
      const auto target = tp.grad_target(ia);
      Scalar* ga = target.grad.data();
      for (Index k = 0; k < n; ++k) add_grad_term(ga[k], target.assign, g[k] * df(pa[k], py[k]));
    });
  }
  return t.var(out);
}

}  // namespace detail

/// a + b with broadcasting (see file comment). Shape: broadcast of a and b.
template <class Scalar>
Var<Scalar> add(Var<Scalar> a, Var<Scalar> b) {
  return detail::binary_elementwise(
      a, b, "add", [](Scalar x, Scalar y) { return x + y; }, [](Scalar, Scalar, Scalar) { return Scalar(1); },
      [](Scalar, Scalar, Scalar) { return Scalar(1); });
}
namespace detail {

// add_n and masked_add_n: terms[0] + terms[1] + ... as one node, term i's rows times row_masks[i] where it is
// given (row_masks: empty, or one entry per term). `op` names the caller in errors.
//
// One representation of the masks in both passes: a pointer per term to its `rows` entries, null for a term
// without one. The forward pass points into the caller's masks; the backward closure, recorded only when the
// node takes a gradient, points into its own copy of the masks of the terms that take one.
template <class Scalar>
Var<Scalar> add_n_node(std::span<const Var<Scalar>> terms, std::span<const RowMatrix<Scalar>* const> row_masks,
                       const char* op) {
  if (terms.empty()) dyngraph::detail::throw_message<Error>({op, ": no terms"});
  Tape<Scalar>& t = *terms[0].tape;
  std::vector<Index> ids;
  for (const Var<Scalar>& v : terms) {
    t.check_var(v, op);
    if (v.rows() != terms[0].rows() || v.cols() != terms[0].cols())
      dyngraph::detail::throw_message<Error>({op, ": term ", ids.size(), " is ", v.rows(), "x", v.cols(),
                                              ", the first is ", terms[0].rows(), "x", terms[0].cols()});
    ids.push_back(v.id);
  }
  const Index rows = terms[0].rows(), cols = terms[0].cols();
  std::vector<const Scalar*> masks(terms.size(), nullptr);
  // Checked before the node is pushed, in term and row order, so that a bad mask leaves the tape as it was and
  // the error names the first bad entry whatever the number of threads.
  for (std::size_t i = 0; i < row_masks.size(); ++i) {
    if (row_masks[i] == nullptr) continue;
    const RowMatrix<Scalar>& m = *row_masks[i];
    if (m.rows() != rows || m.cols() != 1)
      dyngraph::detail::throw_message<Error>(
          {op, ": the mask of term ", i, " is ", m.rows(), "x", m.cols(), ", expected ", rows, "x1"});
    for (Index r = 0; r < rows; ++r)
      if (m(r, 0) != Scalar(0) && m(r, 0) != Scalar(1))
        dyngraph::detail::throw_message<Error>(
            {op, ": the mask of term ", i, " has ", m(r, 0), " at row ", r, ", expected 0 or 1"});
    masks[i] = m.data();
  }
  const Index out = t.push_op(rows, cols, ids);
  {
    Scalar* y = t.value_mut(out).data();
    const Index n = rows * cols;
    parallel::parallel_ranges(n, 1024, n >= parallel::min_parallel_elements, [&](Index k0, Index k1) {
      for (std::size_t i = 0; i < ids.size(); ++i) {
        const Scalar* x = t.value(ids[i]).data();
        const Scalar* m = masks[i];
        if (m == nullptr) {
          if (i == 0)
            for (Index k = k0; k < k1; ++k) y[k] = x[k];
          else
            for (Index k = k0; k < k1; ++k) y[k] += x[k];
          continue;
        }
        // Row by row: every entry of row r times m[r] (exact for 0 and 1, as mul's product).
        for (Index k = k0; k < k1;) {
          const Index row = k / cols, end = std::min(k1, (row + 1) * cols);
          const Scalar s = m[row];
          if (i == 0)
            for (; k < end; ++k) y[k] = x[k] * s;
          else
            for (; k < end; ++k) y[k] += x[k] * s;
        }
      }
    });
  }
  if (!t.requires_grad(out)) return t.var(out);
  // The masks the backward reads: those of the terms that take a gradient, copied into `kept` (reserved
  // whole, so the pointers into it stay valid; moving a vector keeps its buffer, so they stay valid in the
  // closure too).
  const auto backward_reads = [&](std::size_t i) { return masks[i] != nullptr && t.requires_grad(ids[i]); };
  std::size_t copies = 0;
  for (std::size_t i = 0; i < ids.size(); ++i) copies += backward_reads(i) ? 1 : 0;
  std::vector<Scalar> kept;
  kept.reserve(copies * static_cast<std::size_t>(rows));
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (!backward_reads(i)) {
      masks[i] = nullptr;
      continue;
    }
    const Scalar* m = masks[i];
    masks[i] = kept.data() + kept.size();
    kept.insert(kept.end(), m, m + rows);
  }
  t.set_backward(out, [ids = std::move(ids), kept = std::move(kept), masks = std::move(masks), out,
                       cols](Tape<Scalar>& tp) {
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (!tp.requires_grad(ids[i])) continue;
      const Scalar* m = masks[i];
      const auto target = tp.grad_target(ids[i]);
      const RowMatrix<Scalar>& g = tp.grad(out);
      // A term without a mask takes g times 1: the same floats as adding g (an exact product, and fma(g, 1, x)
      // rounds as g + x), in the masked terms' loop.
      Scalar* ga = target.grad.data();
      for (Index r = 0; r < g.rows(); ++r) {
        const Scalar s = m != nullptr ? m[r] : Scalar(1);
        for (Index j = 0; j < cols; ++j) add_grad_term(ga[r * cols + j], target.assign, g(r, j) * s);
      }
    }
  });
  return t.var(out);
}

}  // namespace detail

/// terms[0] + terms[1] + ... (left to right, so the same rounding as chained add) as one node: every term
/// has the same shape (no broadcasting), at least one term. Backward adds the gradient into every term's.
/// Throws dyngraph::Error on an empty list or a shape that differs from the first term's.
template <class Scalar>
Var<Scalar> add_n(std::span<const Var<Scalar>> terms) {
  return detail::add_n_node<Scalar>(terms, {}, "add_n");
}

/// terms[0] * row_masks[0] + terms[1] * row_masks[1] + ... as one node, where a mask is rows x 1 with entries 0
/// and 1, broadcast across the columns, and a null mask leaves its term as it is (e.g. a sum of per-relation
/// terms where a relation's term counts only on the rows it reaches). The values and gradients of add_n over
/// mul(terms[i], constant(*row_masks[i])), bit for bit (a product with 0 or 1 is exact; a masked-out row adds
/// term * 0, i.e. 0, -0 or NaN as mul gives), without the products' passes and nodes. Backward adds the
/// gradient times the mask into each term's.
/// Lifetime: the caller's masks are read during the call only, so they must outlive the call and no more (and
/// must not be values held by the tape, which recording the node may move); when a gradient is recorded, the
/// node keeps a copy of the masks of the terms that take one (no copy under a NoGradGuard).
/// Throws dyngraph::Error as add_n (naming masked_add_n), and if the lists differ in length, a mask is not
/// rows x 1, or it has an entry other than 0 and 1 (the message names the term, the value and its row: the
/// first such entry in term and row order), with or without a gradient recorded; the tape is then unchanged.
template <class Scalar>
Var<Scalar> masked_add_n(std::span<const Var<Scalar>> terms, std::span<const RowMatrix<Scalar>* const> row_masks) {
  if (row_masks.size() != terms.size())
    dyngraph::detail::throw_message<Error>({"masked_add_n: ", row_masks.size(), " masks for ", terms.size(), " terms"});
  return detail::add_n_node<Scalar>(terms, row_masks, "masked_add_n");
}
/// a - b with broadcasting.
template <class Scalar>
Var<Scalar> sub(Var<Scalar> a, Var<Scalar> b) {
  return detail::binary_elementwise(
      a, b, "sub", [](Scalar x, Scalar y) { return x - y; }, [](Scalar, Scalar, Scalar) { return Scalar(1); },
      [](Scalar, Scalar, Scalar) { return Scalar(-1); });
}
/// a * b elementwise (Hadamard) with broadcasting. For the matrix product see matmul.
template <class Scalar>
Var<Scalar> mul(Var<Scalar> a, Var<Scalar> b) {
  return detail::binary_elementwise(
      a, b, "mul", [](Scalar x, Scalar y) { return x * y; }, [](Scalar, Scalar y, Scalar) { return y; },
      [](Scalar x, Scalar, Scalar) { return x; });
}
/// a / b elementwise with broadcasting.
template <class Scalar>
Var<Scalar> div(Var<Scalar> a, Var<Scalar> b) {
  return detail::binary_elementwise(
      a, b, "div", [](Scalar x, Scalar y) { return x / y; }, [](Scalar, Scalar y, Scalar) { return Scalar(1) / y; },
      [](Scalar, Scalar y, Scalar z) { return -z / y; });
}
/// s * a (same shape as a).
template <class Scalar>
Var<Scalar> scale(Var<Scalar> a, Scalar s) {
  return detail::unary_elementwise(
      a, "scale", [s](Scalar x) { return s * x; }, [s](Scalar, Scalar) { return s; });
}
/// a + s (same shape as a).
template <class Scalar>
Var<Scalar> add_scalar(Var<Scalar> a, Scalar s) {
  return detail::unary_elementwise(
      a, "add_scalar", [s](Scalar x) { return x + s; }, [](Scalar, Scalar) { return Scalar(1); });
}

template <class Scalar>
Var<Scalar> operator+(Var<Scalar> a, Var<Scalar> b) {
  return add(a, b);
}
template <class Scalar>
Var<Scalar> operator-(Var<Scalar> a, Var<Scalar> b) {
  return sub(a, b);
}
template <class Scalar>
Var<Scalar> operator-(Var<Scalar> a) {
  return scale(a, Scalar(-1));
}
template <class Scalar>
Var<Scalar> operator*(Scalar s, Var<Scalar> a) {
  return scale(a, s);
}
template <class Scalar>
Var<Scalar> operator*(Var<Scalar> a, Scalar s) {
  return scale(a, s);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_ELEMENTWISE(PREFIX, Scalar) \
  PREFIX template Var<Scalar> add<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> add_n<Scalar>(std::span<const Var<Scalar>>); \
  PREFIX template Var<Scalar> masked_add_n<Scalar>(std::span<const Var<Scalar>>, std::span<const RowMatrix<Scalar>* const>); \
  PREFIX template Var<Scalar> sub<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> mul<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> div<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> scale<Scalar>(Var<Scalar>, Scalar); \
  PREFIX template Var<Scalar> add_scalar<Scalar>(Var<Scalar>, Scalar); \
  PREFIX template Var<Scalar> operator+<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> operator-<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> operator-<Scalar>(Var<Scalar>); \
  PREFIX template Var<Scalar> operator*<Scalar>(Scalar, Var<Scalar>); \
  PREFIX template Var<Scalar> operator*<Scalar>(Var<Scalar>, Scalar);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_ELEMENTWISE)

}  // namespace dyngraph::ad
