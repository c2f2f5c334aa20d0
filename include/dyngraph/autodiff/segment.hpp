#pragma once
/// \file
/// Row gathers and segment reductions for message passing: gather_rows, gather_add_rows (and
/// relu_gather_add_rows, the fused hidden layer of a split edge MLP), scatter_add_rows,
/// scatter_mean_rows, scatter_max_rows, segment_softmax and edge_attention (a graph Transformer's attention
/// over in-edges, with keys and values formed edge by edge from per-node, per-type and geometry terms). A "segment index" gives, for each row of the
/// source (an edge), the destination row (a node) in [0, num_segments). Indices are validated (dyngraph::Error
/// on an out-of-range index) and copied into the backward closure, so the caller's vector may die.
/// Empty segments give 0 rows of output values (and receive no gradient). Backward accumulates (+=).
///
/// Threads (parallel/intra_op.hpp), when large enough: a loop that writes one row per edge or per node is split
/// by those rows; a scatter-add into shared rows (the backward of the gathers, scatter_add_rows' forward) is
/// split by columns, each part adding its columns of every row in row order; so values and gradients are the
/// same at any thread count, bit for bit. segment_softmax and scatter_mean_rows' forward run on the calling
/// thread; edge_attention: see there.

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <type_traits>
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

/// Column granule of the loops split by columns below: 16 entries (a 64-byte cache line of floats), so two parts
/// rarely write one line.
inline constexpr Index column_granule = 16;

/// dst row k += src row index[k], for rows k in [k0, k1) (row-major rows of width c). Accumulates.
template <class Scalar>
void add_gathered_rows(const Scalar* src, std::span<const Index> index, Scalar* dst, Index c, Index k0, Index k1) {
  for (Index k = k0; k < k1; ++k) {
    const Scalar* from = src + index[static_cast<std::size_t>(k)] * c;
    Scalar* to = dst + k * c;
    for (Index j = 0; j < c; ++j) to[j] += from[j];
  }
}

/// dst row index[k] += src row k, for every k in order, in columns [j0, j1) only: src has rows of width c; dst's
/// rows are dst_stride apart (a column block of a wider matrix when dst_stride > c). Accumulates. Parts that own
/// disjoint column ranges may run concurrently: each entry of dst receives its rows in the same order as in one
/// call over all columns.
template <class Scalar>
void add_scattered_rows(const Scalar* src, std::span<const Index> index, Scalar* dst, Index c, Index dst_stride,
                        Index j0, Index j1) {
  for (std::size_t k = 0; k < index.size(); ++k) {
    const Scalar* from = src + static_cast<Index>(k) * c;
    Scalar* to = dst + index[k] * dst_stride;
    for (Index j = j0; j < j1; ++j) to[j] += from[j];
  }
}

