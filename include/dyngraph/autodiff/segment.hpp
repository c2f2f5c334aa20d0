#pragma once
/// \file
/// Row gathers and segment reductions for message passing: gather_rows, gather_add_rows (and
/// relu_gather_add_rows, the fused hidden layer of a split edge MLP), scatter_add_rows,
/// scatter_mean_rows, scatter_max_rows and segment_softmax. A "segment index" gives, for each row of the
/// source (an edge), the destination row (a node) in [0, num_segments). Indices are validated (dyngraph::Error
/// on an out-of-range index) and copied into the backward closure, so the caller's vector may die.
/// Empty segments give 0 rows of output values (and receive no gradient). Backward accumulates (+=).

#include <limits>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/autodiff/relu_mask.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {
namespace detail {

inline void check_indices(std::span<const Index> index, Index bound, const char* op, const char* what) {
  for (std::size_t k = 0; k < index.size(); ++k)
    if (index[k] < 0 || index[k] >= bound)
      throw Error(std::string(op) + ": " + what + "[" + std::to_string(k) + "] = " + std::to_string(index[k]) +
                  " is outside [0, " + std::to_string(bound) + ")");
}

inline void check_segment_args(Index rows, std::span<const Index> segment, Index num_segments, const char* op) {
  if (num_segments < 0) throw Error(std::string(op) + ": num_segments must be >= 0");
  if (static_cast<Index>(segment.size()) != rows)
    throw Error(std::string(op) + ": segment index has " + std::to_string(segment.size()) +
                " entries but the source has " + std::to_string(rows) + " rows");
  check_indices(segment, num_segments, op, "segment");
}

/// dst row k += src row index[k], for every k (row-major rows of width c). Accumulates.
template <class Scalar>
void add_gathered_rows(const Scalar* src, std::span<const Index> index, Scalar* dst, Index c) {
  for (std::size_t k = 0; k < index.size(); ++k) {
    const Scalar* from = src + index[k] * c;
    Scalar* to = dst + static_cast<Index>(k) * c;
    for (Index j = 0; j < c; ++j) to[j] += from[j];
  }
}

/// dst row index[k] += src row k, for every k: src has rows of width c; dst's rows are dst_stride apart and c
/// wide from dst (a column block when dst_stride > c). Accumulates.
template <class Scalar>
void add_scattered_rows(const Scalar* src, std::span<const Index> index, Scalar* dst, Index c, Index dst_stride) {
  for (std::size_t k = 0; k < index.size(); ++k) {
    const Scalar* from = src + static_cast<Index>(k) * c;
    Scalar* to = dst + index[k] * dst_stride;
    for (Index j = 0; j < c; ++j) to[j] += from[j];
  }
}

}  // namespace detail

/// out(k, :) = a(index[k], :): a is n x c -> index.size() x c. Backward scatter-adds into a's rows.
template <class Scalar>
Var<Scalar> gather_rows(Var<Scalar> a, std::span<const Index> index) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "gather_rows");
  detail::check_indices(index, a.rows(), "gather_rows", "index");
  const Index m = static_cast<Index>(index.size()), c = a.cols();
  const Index out = t.push_op(m, c, {a.id});
  {
    const Scalar* x = t.value(a.id).data();
    Scalar* y = t.value_mut(out).data();
    for (Index k = 0; k < m; ++k) {
      const Scalar* src = x + index[static_cast<std::size_t>(k)] * c;
      for (Index j = 0; j < c; ++j) y[k * c + j] = src[j];
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out, idx = std::vector<Index>(index.begin(), index.end()), c](Tape<Scalar>& tp) {
      detail::add_scattered_rows(tp.grad(out).data(), std::span<const Index>(idx), tp.grad_acc(ia).data(), c, c);
    });
  return t.var(out);
}

