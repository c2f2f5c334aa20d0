#pragma once
/// \file
/// Matrix products: matmul (a b), matmul_nt (a b^T), linear (x W^T + bias, torch.nn.Linear's layout) and
/// linear_relu (max(linear, 0) as one node).
/// Forward and backward are whole-matrix GEMMs; backward accumulates (+=). Large products are split over the
/// intra-op threads (dyngraph/parallel/intra_op.hpp) along the rows or columns of their result, with the same
/// values bit for bit as on one thread.

#include <string>
#include <type_traits>

#include "dyngraph/autodiff/relu_mask.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {
namespace detail {

inline void check_inner(const char* op, Index left_cols, Index right_rows, const char* left, const char* right) {
  if (left_cols != right_rows)
    dyngraph::detail::throw_message<Error>(
        {op, ": inner dimensions differ (", left, " has ", left_cols, ", ", right, " has ", right_rows, ")"});
}

// What add_product does to each block of dst around adding its product: before, keep the block (accumulate),
// zero it (assign) or set every row to the bias's entries of the block's columns; after, optionally max(., 0).
// Plain data rather than callbacks, so that each pair of operand types instantiates add_product once. The block
// is a row-major block with unit inner stride (StridedRowBlock below); plain loops over its rows.
template <class Scalar>
struct ProductBlockSteps {
  bool zero = false;
  const RowMatrix<Scalar>* bias = nullptr;  // 1 x dst.cols(), or null
  bool relu = false;

  template <class Block>
  void before(Block& block, Index first_col) const {
    if (!zero && bias == nullptr) return;
    const Scalar* b = zero ? nullptr : bias->data() + first_col;
    for (Index i = 0; i < block.rows(); ++i) {
      Scalar* row = block.data() + i * block.outerStride();
      for (Index j = 0; j < block.cols(); ++j) row[j] = b != nullptr ? b[j] : Scalar(0);
    }
  }
  template <class Block>
  void after(Block& block) const {
    if (!relu) return;
    for (Index i = 0; i < block.rows(); ++i) {
      Scalar* row = block.data() + i * block.outerStride();
      for (Index j = 0; j < block.cols(); ++j) row[j] = relu_value(row[j]);
    }
  }
};

// The operand types every product here runs on: a dense block with unit inner stride as a Map of its storage
// order with a run-time outer stride (StridedMap), and the destination block as a row-major one
// (StridedRowBlock). Whole matrices, row or column blocks and transposes all become one of these, so Eigen's
// product code is instantiated once per pair of storage orders, not once per pair of expression types; the
// kernels and their summation order depend only on the storage orders, so the values are unchanged.
template <class Scalar, int Order>
using StridedMap =
    Eigen::Map<const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Order>, 0, Eigen::OuterStride<>>;
template <class Scalar>
using StridedRowBlock = Eigen::Map<RowMatrix<Scalar>, 0, Eigen::OuterStride<>>;

template <class Xpr>
auto strided(const Xpr& x) {
  static_assert(Xpr::InnerStrideAtCompileTime == 1,
                "strided: the operand's entries must be contiguous along its rows or columns");
  return StridedMap<typename Xpr::Scalar, Xpr::IsRowMajor ? Eigen::RowMajor : Eigen::ColMajor>(
      x.data(), x.rows(), x.cols(), Eigen::OuterStride<>(x.outerStride()));
}
template <class Block>
StridedRowBlock<typename std::decay_t<Block>::Scalar> strided_dst(Block&& block) {
  static_assert(std::decay_t<Block>::IsRowMajor && std::decay_t<Block>::InnerStrideAtCompileTime == 1,
                "strided_dst: the destination must be a block of a row-major matrix");
  return StridedRowBlock<typename std::decay_t<Block>::Scalar>(block.data(), block.rows(), block.cols(),
                                                              Eigen::OuterStride<>(block.outerStride()));
}

// One block of add_product: steps.before (first_col: dst's first column in the bias), dst += lhs * rhs,
// steps.after. Also the block step of linear_blocks (column_blocks.hpp).
template <class Scalar, int LhsOrder, int RhsOrder>
void add_block_product(StridedRowBlock<Scalar> dst, const StridedMap<Scalar, LhsOrder>& lhs,
                       const StridedMap<Scalar, RhsOrder>& rhs, const ProductBlockSteps<Scalar>& steps,
                       Index first_col) {
  steps.before(dst, first_col);
  dst.noalias() += lhs * rhs;
  steps.after(dst);
}

// dst += lhs * rhs on the intra-op threads, with `steps` around each block. Each part takes a block of dst's
// rows (of dst's columns when dst has too few rows to split, if parallel::split_products_by_columns), runs
// steps.before on it, adds its product and runs steps.after: the split never crosses the inner dimension, so
// every element is summed as by one whole-matrix GEMM.
template <class Scalar, int LhsOrder, int RhsOrder>
void add_strided_product(StridedRowBlock<Scalar> dst, const StridedMap<Scalar, LhsOrder>& lhs,
                         const StridedMap<Scalar, RhsOrder>& rhs, const ProductBlockSteps<Scalar>& steps) {
  const Index m = dst.rows(), n = dst.cols();
  const bool worthwhile = 2.0 * static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(lhs.cols()) >=
                          parallel::min_parallel_flops;
  if (m >= 2 * parallel::split_granule || n < 2 * parallel::split_granule || !parallel::split_products_by_columns) {
    parallel::parallel_ranges(m, parallel::split_granule, worthwhile, [&](Index r0, Index r1) {
      add_block_product(strided_dst(dst.middleRows(r0, r1 - r0)), strided(lhs.middleRows(r0, r1 - r0)), rhs, steps,
                        Index(0));
    });
  } else {
    parallel::parallel_ranges(n, parallel::split_granule, worthwhile, [&](Index c0, Index c1) {
      add_block_product(strided_dst(dst.middleCols(c0, c1 - c0)), lhs, strided(rhs.middleCols(c0, c1 - c0)), steps,
                        c0);
    });
  }
}
template <class Scalar, class Lhs, class Rhs>
void add_product(RowMatrix<Scalar>& dst, const Lhs& lhs, const Rhs& rhs, const ProductBlockSteps<Scalar>& steps) {
  add_strided_product(strided_dst(dst), strided(lhs), strided(rhs), steps);
}

// dst += lhs * rhs (accumulate) or dst = lhs * rhs (assign; Eigen's own assignment also zero-fills, then adds).
// dst: a whole row-major matrix, or a block of one as strided_dst gives it.
template <class Scalar, class Lhs, class Rhs>
void add_product(RowMatrix<Scalar>& dst, const Lhs& lhs, const Rhs& rhs) {
  add_product(dst, lhs, rhs, ProductBlockSteps<Scalar>{});
}
template <class Scalar, class Lhs, class Rhs>
void add_product(StridedRowBlock<Scalar> dst, const Lhs& lhs, const Rhs& rhs) {
  add_strided_product(dst, strided(lhs), strided(rhs), ProductBlockSteps<Scalar>{});
}
template <class Scalar, class Lhs, class Rhs>
void assign_product(RowMatrix<Scalar>& dst, const Lhs& lhs, const Rhs& rhs) {
  add_product(dst, lhs, rhs, ProductBlockSteps<Scalar>{.zero = true});
}

// The two gradient products of a product node, `left` adding into the gradient `left_grad` and `right` into
// `right_grad` (either may be null: not needed): concurrently as two tasks (parallel::parallel_tasks, each product
// whole on one thread) when both are needed, go to different matrices and are worth splitting, one after the
// other otherwise (each split as add_product splits it). Either way each product is summed as by one GEMM.
template <class Scalar, class Left, class Right>
void add_gradient_products(const RowMatrix<Scalar>* left_grad, const Left& left, const RowMatrix<Scalar>* right_grad,
                           const Right& right, double flops_each) {
  const bool both = left_grad != nullptr && right_grad != nullptr && left_grad != right_grad;
  parallel::parallel_tasks(2, both && 2.0 * flops_each >= parallel::min_parallel_flops, [&](Index task) {
    if (task == 0 && left_grad != nullptr) left();
    if (task == 1 && right_grad != nullptr) right();
  });
}

// 2 m n k: the flops of an m x k by k x n product.
inline double product_flops(Index m, Index n, Index k) {
  return 2.0 * static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k);
}

}  // namespace detail

