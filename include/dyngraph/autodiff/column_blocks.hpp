#pragma once
/// \file
/// Several linear maps of one input as ONE tape node, and a consumer that reads its column blocks in place.
///
/// linear_blocks(x, blocks): x (n x in) times every block's weight columns, side by side,
///     y = [x W_0[:, c_0 : c_0 + in)^T + b_0, x W_1[:, c_1 : c_1 + in)^T + b_1, ...]   -> n x (sum of out_k)
///   with max(., 0) on the blocks marked relu. Block k's columns of y start at the sum of the earlier blocks'
///   out_k (linear_blocks_offsets). Each block is its own GEMM, written into its column block of y and reading
///   the weight's columns in place: the same products as separate linear / linear_relu nodes on slice_cols of
///   the weights, without the weight-slice copies and with one node instead of two per block. (One GEMM over all
///   blocks was measured slower at ProgD's sizes, see docs/performance.md.) Values: each block as the product it
///   stands for; the gradient of x sums the blocks' contributions in block order.
///
/// relu_gather_add_blocks(a, a_col, ia, b, b_col, ib, c): out(e, :) = max(a(ia[e], a_col : a_col + w) +
///   b(ib[e], b_col : b_col + w) + c(e, :), 0) with w = c.cols(): relu_gather_add_rows on column blocks of a and
///   b (e.g. the receiver and sender blocks of a linear_blocks result), without copying the blocks out.
///
/// Backward accumulates (+=) into x, the weights' column ranges and the biases (linear_blocks), and into the
/// rows of a's and b's column blocks and into c (relu_gather_add_blocks). Gradients at exactly 0 after a ReLU
/// are 0, as relu's. linear_blocks' forward splits over the intra-op threads by rows of y (by blocks below
/// 2 x split_granule rows), never along `in`; its backward runs x's gradient and the weights' as two concurrent
/// tasks: bit-identical at any thread count. The blocks and index spans are
/// read during the call only (the indices are copied for backward).

#include <span>
#include <string>
#include <vector>

#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// One linear map of linear_blocks: x W[:, col0 : col0 + x.cols())^T (+ bias) (then max(., 0) if relu).
/// weight: out x (>= col0 + in), e.g. a parameter leaf; bias: 1 x out, or an invalid Var (no bias).
template <class Scalar>
struct WeightBlock {
  Var<Scalar> weight;
  Index col0 = 0;
  Var<Scalar> bias{};
  bool relu = false;
};

/// The first column of each block's result in linear_blocks(x, blocks), and the total width last
/// (blocks.size() + 1 entries).
template <class Scalar>
std::vector<Index> linear_blocks_offsets(std::span<const WeightBlock<Scalar>> blocks) {
  std::vector<Index> offsets{0};
  for (const WeightBlock<Scalar>& b : blocks) offsets.push_back(offsets.back() + b.weight.rows());
  return offsets;
}

