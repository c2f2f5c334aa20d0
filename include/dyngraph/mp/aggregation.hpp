#pragma once
/// \file
/// Neighbourhood aggregation over one relation's CSC edges.
///
/// `aggregate_neighbors(y, edges, op)` is the fused kernel for messages that depend on the source node only
/// (m_e = y[src(e)], e.g. y = linear(x_src)): it reads the source rows straight from y through the CSC
/// arrays and never materialises the E x F per-edge matrix that gather_rows + scatter_*_rows would build.
/// Forward and backward are plain loops over contiguous rows; memory is O(num_dst x F) (Max keeps one
/// argmax index per output entry).
///
///     Sum:  out(d) = sum over in-edges e of d of y(src(e))
///     Mean: out(d) = Sum / deg(d)                       (0 when deg(d) = 0)
///     Max:  out(d, c) = max over in-edges of y(src(e), c) (0 when deg(d) = 0; the gradient goes to the
///           first in-edge in CSC order attaining the maximum)
///
/// Shapes: y is num_src x F -> num_dst x F. Backward accumulates (+=) into y's gradient. The CSC offsets and
/// sources are copied into the backward closure, so `edges` may die before backward.

#include <memory>
#include <string>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/core/relation_store.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::mp {

/// How the messages of one relation are reduced at a destination node. Softmax is attention: a learned
/// score per edge, softmax over the destination's in-edges of that relation, weighted sum of messages.
enum class Aggregation { Sum, Mean, Max, Softmax };

/// The name of an aggregation ("sum", "mean", "max", "softmax").
inline const char* aggregation_name(Aggregation a) {
  switch (a) {
    case Aggregation::Sum:
      return "sum";
    case Aggregation::Mean:
      return "mean";
    case Aggregation::Max:
      return "max";
    case Aggregation::Softmax:
      return "softmax";
  }
  return "?";
}

/// Fused source-row aggregation (see the file comment). `op` is Sum, Mean or Max (Softmax needs per-edge
/// scores: throws dyngraph::Error). Throws if y.rows() != edges.num_src().
template <class Scalar>
ad::Var<Scalar> aggregate_neighbors(ad::Var<Scalar> y, const RelationStore<Scalar>& edges, Aggregation op) {
  ad::Tape<Scalar>& t = *y.tape;
  t.check_var(y, "aggregate_neighbors");
  if (op == Aggregation::Softmax) throw Error("aggregate_neighbors: softmax aggregation needs per-edge scores");
  if (y.rows() != edges.num_src())
    throw Error("aggregate_neighbors: y has " + std::to_string(y.rows()) + " rows, the relation has " +
                std::to_string(edges.num_src()) + " source nodes");
  struct Csc {
    std::vector<Index> offsets, src;
  };
  auto csc = std::make_shared<Csc>();
  csc->offsets.assign(edges.offsets().begin(), edges.offsets().end());
  csc->src.assign(edges.src().begin(), edges.src().end());
  const Index nd = edges.num_dst(), c = y.cols();
  const Index out = t.push_op(nd, c, {y.id});
  std::vector<Index> arg;
  {
    const Scalar* x = t.value(y.id).data();
    auto& om = t.value_mut(out);
    om.setZero();
    Scalar* o = om.data();
    const Index* off = csc->offsets.data();
    const Index* src = csc->src.data();
    if (op == Aggregation::Max) arg.assign(static_cast<std::size_t>(nd * c), -1);
    for (Index d = 0; d < nd; ++d) {
      Scalar* od = o + d * c;
      const Index b = off[d], e_end = off[d + 1];
      if (b == e_end) continue;
      if (op == Aggregation::Max) {
        Index* ad = arg.data() + d * c;
        const Scalar* first = x + src[b] * c;
        for (Index j = 0; j < c; ++j) {
          od[j] = first[j];
          ad[j] = src[b];
        }
        for (Index e = b + 1; e < e_end; ++e) {
          const Scalar* r = x + src[e] * c;
          for (Index j = 0; j < c; ++j)
            if (r[j] > od[j]) {
              od[j] = r[j];
              ad[j] = src[e];
            }
        }
        continue;
      }
      for (Index e = b; e < e_end; ++e) {
        const Scalar* r = x + src[e] * c;
        for (Index j = 0; j < c; ++j) od[j] += r[j];
      }
      if (op == Aggregation::Mean) {
        const Scalar inv = Scalar(1) / static_cast<Scalar>(e_end - b);
        for (Index j = 0; j < c; ++j) od[j] *= inv;
      }
    }
  }
  if (t.requires_grad(out))
    t.set_backward(out, [iy = y.id, out, csc, op, nd, c, arg = std::move(arg)](ad::Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* gy = tp.grad_acc(iy).data();
      if (op == Aggregation::Max) {
        for (Index q = 0; q < nd * c; ++q)
          if (arg[static_cast<std::size_t>(q)] >= 0) gy[arg[static_cast<std::size_t>(q)] * c + q % c] += g[q];
        return;
      }
      const Index* off = csc->offsets.data();
      const Index* src = csc->src.data();
      for (Index d = 0; d < nd; ++d) {
        const Index b = off[d], e_end = off[d + 1];
        if (b == e_end) continue;
        const Scalar w = op == Aggregation::Mean ? Scalar(1) / static_cast<Scalar>(e_end - b) : Scalar(1);
        const Scalar* gd = g + d * c;
        for (Index e = b; e < e_end; ++e) {
          Scalar* r = gy + src[e] * c;
          for (Index j = 0; j < c; ++j) r[j] += w * gd[j];
        }
      }
    });
  return t.var(out);
}

}  // namespace dyngraph::mp