namespace detail {

/// One operand of gather_add_node: the rows index[e] of var's columns [col, col + width) (var's rows are
/// var.cols() apart).
template <class Scalar>
struct GatheredBlock {
  Var<Scalar> var;
  Index col = 0;
  std::span<const Index> index;
};

/// out(e, :) = a.var(a.index[e], a.col : a.col + width) + b.var(b.index[e], b.col : b.col + width) [+ c(e, :)]
/// [then max(., 0)] as one node: the kernel of gather_add_rows, relu_gather_add_rows and relu_gather_add_blocks.
/// The calling operation checks its arguments first (with its own messages): a, b and c live on one tape, both
/// indices have m entries inside their matrix's rows, both blocks fit in their matrix's columns, c is m x width.
/// Sums left to right ((a + b) + c). Backward scatter-adds (+=) the (masked) gradient rows into the blocks of a
/// and b, and adds it into c.
template <class Scalar>
Var<Scalar> gather_add_node(const GatheredBlock<Scalar>& a, const GatheredBlock<Scalar>& b, Index width,
                            const Var<Scalar>* c, bool relu) {
  Tape<Scalar>& t = *a.var.tape;
  const Index m = static_cast<Index>(a.index.size());
  const Index ic = c != nullptr ? c->id : -1;
  const Index out = c != nullptr ? t.push_op(m, width, {a.var.id, b.var.id, ic}) : t.push_op(m, width, {a.var.id, b.var.id});
  {
    const Index stride_a = a.var.cols(), stride_b = b.var.cols();
    const Scalar* xa = t.value(a.var.id).data() + a.col;
    const Scalar* xb = t.value(b.var.id).data() + b.col;
    const Scalar* xc = c != nullptr ? t.value(ic).data() : nullptr;
    Scalar* y = t.value_mut(out).data();
    parallel::parallel_ranges(m, 1, m * width >= parallel::min_parallel_elements, [&](Index k0, Index k1) {
      for (Index k = k0; k < k1; ++k) {
        const Scalar* ra = xa + a.index[static_cast<std::size_t>(k)] * stride_a;
        const Scalar* rb = xb + b.index[static_cast<std::size_t>(k)] * stride_b;
        const Scalar* rc = xc != nullptr ? xc + k * width : nullptr;
        Scalar* to = y + k * width;
        for (Index j = 0; j < width; ++j) {
          Scalar v = ra[j] + rb[j];
          if (rc != nullptr) v += rc[j];
          to[j] = relu ? relu_value(v) : v;
        }
      }
    });
  }
  if (t.requires_grad(out)) {
    // Both indices in one vector (a's entries, then b's): one copy, and a closure small enough to be stored inline.
    std::vector<Index> indices(a.index.begin(), a.index.end());
    indices.insert(indices.end(), b.index.begin(), b.index.end());
    t.set_backward(out, [id_a = a.var.id, col_a = a.col, id_b = b.var.id, col_b = b.col, ic, out, width, relu,
                         indices = std::move(indices)](Tape<Scalar>& tp) {
      const RowMatrix<Scalar>& g = relu ? relu_masked_grad(tp, out) : tp.grad(out);
      const std::span<const Index> all(indices);
      const std::size_t m = indices.size() / 2;
      const auto scatter = [&](Index id, Index col, std::span<const Index> index) {
        RowMatrix<Scalar>& ga = tp.grad_acc(id);
        add_scattered_rows(g.data(), index, ga.data() + col, width, ga.cols());
      };
      if (tp.requires_grad(id_a)) scatter(id_a, col_a, all.first(m));
      if (tp.requires_grad(id_b)) scatter(id_b, col_b, all.last(m));
      if (ic >= 0 && tp.requires_grad(ic)) tp.grad_acc(ic) += g;
    });
  }
  return t.var(out);
}

// The argument checks of gather_add_rows and relu_gather_add_rows (c: null for gather_add_rows).
template <class Scalar>
void check_gather_add_rows(Var<Scalar> a, std::span<const Index> ia, Var<Scalar> b, std::span<const Index> ib,
                           const Var<Scalar>* c, const char* op) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, op);
  t.check_var(b, op);
  if (ia.size() != ib.size())
    throw Error(std::string(op) + ": index ia has " + std::to_string(ia.size()) + " entries, ib has " +
                std::to_string(ib.size()));
  if (a.cols() != b.cols())
    throw Error(std::string(op) + ": a has " + std::to_string(a.cols()) + " columns, b has " +
                std::to_string(b.cols()));
  check_indices(ia, a.rows(), op, "ia");
  check_indices(ib, b.rows(), op, "ib");
  if (c == nullptr) return;
  const Index m = static_cast<Index>(ia.size()), cols = a.cols();
  t.check_var(*c, op);
  if (c->rows() != m || c->cols() != cols)
    throw Error(std::string(op) + ": c is " + std::to_string(c->rows()) + "x" + std::to_string(c->cols()) +
                ", expected " + std::to_string(m) + "x" + std::to_string(cols) + " (one row per index entry)");
}

}  // namespace detail