/// x (n x in) -> n x (sum of the blocks' rows): see the file comment. Throws dyngraph::Error on an empty list,
/// a weight whose columns [col0, col0 + in) do not exist, or a bias that is not 1 x the block's rows.
template <class Scalar>
Var<Scalar> linear_blocks(Var<Scalar> x, std::span<const WeightBlock<Scalar>> blocks) {
  Tape<Scalar>& t = *x.tape;
  t.check_var(x, "linear_blocks");
  if (blocks.empty()) throw Error("linear_blocks: no weight blocks");
  const Index in = x.cols();
  const std::vector<Index> offsets = linear_blocks_offsets(blocks);
  std::vector<Index> parents{x.id};
  for (std::size_t k = 0; k < blocks.size(); ++k) {
    const WeightBlock<Scalar>& b = blocks[k];
    t.check_var(b.weight, "linear_blocks");
    if (b.col0 < 0 || b.col0 + in > b.weight.cols())
      dyngraph::detail::throw_message<Error>({"linear_blocks: block ", k, " reads weight columns [", b.col0, ", ",
                                              b.col0 + in, "), the weight has ", b.weight.cols()});
    parents.push_back(b.weight.id);
    if (!b.bias.valid()) continue;
    t.check_var(b.bias, "linear_blocks");
    if (b.bias.rows() != 1 || b.bias.cols() != b.weight.rows())
      dyngraph::detail::throw_message<Error>({"linear_blocks: the bias of block ", k, " must be 1x", b.weight.rows(),
                                              ", got ", b.bias.rows(), "x", b.bias.cols()});
    parents.push_back(b.bias.id);
  }
  const Index total = offsets.back(), n = x.rows();
  const Index out = t.push_op(n, total, parents);
  {
    RowMatrix<Scalar>& y = t.value_mut(out);
    const RowMatrix<Scalar>& xv = t.value(x.id);
    // Rows [r0, r1) of blocks [k0, k1): each block starts as its broadcast bias (or 0) and its GEMM adds into it,
    // reading the weight's columns in place; the ReLU runs on the same rows right after (add_product's block step,
    // on the same operand types as every other product).
    const auto run = [&](Index r0, Index r1, Index k0, Index k1) {
      for (Index k = k0; k < k1; ++k) {
        const WeightBlock<Scalar>& b = blocks[static_cast<std::size_t>(k)];
        const detail::ProductBlockSteps<Scalar> steps{
            .zero = !b.bias.valid(), .bias = b.bias.valid() ? &t.value(b.bias.id) : nullptr, .relu = b.relu};
        detail::add_block_product(detail::strided_dst(y.block(r0, offsets[static_cast<std::size_t>(k)], r1 - r0,
                                                              b.weight.rows())),
                                  detail::strided(xv.middleRows(r0, r1 - r0)),
                                  detail::strided(t.value(b.weight.id).middleCols(b.col0, in).transpose()), steps,
                                  Index(0));
      }
    };
    const Index num_blocks = static_cast<Index>(blocks.size());
    const bool worthwhile = 2.0 * static_cast<double>(n) * static_cast<double>(total) * static_cast<double>(in) >=
                            parallel::min_parallel_flops;
    // Split along rows, or along blocks when there are too few rows (never along `in`: the same sums as on one
    // thread).
    if (n >= 2 * parallel::split_granule || num_blocks == 1)
      parallel::parallel_ranges(n, parallel::split_granule, worthwhile,
                                [&](Index r0, Index r1) { run(r0, r1, 0, num_blocks); });
    else
      parallel::parallel_ranges(num_blocks, 1, worthwhile, [&](Index k0, Index k1) { run(0, n, k0, k1); });
  }
  if (t.requires_grad(out)) {
    struct Saved {
      Index weight, col0, bias, offset, rows;
      bool relu;
    };
    std::vector<Saved> saved;
    for (std::size_t k = 0; k < blocks.size(); ++k)
      saved.push_back({blocks[k].weight.id, blocks[k].col0, blocks[k].bias.valid() ? blocks[k].bias.id : Index(-1),
                       offsets[k], blocks[k].weight.rows(), blocks[k].relu});
    t.set_backward(out, [ix = x.id, out, in, saved = std::move(saved)](Tape<Scalar>& tp) {
      // The ReLU blocks' mask is applied to the node's own gradient in place (consumed after this closure, as in
      // relu_masked_grad).
      RowMatrix<Scalar>& g = tp.grad_acc(out);
      const RowMatrix<Scalar>& y = tp.value(out);
      for (const Saved& s : saved)
        if (s.relu)
          for (Index i = 0; i < g.rows(); ++i)
            for (Index j = s.offset; j < s.offset + s.rows; ++j)
              if (!(y(i, j) > Scalar(0))) g(i, j) = Scalar(0);
      // x's gradient (the blocks' contributions in block order) and the weights' and biases' (each weight's
      // product added into its column range in place) as two tasks (add_gradient_products), unless x is also one
      // of the weights or biases.
      RowMatrix<Scalar>* const gx = tp.requires_grad(ix) ? &tp.grad_acc(ix) : nullptr;
      RowMatrix<Scalar>* right = nullptr;  // one of the weights' or biases' gradients, or gx if x is one of them
      bool shares_x = false;
      for (const Saved& s : saved)
        for (const Index id : {s.weight, s.bias})
          if (id >= 0 && tp.requires_grad(id)) {
            right = &tp.grad_acc(id);
            shares_x = shares_x || (gx != nullptr && right == gx);
          }
      if (shares_x) right = gx;
      detail::add_gradient_products<Scalar>(
          gx,
          [&] {
            for (const Saved& s : saved)
              detail::add_product(*gx, g.middleCols(s.offset, s.rows), tp.value(s.weight).middleCols(s.col0, in));
          },
          right,
          [&] {
            for (const Saved& s : saved) {
              const auto gs = g.middleCols(s.offset, s.rows);
              if (tp.requires_grad(s.weight))
                detail::add_product(detail::strided_dst(tp.grad_acc(s.weight).middleCols(s.col0, in)), gs.transpose(),
                                    tp.value(ix));
              if (s.bias >= 0 && tp.requires_grad(s.bias)) tp.grad_acc(s.bias).row(0) += gs.colwise().sum();
            }
          },
          detail::product_flops(g.rows(), g.cols(), in));
    });
  }
  return t.var(out);
}