/// a (n x k) times b (k x m) -> n x m.
template <class Scalar>
Var<Scalar> matmul(Var<Scalar> a, Var<Scalar> b) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "matmul");
  t.check_var(b, "matmul");
  detail::check_inner("matmul", a.cols(), b.rows(), "a cols", "b rows");
  const Index out = t.push_op(a.rows(), b.cols(), {a.id, b.id});
  detail::assign_product(t.value_mut(out), t.value(a.id), t.value(b.id));
  if (t.requires_grad(out)) {
    t.set_backward(out, [ia = a.id, ib = b.id, out](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      RowMatrix<Scalar>* ga = tp.requires_grad(ia) ? &tp.grad_acc(ia) : nullptr;
      RowMatrix<Scalar>* gb = tp.requires_grad(ib) ? &tp.grad_acc(ib) : nullptr;
      detail::add_gradient_products<Scalar>(
          ga, [&] { detail::add_product(*ga, g, tp.value(ib).transpose()); }, gb,
          [&] { detail::add_product(*gb, tp.value(ia).transpose(), g); },
          detail::product_flops(g.rows(), g.cols(), tp.value(ia).cols()));
    });
  }
  return t.var(out);
}

/// a (n x k) times b^T where b is m x k -> n x m (attention scores Q K^T without a transpose node).
template <class Scalar>
Var<Scalar> matmul_nt(Var<Scalar> a, Var<Scalar> b) {
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, "matmul_nt");
  t.check_var(b, "matmul_nt");
  detail::check_inner("matmul_nt", a.cols(), b.cols(), "a cols", "b cols");
  const Index out = t.push_op(a.rows(), b.rows(), {a.id, b.id});
  detail::assign_product(t.value_mut(out), t.value(a.id), t.value(b.id).transpose());
  if (t.requires_grad(out)) {
    t.set_backward(out, [ia = a.id, ib = b.id, out](Tape<Scalar>& tp) {
      const auto& g = tp.grad(out);
      RowMatrix<Scalar>* ga = tp.requires_grad(ia) ? &tp.grad_acc(ia) : nullptr;
      RowMatrix<Scalar>* gb = tp.requires_grad(ib) ? &tp.grad_acc(ib) : nullptr;
      detail::add_gradient_products<Scalar>(
          ga, [&] { detail::add_product(*ga, g, tp.value(ib)); }, gb,
          [&] { detail::add_product(*gb, g.transpose(), tp.value(ia)); },
          detail::product_flops(g.rows(), g.cols(), tp.value(ia).cols()));
    });
  }
  return t.var(out);
}