/// out(e, :) = a(ia[e], :) + b(ib[e], :): a is Na x c, b is Nb x c, ia and ib have E entries -> E x c, one
/// tape node (a per-edge sum of a receiver and a sender term, e.g. x_i W_i^T + x_j W_j^T, without the two
/// E x c gathers). Backward scatter-adds (+=) the gradient rows into a's and b's rows. a and b may be the
/// same variable. Throws dyngraph::Error if the index lengths or the column counts differ, or an index is
/// outside its matrix's rows.
template <class Scalar>
Var<Scalar> gather_add_rows(Var<Scalar> a, std::span<const Index> ia, Var<Scalar> b, std::span<const Index> ib) {
  detail::check_gather_add_rows<Scalar>(a, ia, b, ib, nullptr, "gather_add_rows");
  return detail::gather_add_node<Scalar>({a, 0, ia}, {b, 0, ib}, a.cols(), nullptr, false);
}

/// out(e, :) = max(a(ia[e], :) + b(ib[e], :) + c(e, :), 0) with c E x c: relu(add(gather_add_rows(a, ia, b, ib),
/// c)) as one node (the hidden layer of a split edge MLP: receiver term, sender term, per-edge term with the
/// bias). Same values and gradients (0 at exactly 0, as relu); the same errors as gather_add_rows, and one if c
/// is not E x c.
template <class Scalar>
Var<Scalar> relu_gather_add_rows(Var<Scalar> a, std::span<const Index> ia, Var<Scalar> b, std::span<const Index> ib,
                                 Var<Scalar> c) {
  detail::check_gather_add_rows<Scalar>(a, ia, b, ib, &c, "relu_gather_add_rows");
  return detail::gather_add_node<Scalar>({a, 0, ia}, {b, 0, ib}, a.cols(), &c, true);
}

/// out(s, :) = sum of src(k, :) over k with segment[k] == s: src is E x c -> num_segments x c.
template <class Scalar>
Var<Scalar> scatter_add_rows(Var<Scalar> src, std::span<const Index> segment, Index num_segments) {
  Tape<Scalar>& t = *src.tape;
  t.check_var(src, "scatter_add_rows");
  detail::check_segment_args(src.rows(), segment, num_segments, "scatter_add_rows");
  const Index c = src.cols();
  const Index out = t.push_op(num_segments, c, {src.id});
  {
    auto& ym = t.value_mut(out);
    ym.setZero();
    detail::add_scattered_rows(t.value(src.id).data(), segment, ym.data(), c, c);
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = src.id, out, seg = std::vector<Index>(segment.begin(), segment.end()), c](
                            Tape<Scalar>& tp) {
      detail::add_gathered_rows(tp.grad(out).data(), std::span<const Index>(seg), tp.grad_acc(ia).data(), c);
    });
  return t.var(out);
}