/// add_scattered_rows over all c columns, split by columns over the intra-op threads when large enough.
template <class Scalar>
void scatter_rows_by_columns(const Scalar* src, std::span<const Index> index, Scalar* dst, Index c, Index dst_stride) {
  parallel::parallel_ranges(c, column_granule, static_cast<Index>(index.size()) * c >= parallel::min_parallel_elements,
                            [&](Index j0, Index j1) { add_scattered_rows(src, index, dst, c, dst_stride, j0, j1); });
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
    parallel::parallel_ranges(m, 1, m * c >= parallel::min_parallel_elements, [&](Index k0, Index k1) {
      for (Index k = k0; k < k1; ++k) {
        const Scalar* src = x + index[static_cast<std::size_t>(k)] * c;
        for (Index j = 0; j < c; ++j) y[k * c + j] = src[j];
      }
    });
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = a.id, out, idx = std::vector<Index>(index.begin(), index.end()), c](Tape<Scalar>& tp) {
      detail::scatter_rows_by_columns(tp.grad(out).data(), std::span<const Index>(idx), tp.grad_acc(ia).data(), c, c);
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
/// and b, and adds it into c (assigns it when it is c's first contribution: Tape::grad_target).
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
      // The ReLU's mask is applied to the node's own gradient in place (consumed after this closure, as in
      // relu_masked_grad), inside the parts below.
      Scalar* masked = relu ? tp.grad_acc(out).data() : nullptr;
      const Scalar* g = relu ? masked : tp.grad(out).data();
      const Scalar* y = tp.value(out).data();
      const std::span<const Index> all(indices);
      const Index m = static_cast<Index>(indices.size() / 2);
      // The gradients to fill, null where none is needed (grad_acc allocates: called here, not in the parts).
      const auto acc = [&](Index id) { return id >= 0 && tp.requires_grad(id) ? &tp.grad_acc(id) : nullptr; };
      RowMatrix<Scalar> *ga = acc(id_a), *gb = acc(id_b), *gc = nullptr;
      // The per-edge term's gradient is g itself: assigned when it is the first contribution (Tape::grad_target).
      bool assign_c = false;
      if (ic >= 0 && tp.requires_grad(ic)) {
        const auto target = tp.grad_target(ic);
        gc = &target.grad;
        assign_c = target.assign;
      }
      // Split by columns of g: a part adds its columns of every edge, in edge order, so each gradient entry
      // receives the same terms in the same order at any thread count. Unless two of the targets are one matrix
      // whose blocks partly overlap (a part's columns would then meet another part's).
      const auto overlap = [&](const RowMatrix<Scalar>* x, Index col_x, const RowMatrix<Scalar>* z, Index col_z) {
        return x != nullptr && x == z && col_x != col_z && std::abs(col_x - col_z) < width;
      };
      const bool disjoint = !overlap(ga, col_a, gb, col_b) && !overlap(ga, col_a, gc, 0) && !overlap(gb, col_b, gc, 0);
      parallel::parallel_ranges(width, column_granule, disjoint && m * width >= parallel::min_parallel_elements,
                                [&](Index j0, Index j1) {
        if (relu)
          for (Index k = 0; k < m * width; k += width)
            for (Index j = j0; j < j1; ++j)
              if (!(y[k + j] > Scalar(0))) masked[k + j] = Scalar(0);
        if (ga != nullptr) add_scattered_rows<Scalar>(g, all.first(static_cast<std::size_t>(m)), ga->data() + col_a,
                                                      width, ga->cols(), j0, j1);
        if (gb != nullptr) add_scattered_rows<Scalar>(g, all.last(static_cast<std::size_t>(m)), gb->data() + col_b,
                                                      width, gb->cols(), j0, j1);
        if (gc != nullptr) {
          Scalar* to = gc->data();
          for (Index k = 0; k < m * width; k += width)
            for (Index j = j0; j < j1; ++j) add_grad_term(to[k + j], assign_c, g[k + j]);
        }
      });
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
    detail::scatter_rows_by_columns(t.value(src.id).data(), segment, ym.data(), c, c);
  }
  if (t.requires_grad(out))
    t.set_backward(out, [ia = src.id, out, seg = std::vector<Index>(segment.begin(), segment.end()), c](
                            Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      const Index e = static_cast<Index>(seg.size());
      parallel::parallel_ranges(e, 1, e * c >= parallel::min_parallel_elements, [&](Index k0, Index k1) {
        detail::add_gathered_rows(g, std::span<const Index>(seg), ga, c, k0, k1);
      });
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
      const Index e = static_cast<Index>(seg.size());
      // Each edge's row is its own: split by edges.
      parallel::parallel_ranges(e, 1, e * c >= parallel::min_parallel_elements, [&](Index k0, Index k1) {
        for (Index k = k0; k < k1; ++k) {
          const Index s = seg[static_cast<std::size_t>(k)];
          const Scalar w = inv_count[static_cast<std::size_t>(s)];
          const Scalar* gs = g + s * c;
          Scalar* dst = ga + k * c;
          for (Index j = 0; j < c; ++j) dst[j] += gs[j] * w;
        }
      });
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
    std::vector<Index> first(static_cast<std::size_t>(num_segments), -1);  // each segment's first row, -1: empty
    for (Index k = e - 1; k >= 0; --k) first[static_cast<std::size_t>(segment[static_cast<std::size_t>(k)])] = k;
    // Columns [j0, j1) of every row: the parts of a split own disjoint columns, and each entry sees the same
    // comparisons in the same order at any thread count.
    parallel::parallel_ranges(c, detail::column_granule, e * c >= parallel::min_parallel_elements,
                              [&](Index j0, Index j1) {
      for (Index k = 0; k < e; ++k) {
        const Index s = segment[static_cast<std::size_t>(k)];
        const Scalar* from = x + k * c;
        Scalar* to = y + s * c;
        Index* a = with_grad ? arg.data() + s * c : nullptr;
        if (first[static_cast<std::size_t>(s)] == k) {
          for (Index j = j0; j < j1; ++j) to[j] = from[j];
          if (a != nullptr)
            for (Index j = j0; j < j1; ++j) a[j] = k;
        } else if (a != nullptr) {
          for (Index j = j0; j < j1; ++j)
            if (from[j] > to[j]) {
              to[j] = from[j];
              a[j] = k;
            }
        } else {
          for (Index j = j0; j < j1; ++j) to[j] = from[j] > to[j] ? from[j] : to[j];
        }
      }
      for (Index s = 0; s < num_segments; ++s)
        if (first[static_cast<std::size_t>(s)] < 0) {
          for (Index j = j0; j < j1; ++j) y[s * c + j] = Scalar(0);
          if (with_grad)
            for (Index j = j0; j < j1; ++j) arg[static_cast<std::size_t>(s * c + j)] = -1;
        }
    });
  }
  if (with_grad)
    t.set_backward(out, [ia = src.id, out, arg = std::move(arg), c, num_segments](Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* ga = tp.grad_acc(ia).data();
      // Entry (s, j) adds into (arg, j) with arg a row of segment s: no two entries meet, so split by segments.
      parallel::parallel_ranges(num_segments, 1, num_segments * c >= parallel::min_parallel_elements,
                                [&](Index s0, Index s1) {
        for (Index s = s0; s < s1; ++s)
          for (Index j = 0; j < c; ++j) {
            const Index from = arg[static_cast<std::size_t>(s * c + j)];
            if (from >= 0) ga[from * c + j] += g[s * c + j];
          }
      });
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

/// One side (keys or values) of edge_attention: edge e's d-vector is
///     node(sender[e], :) + type(type[e], :) + geometry(e, :) position^T
/// with node S x d (one row per sender), type T x d (one row per edge type) and position d x p (the weight of a
/// bias-free nn::Linear from the p geometry features to d, out x in).
template <class Scalar>
struct AttentionTerms {
  Var<Scalar> node;
  Var<Scalar> type;
  Var<Scalar> position;
};

/// The E edges of edge_attention: for each edge its destination (a row of the queries), its sender (a row of
/// both sides' node terms), its type (a row of both sides' type terms) and its geometry row (geometry is E x p).
template <class Scalar>
struct AttentionEdges {
  std::span<const Index> dst;
  std::span<const Index> sender;
  std::span<const Index> type;
  Var<Scalar> geometry;
};

namespace detail {

// The arithmetic of edge_attention: double for float inputs (each edge's key and value, the scores, the softmax
// and the weighted sums are formed in double and rounded once, into the float result), Scalar otherwise.
template <class Scalar>
using AttentionWide = std::conditional_t<std::is_same_v<Scalar, float>, double, Scalar>;

// Edge e's vector of one side of edge_attention into out (d entries): (node row + type row) + the geometry
// term, whose d entries are built in `position` (scratch, d entries) from position_t (p x d, the transpose).
template <class Scalar, class Wide>
void attention_term(const Scalar* node_row, const Scalar* type_row, const Scalar* geometry_row,
                    const Scalar* position_t, Index p, Index d, Wide* position, Wide* out) {
  for (Index c = 0; c < d; ++c) position[c] = Wide(0);
  for (Index q = 0; q < p; ++q) {
    const Wide g = geometry_row[q];
    const Scalar* w = position_t + q * d;
    for (Index c = 0; c < d; ++c) position[c] += g * static_cast<Wide>(w[c]);
  }
  for (Index c = 0; c < d; ++c)
    out[c] = (static_cast<Wide>(node_row[c]) + static_cast<Wide>(type_row[c])) + position[c];
}

// sum_j a[j] b[j] over n entries (in the wider of the two types), in 16 independent lanes added pairwise at the
// end (so the compiler vectorises it without reassociating anything itself: the same order at any thread count).
template <class A, class B>
auto lane_dot(const A* a, const B* b, Index n) {
  using Wide = decltype(A() * B());
  constexpr Index lanes = 16;
  Wide acc[lanes] = {};
  Index j = 0;
  for (; j + lanes <= n; j += lanes)
    for (Index l = 0; l < lanes; ++l) acc[l] += static_cast<Wide>(a[j + l]) * static_cast<Wide>(b[j + l]);
  Wide tail = Wide(0);
  for (; j < n; ++j) tail += static_cast<Wide>(a[j]) * static_cast<Wide>(b[j]);
  for (Index width = lanes / 2; width > 0; width /= 2)
    for (Index l = 0; l < width; ++l) acc[l] += acc[l + width];
  return acc[0] + tail;
}

// The edges of each destination, grouped (a stable counting sort): the edges into destination i are
// order[offset[i]] .. order[offset[i + 1] - 1], in their original order.
struct DestinationEdges {
  std::vector<Index> offset;
  std::vector<Index> order;
};

inline DestinationEdges group_by_destination(std::span<const Index> dst, Index num_dst) {
  DestinationEdges g;
  g.offset.assign(static_cast<std::size_t>(num_dst + 1), 0);
  for (Index i : dst) ++g.offset[static_cast<std::size_t>(i + 1)];
  for (Index i = 0; i < num_dst; ++i) g.offset[static_cast<std::size_t>(i + 1)] += g.offset[static_cast<std::size_t>(i)];
  g.order.resize(dst.size());
  std::vector<Index> next(g.offset.begin(), g.offset.end() - 1);
  for (std::size_t e = 0; e < dst.size(); ++e) g.order[static_cast<std::size_t>(next[static_cast<std::size_t>(dst[e])]++)] = static_cast<Index>(e);
  return g;
}

template <class Scalar>
void check_attention_args(Var<Scalar> queries, const AttentionTerms<Scalar>& key, const AttentionTerms<Scalar>& value,
                          const AttentionEdges<Scalar>& edges, Index heads) {
  const char* op = "edge_attention";
  Tape<Scalar>& t = *queries.tape;
  for (const Var<Scalar>& v : {queries, key.node, key.type, key.position, value.node, value.type, value.position,
                               edges.geometry})
    t.check_var(v, op);
  const Index d = queries.cols(), e = static_cast<Index>(edges.dst.size()), p = edges.geometry.cols();
  const auto fail = [&](const std::string& what) { throw Error(std::string(op) + ": " + what); };
  if (heads <= 0 || d % heads != 0)
    fail("heads = " + std::to_string(heads) + " must be positive and divide the " + std::to_string(d) +
         " query columns");
  if (static_cast<Index>(edges.sender.size()) != e || static_cast<Index>(edges.type.size()) != e ||
      edges.geometry.rows() != e)
    fail("dst has " + std::to_string(e) + " entries, sender " + std::to_string(edges.sender.size()) + ", type " +
         std::to_string(edges.type.size()) + ", geometry " + std::to_string(edges.geometry.rows()) +
         " rows (one per edge each)");
  for (const auto* side : {&key, &value}) {
    const char* name = side == &key ? "key" : "value";
    if (side->node.cols() != d || side->type.cols() != d || side->position.rows() != d || side->position.cols() != p)
      fail(std::string(name) + " terms are node " + std::to_string(side->node.rows()) + "x" +
           std::to_string(side->node.cols()) + ", type " + std::to_string(side->type.rows()) + "x" +
           std::to_string(side->type.cols()) + ", position " + std::to_string(side->position.rows()) + "x" +
           std::to_string(side->position.cols()) + "; expected S x " + std::to_string(d) + ", T x " +
           std::to_string(d) + ", " + std::to_string(d) + " x " + std::to_string(p));
  }
  check_indices(edges.dst, queries.rows(), op, "dst");
  check_indices(edges.sender, std::min(key.node.rows(), value.node.rows()), op, "sender");
  check_indices(edges.type, std::min(key.type.rows(), value.type.rows()), op, "type");
}

}  // namespace detail

/// Multi-head attention of every destination over its in-edges, as one tape node:
///     k_e = key's vector of edge e, v_e = value's vector of edge e (AttentionTerms),
///     alpha_e,h = softmax over the edges e' with dst[e'] = i of  scale * q_i,h . k_e',h
///     out(i, :) = sum over those e of alpha_e,h v_e,h
/// where x_h is head h's block of d / heads columns and queries is N x d -> N x d. It is the composition
/// scatter_add_rows(mul(v, spread(segment_softmax(scale * head_sums(mul(gather_rows(queries, dst), k)), dst, N))),
/// dst, N) with k = add(gather_add_rows(key.node, sender, key.type, type), linear(geometry, key.position)) (and v
/// alike), without any E x d matrix: each edge's key and value are formed in a d-sized buffer when they are
/// used (twice each with a gradient: forward and backward), and only the E x heads attention weights are kept.
/// A destination's softmax runs over its own edges (their scores in a buffer of its in-degree x heads): max,
/// exponentials, their sum, as segment_softmax; the weighted values are summed in edge order from 0, as
/// scatter_add_rows. For float inputs all of it is computed in double and each result entry rounded once to
/// float (so it is more exact than the float composition, whose every step rounds); for double the rounding
/// differs from the composition's only in the order of the dot products' and geometry terms' sums. A
/// destination without edges gets a zero row (and passes no gradient). Every input may require a gradient;
/// backward accumulates (+=), in double for float inputs as well (each gradient row rounded once per edge).
/// Threads: the forward pass splits the destinations over the intra-op threads (each writes its own rows).
/// Backward runs in two passes: by destinations (the softmax's backward, the queries' and the geometry's
/// gradients, each edge's gradient of its key and value into a buffer of E x d, in double for float inputs), then
/// by columns (those buffers added into the shared sender and type rows and the position weights, each part
/// its columns of every edge, in the order of one thread). So values and gradients are the same at any thread
/// count, bit for bit.
/// Throws dyngraph::Error unless every variable is on one tape, heads divides d, the node and type terms have d
/// columns, the position weights are d x p for a geometry of E x p, every index list has E entries, and every
/// index lies inside its matrix (dst in the queries' rows, sender in both node terms', type in both type terms').
template <class Scalar>
Var<Scalar> edge_attention(Var<Scalar> queries, const AttentionTerms<Scalar>& key, const AttentionTerms<Scalar>& value,
                           const AttentionEdges<Scalar>& edges, Index heads, Scalar scale) {
  detail::check_attention_args(queries, key, value, edges, heads);
  Tape<Scalar>& t = *queries.tape;
  const Index n = queries.rows(), d = queries.cols(), e = static_cast<Index>(edges.dst.size());
  const Index p = edges.geometry.cols(), dh = d / heads;
  const Index out = t.push_op(n, d, std::vector<Index>{queries.id, key.node.id, key.type.id, key.position.id,
                                                       value.node.id, value.type.id, value.position.id,
                                                       edges.geometry.id});
  detail::DestinationEdges groups = detail::group_by_destination(edges.dst, n);
  using Wide = detail::AttentionWide<Scalar>;
  std::vector<Wide> alpha(static_cast<std::size_t>(e * heads));  // edge order[k]'s weights at row k
  {
    const RowMatrix<Scalar> key_position_t = t.value(key.position.id).transpose();
    const RowMatrix<Scalar> value_position_t = t.value(value.position.id).transpose();
    const Scalar* q = t.value(queries.id).data();
    const Scalar* geometry = t.value(edges.geometry.id).data();
    const Scalar *key_node = t.value(key.node.id).data(), *key_type = t.value(key.type.id).data();
    const Scalar *value_node = t.value(value.node.id).data(), *value_type = t.value(value.type.id).data();
    Scalar* y = t.value_mut(out).data();
    parallel::parallel_ranges(n, 1, e * d >= parallel::min_parallel_elements, [&](Index i0, Index i1) {
      std::vector<Wide> scratch(static_cast<std::size_t>(3 * d));
      Wide *term = scratch.data(), *position = scratch.data() + d, *sum = scratch.data() + 2 * d;
      for (Index i = i0; i < i1; ++i) {
        const Index begin = groups.offset[static_cast<std::size_t>(i)], end = groups.offset[static_cast<std::size_t>(i + 1)];
        Scalar* yi = y + i * d;
        if (begin == end) {  // a row with edges is assigned below, so only an empty one is filled
          for (Index c = 0; c < d; ++c) yi[c] = Scalar(0);
          continue;
        }
        for (Index c = 0; c < d; ++c) sum[c] = Wide(0);
        const Scalar* qi = q + i * d;
        for (Index k = begin; k < end; ++k) {
          const Index edge = groups.order[static_cast<std::size_t>(k)];
          const std::size_t ue = static_cast<std::size_t>(edge);
          detail::attention_term(key_node + edges.sender[ue] * d, key_type + edges.type[ue] * d, geometry + edge * p,
                                 key_position_t.data(), p, d, position, term);
          for (Index h = 0; h < heads; ++h)
            alpha[static_cast<std::size_t>(k * heads + h)] =
                static_cast<Wide>(scale) * detail::lane_dot(qi + h * dh, term + h * dh, dh);
        }
        for (Index h = 0; h < heads; ++h) {
          Wide mx = -std::numeric_limits<Wide>::infinity();
          for (Index k = begin; k < end; ++k) mx = std::max(mx, alpha[static_cast<std::size_t>(k * heads + h)]);
          Wide den = Wide(0);
          for (Index k = begin; k < end; ++k) {
            Wide& a = alpha[static_cast<std::size_t>(k * heads + h)];
            a = std::exp(a - mx);
            den += a;
          }
          for (Index k = begin; k < end; ++k) alpha[static_cast<std::size_t>(k * heads + h)] /= den;
        }
        for (Index k = begin; k < end; ++k) {
          const Index edge = groups.order[static_cast<std::size_t>(k)];
          const std::size_t ue = static_cast<std::size_t>(edge);
          detail::attention_term(value_node + edges.sender[ue] * d, value_type + edges.type[ue] * d,
                                 geometry + edge * p, value_position_t.data(), p, d, position, term);
          for (Index h = 0; h < heads; ++h) {
            const Wide a = alpha[static_cast<std::size_t>(k * heads + h)];
            for (Index c = h * dh; c < (h + 1) * dh; ++c) sum[c] += term[c] * a;
          }
        }
        for (Index c = 0; c < d; ++c) yi[c] = static_cast<Scalar>(sum[c]);
      }
    });
  }
  if (t.requires_grad(out)) {
    // The sender and type of edge order[k] at k (the caller's spans may die).
    std::vector<Index> sender(static_cast<std::size_t>(e)), type(static_cast<std::size_t>(e));
    for (Index k = 0; k < e; ++k) {
      const std::size_t ue = static_cast<std::size_t>(groups.order[static_cast<std::size_t>(k)]);
      sender[static_cast<std::size_t>(k)] = edges.sender[ue];
      type[static_cast<std::size_t>(k)] = edges.type[ue];
    }
    t.set_backward(out, [ids = std::array<Index, 8>{queries.id, key.node.id, key.type.id, key.position.id,
                                                    value.node.id, value.type.id, value.position.id, edges.geometry.id},
                         out, n, d, dh, p, heads, scale, groups = std::move(groups), alpha = std::move(alpha),
                         sender = std::move(sender), type = std::move(type)](Tape<Scalar>& tp) {
      const auto [iq, ikn, ikt, ikp, ivn, ivt, ivp, ig] = ids;
      const RowMatrix<Scalar> key_position_t = tp.value(ikp).transpose();
      const RowMatrix<Scalar> value_position_t = tp.value(ivp).transpose();
      const Scalar* g = tp.grad(out).data();
      const Scalar* q = tp.value(iq).data();
      const Scalar* geometry = tp.value(ig).data();
      const Scalar *key_node = tp.value(ikn).data(), *key_type = tp.value(ikt).data();
      const Scalar *value_node = tp.value(ivn).data(), *value_type = tp.value(ivt).data();
      // A gradient pointer per input, null where none is needed (grad_acc allocates on first use).
      const auto acc = [&](Index id) { return tp.requires_grad(id) ? tp.grad_acc(id).data() : nullptr; };
      Scalar *dq = acc(iq), *dkn = acc(ikn), *dkt = acc(ikt), *dvn = acc(ivn), *dvt = acc(ivt), *dg = acc(ig);
      const bool want_dkp = tp.requires_grad(ikp), want_dvp = tp.requires_grad(ivp);
      const bool keys_side = dq || dkn || dkt || want_dkp || dg;
      const bool scatter_values = dvn || dvt || want_dvp, scatter_keys = dkn || dkt || want_dkp;
      const Index e = static_cast<Index>(groups.order.size());
      const bool worthwhile = e * d >= parallel::min_parallel_elements;
      RowMatrix<Wide> dkp_t = RowMatrix<Wide>::Zero(want_dkp ? p : 0, d);
      RowMatrix<Wide> dvp_t = RowMatrix<Wide>::Zero(want_dvp ? p : 0, d);
      // Edge order[k]'s gradient of its value and key vectors at row k, for the second pass.
      std::vector<Wide> dvalue(static_cast<std::size_t>(scatter_values ? e * d : 0));
      std::vector<Wide> dkey(static_cast<std::size_t>(scatter_keys ? e * d : 0));
      // First pass, split by destinations (each writes its rows of dq, its edges' rows of dg, dvalue and dkey):
      // the softmax's backward and the per-edge gradients. Not split when dq and dg are one matrix.
      parallel::parallel_ranges(n, 1, worthwhile && iq != ig, [&](Index i0, Index i1) {
        std::vector<Wide> scratch(static_cast<std::size_t>(4 * d));
        Wide *term = scratch.data(), *position = scratch.data() + d, *local = scratch.data() + 2 * d;
        Wide* dqi = scratch.data() + 3 * d;
        std::vector<Wide> dalpha;
        // Edge order[k]'s vector of one side (its node and type terms' rows, its position weight transposed) into
        // term.
        const auto form = [&](Index k, const Scalar* node, const Scalar* type_rows,
                              const RowMatrix<Scalar>& position_t) {
          const std::size_t uk = static_cast<std::size_t>(k);
          detail::attention_term(node + sender[uk] * d, type_rows + type[uk] * d, geometry + groups.order[uk] * p,
                                 position_t.data(), p, d, position, term);
        };
        // Where edge order[k]'s gradient of one side goes: its row of that side's buffer, or scratch.
        const auto dterm_of = [&](std::vector<Wide>& side, Index k) {
          return side.empty() ? local : side.data() + k * d;
        };
        // Adds dterm's geometry term into dg (edge order[k]'s row).
        const auto add_geometry = [&](Index k, const Wide* dterm, const RowMatrix<Scalar>& position_t) {
          const Index edge = groups.order[static_cast<std::size_t>(k)];
          for (Index r = 0; r < p; ++r)
            dg[edge * p + r] += static_cast<Scalar>(detail::lane_dot(dterm, position_t.data() + r * d, d));
        };
        for (Index i = i0; i < i1; ++i) {
          const Index begin = groups.offset[static_cast<std::size_t>(i)];
          const Index end = groups.offset[static_cast<std::size_t>(i + 1)];
          if (begin == end) continue;
          const Scalar* gi = g + i * d;
          const Scalar* qi = q + i * d;
          dalpha.assign(static_cast<std::size_t>((end - begin) * heads), Scalar(0));
          // Values: d alpha_e,h = g_i,h . v_e,h, and d v_e = alpha_e,h g_i,h.
          for (Index k = begin; k < end; ++k) {
            form(k, value_node, value_type, value_position_t);
            Wide* dterm = dterm_of(dvalue, k);
            for (Index h = 0; h < heads; ++h) {
              const Wide a = alpha[static_cast<std::size_t>(k * heads + h)];
              dalpha[static_cast<std::size_t>((k - begin) * heads + h)] = detail::lane_dot(gi + h * dh, term + h * dh, dh);
              for (Index c = h * dh; c < (h + 1) * dh; ++c) dterm[c] = a * gi[c];
            }
            if (dg != nullptr) add_geometry(k, dterm, value_position_t);
          }
          if (!keys_side) continue;
          // Scores: d s_e,h = alpha_e,h (d alpha_e,h - sum_e' alpha_e',h d alpha_e',h), times scale for q . k.
          for (Index h = 0; h < heads; ++h) {
            Wide dot = Wide(0);
            for (Index k = begin; k < end; ++k)
              dot += alpha[static_cast<std::size_t>(k * heads + h)] * dalpha[static_cast<std::size_t>((k - begin) * heads + h)];
            for (Index k = begin; k < end; ++k) {
              Wide& da = dalpha[static_cast<std::size_t>((k - begin) * heads + h)];
              da = static_cast<Wide>(scale) * alpha[static_cast<std::size_t>(k * heads + h)] * (da - dot);
            }
          }
          for (Index c = 0; c < d; ++c) dqi[c] = Wide(0);
          for (Index k = begin; k < end; ++k) {
            form(k, key_node, key_type, key_position_t);
            Wide* dterm = dterm_of(dkey, k);
            for (Index h = 0; h < heads; ++h) {
              const Wide ds = dalpha[static_cast<std::size_t>((k - begin) * heads + h)];
              for (Index c = h * dh; c < (h + 1) * dh; ++c) {
                dqi[c] += ds * term[c];
                dterm[c] = ds * static_cast<Wide>(qi[c]);
              }
            }
            if (dg != nullptr) add_geometry(k, dterm, key_position_t);
          }
          if (dq != nullptr)
            for (Index c = 0; c < d; ++c) dq[i * d + c] += static_cast<Scalar>(dqi[c]);
        }
      });
      // Second pass, split by columns: the per-edge gradients added into the shared sender and type rows and the
      // position weights, a part's columns of every edge in the order of one pass (destination by destination,
      // a destination's values before its keys).
      if (scatter_values || scatter_keys)
        parallel::parallel_ranges(d, detail::column_granule, worthwhile, [&](Index c0, Index c1) {
          const auto scatter = [&](const Wide* dterm, Index k, Scalar* dnode, Scalar* dtype, RowMatrix<Wide>& dpos_t) {
            const std::size_t uk = static_cast<std::size_t>(k);
            if (dnode != nullptr)
              for (Index c = c0; c < c1; ++c) dnode[sender[uk] * d + c] += static_cast<Scalar>(dterm[c]);
            if (dtype != nullptr)
              for (Index c = c0; c < c1; ++c) dtype[type[uk] * d + c] += static_cast<Scalar>(dterm[c]);
            for (Index r = 0; r < dpos_t.rows(); ++r) {
              const Wide gr = geometry[groups.order[uk] * p + r];
              Wide* row = dpos_t.data() + r * d;
              for (Index c = c0; c < c1; ++c) row[c] += gr * dterm[c];
            }
          };
          for (Index i = 0; i < n; ++i) {
            const Index begin = groups.offset[static_cast<std::size_t>(i)];
            const Index end = groups.offset[static_cast<std::size_t>(i + 1)];
            if (scatter_values)
              for (Index k = begin; k < end; ++k) scatter(dvalue.data() + k * d, k, dvn, dvt, dvp_t);
            if (scatter_keys)
              for (Index k = begin; k < end; ++k) scatter(dkey.data() + k * d, k, dkn, dkt, dkp_t);
          }
        });
      if (want_dkp) tp.grad_acc(ikp) += dkp_t.transpose().template cast<Scalar>();
      if (want_dvp) tp.grad_acc(ivp) += dvp_t.transpose().template cast<Scalar>();
    });
  }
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
  PREFIX template Var<Scalar> segment_softmax<Scalar>(Var<Scalar>, std::span<const Index>, Index); \
  PREFIX template struct AttentionTerms<Scalar>; \
  PREFIX template struct AttentionEdges<Scalar>; \
  PREFIX template Var<Scalar> edge_attention<Scalar>(Var<Scalar>, const AttentionTerms<Scalar>&, \
                                                     const AttentionTerms<Scalar>&, const AttentionEdges<Scalar>&, \
                                                     Index, Scalar);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SEGMENT)

}  // namespace dyngraph::ad