namespace detail {

// x W^T + bias (then max(., 0) if `relu`) as one node. The output starts as the broadcast bias and the GEMM adds
// into it, so it is written without a zero-fill and without a separate bias pass; the activation runs on the
// same rows right after. Backward: the activation's mask comes from the output (y > 0 iff x W^T + b > 0) and is applied to the
// node's gradient in place (relu_mask.hpp).
template <class Scalar>
Var<Scalar> linear_node(Var<Scalar> x, Var<Scalar> weight, Var<Scalar> bias, bool relu, const char* op) {
  Tape<Scalar>& t = *x.tape;
  t.check_var(x, op);
  t.check_var(weight, op);
  t.check_var(bias, op);
  detail::check_inner(op, x.cols(), weight.cols(), "x cols", "weight cols (in features)");
  if (bias.rows() != 1 || bias.cols() != weight.rows())
    dyngraph::detail::throw_message<Error>(
        {op, ": bias must be 1x", weight.rows(), ", got ", bias.rows(), "x", bias.cols()});
  const Index out = t.push_op(x.rows(), weight.rows(), {x.id, weight.id, bias.id});
  detail::add_product(t.value_mut(out), t.value(x.id), t.value(weight.id).transpose(),
                      detail::ProductBlockSteps<Scalar>{.bias = &t.value(bias.id), .relu = relu});
  if (t.requires_grad(out)) {
    t.set_backward(out, [ix = x.id, iw = weight.id, ib = bias.id, out, relu](Tape<Scalar>& tp) {
      const RowMatrix<Scalar>& g = relu ? detail::relu_masked_grad(tp, out) : tp.grad(out);
      RowMatrix<Scalar>* gx = tp.requires_grad(ix) ? &tp.grad_acc(ix) : nullptr;
      RowMatrix<Scalar>* gw = tp.requires_grad(iw) ? &tp.grad_acc(iw) : nullptr;
      RowMatrix<Scalar>* gb = tp.requires_grad(ib) ? &tp.grad_acc(ib) : nullptr;
      // The bias's column sums go with the weight's product (both read g by columns); the tasks stay apart from
      // each other's matrices (x being the bias variable too runs them one after the other).
      RowMatrix<Scalar>* const right = gb != nullptr && gb == gx ? gx : gw != nullptr ? gw : gb;
      detail::add_gradient_products<Scalar>(
          gx, [&] { detail::add_product(*gx, g, tp.value(iw)); }, right,
          [&] {
            if (gw != nullptr) detail::add_product(*gw, g.transpose(), tp.value(ix));
            if (gb != nullptr) gb->row(0) += g.colwise().sum();
          },
          detail::product_flops(g.rows(), g.cols(), tp.value(ix).cols()));
    });
  }
  return t.var(out);
}

}  // namespace detail

/// x (n x in) W^T + bias, with W out x in (torch layout) and bias 1 x out -> n x out.
template <class Scalar>
Var<Scalar> linear(Var<Scalar> x, Var<Scalar> weight, Var<Scalar> bias) {
  return detail::linear_node(x, weight, bias, false, "linear");
}

/// max(x W^T + bias, 0): relu(linear(x, weight, bias)) as one node (the same values and gradients, one pass
/// and one n x out matrix fewer). The gradient at exactly 0 is 0, as relu's.
template <class Scalar>
Var<Scalar> linear_relu(Var<Scalar> x, Var<Scalar> weight, Var<Scalar> bias) {
  return detail::linear_node(x, weight, bias, true, "linear_relu");
}

/// x (n x in) W^T with W out x in -> n x out (linear without bias).
template <class Scalar>
Var<Scalar> linear(Var<Scalar> x, Var<Scalar> weight) {
  return matmul_nt(x, weight);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_LINALG(PREFIX, Scalar) \
  PREFIX template Var<Scalar> matmul<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> matmul_nt<Scalar>(Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> linear<Scalar>(Var<Scalar>, Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> linear_relu<Scalar>(Var<Scalar>, Var<Scalar>, Var<Scalar>); \
  PREFIX template Var<Scalar> linear<Scalar>(Var<Scalar>, Var<Scalar>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_LINALG)

}  // namespace dyngraph::ad