/// out(s, :) = mean of src(k, :) over k with segment[k] == s (0 for an empty segment) -> num_segments x c.
template <class Scalar>
Var<Scalar> scatter_mean_rows(Var<Scalar> src, std::span<const Index> segment, Index num_segments) {
  Tape<Scalar>& t = *src.tape;
  t.check_var(src, "scatter_mean_rows");
  detail::check_segment_args(src.rows(), segment, num_segments, "scatter_mean_rows");
  const Index e = src.rows(), c = src.cols();
  std::vector<Scalar> inv_count(static_cast<std::size_t>(num_segments), Scalar(0));
  for (Index s : segment) inv_count[static_cast<std::size_t>(s)] += Scalar(1);
  for (Scalar& v : inv_count) v = v > Scalar(0) ? Scalar(1) / v : Scalar(0);
  const Index out = t.push_op(num_segments, c, {src.id});
  {
    const Scalar* x = t.value(src.id).data();
    auto& ym = t.value_mut(out);
    ym.setZero();
    Scalar* y = ym.data();
    for (Index k = 0; k < e; ++k) {
      const std::size_t s = static_cast<std::size_t>(segment[static_cast<std::size_t>(k)]);
      Scalar* dst = y + static_cast<Index>(s) * c;
      for (Index j = 0; j < c; ++j) dst[j] += x[k * c + j] * inv_count[s];
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = src.id, out, seg = std::vector<Index>(segment.begin(), segment.end()), c,
                         inv_count = std::move(inv_count)](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (std::size_t k = 0; k < seg.size(); ++k) {
        const Scalar w = inv_count[static_cast<std::size_t>(seg[k])];
        const Scalar* gs = g + seg[k] * c;
        Scalar* dst = ga + static_cast<Index>(k) * c;
        for (Index j = 0; j < c; ++j) dst[j] += gs[j] * w;
      }
    });
  return t.var(out);
}

/// out(s, j) = max of src(k, j) over k with segment[k] == s (0 for an empty segment) -> num_segments x c.
/// Ties: the first row (in src's order) attaining the maximum wins, and the gradient of out(s, j) goes to that
/// row alone (as torch_scatter's scatter_max). NaN: a segment's first row initialises it, and a later row
/// replaces the running value only where it compares greater, so a NaN in a segment's first row stays (out(s, j)
/// is NaN) and a NaN in a later row is ignored. Each result row is written once from its segment's first row
/// (no zero-fill; empty segments are set to 0). Without a gradient (a NoGradGuard, or no input requiring one)
/// no arg-max index is kept; with one, the arg-max (num_segments x c entries) is stored for backward. The same
/// values either way.
template <class Scalar>
Var<Scalar> scatter_max_rows(Var<Scalar> src, std::span<const Index> segment, Index num_segments) {
  Tape<Scalar>& t = *src.tape;
  t.check_var(src, "scatter_max_rows");
  detail::check_segment_args(src.rows(), segment, num_segments, "scatter_max_rows");
  const Index e = src.rows(), c = src.cols();
  const Index out = t.push_op(num_segments, c, {src.id});
  const bool with_grad = t.requires_grad(out);
  std::vector<Index> arg;  // with a gradient: the row of src that out(s, j) comes from, at s * c + j
  if (with_grad) arg.resize(static_cast<std::size_t>(num_segments * c));
  {
    const Scalar* x = t.value(src.id).data();
    Scalar* y = t.value_mut(out).data();
    std::vector<unsigned char> started(static_cast<std::size_t>(num_segments), 0);
    for (Index k = 0; k < e; ++k) {
      const Index s = segment[static_cast<std::size_t>(k)];
      const Scalar* from = x + k * c;
      Scalar* to = y + s * c;
      Index* a = with_grad ? arg.data() + s * c : nullptr;
      if (!started[static_cast<std::size_t>(s)]) {
        started[static_cast<std::size_t>(s)] = 1;
        for (Index j = 0; j < c; ++j) to[j] = from[j];
        if (a != nullptr)
          for (Index j = 0; j < c; ++j) a[j] = k;
      } else if (a != nullptr) {
        for (Index j = 0; j < c; ++j)
          if (from[j] > to[j]) {
            to[j] = from[j];
            a[j] = k;
          }
      } else {
        for (Index j = 0; j < c; ++j) to[j] = from[j] > to[j] ? from[j] : to[j];
      }
    }
    for (Index s = 0; s < num_segments; ++s)
      if (!started[static_cast<std::size_t>(s)]) {
        for (Index j = 0; j < c; ++j) y[s * c + j] = Scalar(0);
        if (with_grad)
          for (Index j = 0; j < c; ++j) arg[static_cast<std::size_t>(s * c + j)] = -1;
      }
  }
  if (with_grad)
    t.set_backward(out, [ia = src.id, out, arg = std::move(arg), c](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      for (std::size_t q = 0; q < arg.size(); ++q)
        if (arg[q] >= 0) ga[arg[q] * c + static_cast<Index>(q) % c] += g[q];
    });
  return t.var(out);
}

