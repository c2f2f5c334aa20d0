#pragma once
/// \file
/// Neighbourhood aggregation over one relation's CSC edges.
///
/// `aggregate_neighbors(y, edges, op)` is the fused kernel for messages that depend on the source node only
/// (m_e = y[src(e)], e.g. y = linear(x_src)): it reads the source rows straight from y through the CSC
/// arrays and never materialises the E x F per-edge matrix that gather_rows + scatter_*_rows would build.
/// Forward and backward are plain loops over contiguous rows; memory is O(num_dst x F) (Max finds its argmax
/// again in backward instead of storing it).
///
///     Sum:  out(d) = sum over in-edges e of d of y(src(e))
///     Mean: out(d) = Sum / deg(d)                       (0 when deg(d) = 0)
///     Max:  out(d, c) = max over in-edges of y(src(e), c) (0 when deg(d) = 0; the gradient goes to the
///           first in-edge in CSC order attaining the maximum)
///
/// Shapes: y is num_src x F -> num_dst x F. Backward accumulates (+=) into y's gradient. The CSC offsets and
/// sources are copied into the backward closure, so `edges` may die before backward.

#include <algorithm>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/core/relation_store.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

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
    dyngraph::detail::throw_message<Error>(
        {"aggregate_neighbors: y has ", y.rows(), " rows, the relation has ", edges.num_src(), " source nodes"});
  struct Csc {
    std::vector<Index> offsets, src;
  };
  auto csc = std::make_shared<Csc>();
  csc->offsets.assign(edges.offsets().begin(), edges.offsets().end());
  csc->src.assign(edges.src().begin(), edges.src().end());
  const Index nd = edges.num_dst(), c = y.cols();
  const Index out = t.push_op(nd, c, {y.id});
  {
    const Scalar* x = t.value(y.id).data();
    auto& om = t.value_mut(out);
    om.setZero();
    Scalar* o = om.data();
    const Index* off = csc->offsets.data();
    const Index* src = csc->src.data();
    for (Index d = 0; d < nd; ++d) {
      Scalar* od = o + d * c;
      const Index b = off[d], e_end = off[d + 1];
      if (b == e_end) continue;
      if (op == Aggregation::Max) {
        const Scalar* first = x + src[b] * c;
        for (Index j = 0; j < c; ++j) od[j] = first[j];
        for (Index e = b + 1; e < e_end; ++e) {
          const Scalar* r = x + src[e] * c;
          for (Index j = 0; j < c; ++j) od[j] = r[j] > od[j] ? r[j] : od[j];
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
    t.set_backward(out, [iy = y.id, out, csc, op, nd, c](ad::Tape<Scalar>& tp) {
      const Scalar* g = tp.grad(out).data();
      Scalar* gy = tp.grad_acc(iy).data();
      const Index* off = csc->offsets.data();
      const Index* src = csc->src.data();
      if (op == Aggregation::Max) {
        // The argmax is found again instead of stored: the first in-edge whose value equals the maximum.
        const Scalar* x = tp.value(iy).data();
        const Scalar* o = tp.value(out).data();
        // First matching in-edge per column, found row by row (contiguous rows) with a branch-free select on
        // 32-bit offsets within the destination's edge range (vectorisable beside 32-bit floats). Scanning
        // backwards leaves the first match in CSC order; `deg` marks "no match".
        std::vector<std::int32_t> first(static_cast<std::size_t>(c));
        std::int32_t* f = first.data();
        for (Index d = 0; d < nd; ++d) {
          const Index b = off[d];
          const auto deg = static_cast<std::int32_t>(off[d + 1] - b);
          if (deg == 0) continue;
          const Scalar* od = o + d * c;
          const Scalar* gd = g + d * c;
          std::fill(first.begin(), first.end(), deg);
          for (std::int32_t k = deg - 1; k >= 0; --k) {
            const Scalar* r = x + src[b + k] * c;
            for (Index j = 0; j < c; ++j) f[j] = r[j] == od[j] ? k : f[j];
          }
          for (Index j = 0; j < c; ++j)
            if (f[j] < deg) gy[src[b + f[j]] * c + j] += gd[j];
        }
        return;
      }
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

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_MP_AGGREGATION(PREFIX, Scalar) \
  PREFIX template ad::Var<Scalar> aggregate_neighbors<Scalar>(ad::Var<Scalar>, const RelationStore<Scalar>&, Aggregation);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_AGGREGATION)

}  // namespace dyngraph::mp