/// relu(a(ia[e], a_col : a_col + w) + b(ib[e], b_col : b_col + w) + c(e, :)) with w = c.cols() -> E x w (see the
/// file comment). a and b may be the same variable. Throws dyngraph::Error if the index lengths differ from
/// c's rows, a block does not fit in its matrix's columns, or an index is outside its matrix's rows.
template <class Scalar>
Var<Scalar> relu_gather_add_blocks(Var<Scalar> a, Index a_col, std::span<const Index> ia, Var<Scalar> b, Index b_col,
                                   std::span<const Index> ib, Var<Scalar> c) {
  const char* op = "relu_gather_add_blocks";
  Tape<Scalar>& t = *a.tape;
  t.check_var(a, op);
  t.check_var(b, op);
  t.check_var(c, op);
  const Index m = c.rows(), w = c.cols();
  if (static_cast<Index>(ia.size()) != m || static_cast<Index>(ib.size()) != m)
    dyngraph::detail::throw_message<Error>(
        {op, ": ia has ", ia.size(), " entries, ib ", ib.size(), ", c has ", m, " rows (one per entry)"});
  if (a_col < 0 || a_col + w > a.cols() || b_col < 0 || b_col + w > b.cols())
    dyngraph::detail::throw_message<Error>({op, ": the blocks of ", w, " columns at a column ", a_col, " and b column ",
                                            b_col, " do not fit in a (", a.cols(), " columns) and b (", b.cols(), ")"});
  detail::check_indices(ia, a.rows(), op, "ia");
  detail::check_indices(ib, b.rows(), op, "ib");
  return detail::gather_add_node<Scalar>({a, a_col, ia}, {b, b_col, ib}, w, &c, true);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_COLUMN_BLOCKS(PREFIX, Scalar)                                                    \
  PREFIX template struct WeightBlock<Scalar>;                                                                      \
  PREFIX template std::vector<Index> linear_blocks_offsets<Scalar>(std::span<const WeightBlock<Scalar>>);          \
  PREFIX template Var<Scalar> linear_blocks<Scalar>(Var<Scalar>, std::span<const WeightBlock<Scalar>>);            \
  PREFIX template Var<Scalar> relu_gather_add_blocks<Scalar>(Var<Scalar>, Index, std::span<const Index>,          \
                                                             Var<Scalar>, Index, std::span<const Index>, Var<Scalar>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_COLUMN_BLOCKS)

}  // namespace dyngraph::ad