/// Softmax of scores over the rows of each segment, independently per column (attention over a node's
/// in-edges, one column per head): scores E x h -> E x h, each segment's column sums to 1.
template <class Scalar>
Var<Scalar> segment_softmax(Var<Scalar> scores, std::span<const Index> segment, Index num_segments) {
  Tape<Scalar>& t = *scores.tape;
  t.check_var(scores, "segment_softmax");
  detail::check_segment_args(scores.rows(), segment, num_segments, "segment_softmax");
  const Index e = scores.rows(), c = scores.cols();
  const Index out = t.push_op(e, c, {scores.id});
  {
    const Scalar* x = t.value(scores.id).data();
    Scalar* y = t.value_mut(out).data();
    std::vector<Scalar> mx(static_cast<std::size_t>(num_segments * c), -std::numeric_limits<Scalar>::infinity());
    std::vector<Scalar> den(static_cast<std::size_t>(num_segments * c), Scalar(0));
    for (Index k = 0; k < e; ++k) {
      const Index s = segment[static_cast<std::size_t>(k)];
      for (Index j = 0; j < c; ++j) {
        Scalar& m = mx[static_cast<std::size_t>(s * c + j)];
        if (x[k * c + j] > m) m = x[k * c + j];
      }
    }
    for (Index k = 0; k < e; ++k) {
      const Index s = segment[static_cast<std::size_t>(k)];
      for (Index j = 0; j < c; ++j) {
        const std::size_t q = static_cast<std::size_t>(s * c + j);
        y[k * c + j] = std::exp(x[k * c + j] - mx[q]);
        den[q] += y[k * c + j];
      }
    }
    for (Index k = 0; k < e; ++k) {
      const Index s = segment[static_cast<std::size_t>(k)];
      for (Index j = 0; j < c; ++j) y[k * c + j] /= den[static_cast<std::size_t>(s * c + j)];
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = scores.id, out, seg = std::vector<Index>(segment.begin(), segment.end()), c,
                         num_segments](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      const Scalar* y = tp.value(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      std::vector<Scalar> dot(static_cast<std::size_t>(num_segments * c), Scalar(0));
      for (std::size_t k = 0; k < seg.size(); ++k)
        for (Index j = 0; j < c; ++j) {
          const Index kk = static_cast<Index>(k) * c + j;
          dot[static_cast<std::size_t>(seg[k] * c + j)] += g[kk] * y[kk];
        }
      for (std::size_t k = 0; k < seg.size(); ++k)
        for (Index j = 0; j < c; ++j) {
          const Index kk = static_cast<Index>(k) * c + j;
          ga[kk] += y[kk] * (g[kk] - dot[static_cast<std::size_t>(seg[k] * c + j)]);
        }
    });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_SEGMENT(PREFIX, Scalar) \
  PREFIX template Var<Scalar> gather_rows<Scalar>(Var<Scalar>, std::span<const Index>); \
  PREFIX template Var<Scalar> gather_add_rows<Scalar>(Var<Scalar>, std::span<const Index>, Var<Scalar>, std::span<const Index>); \
  PREFIX template Var<Scalar> relu_gather_add_rows<Scalar>(Var<Scalar>, std::span<const Index>, Var<Scalar>, std::span<const Index>, Var<Scalar>); \
  PREFIX template Var<Scalar> scatter_add_rows<Scalar>(Var<Scalar>, std::span<const Index>, Index); \
  PREFIX template Var<Scalar> scatter_mean_rows<Scalar>(Var<Scalar>, std::span<const Index>, Index); \
  PREFIX template Var<Scalar> scatter_max_rows<Scalar>(Var<Scalar>, std::span<const Index>, Index); \
  PREFIX template Var<Scalar> segment_softmax<Scalar>(Var<Scalar>, std::span<const Index>, Index);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SEGMENT)

}  // namespace dyngraph::ad
