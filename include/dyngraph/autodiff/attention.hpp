#pragma once
/// \file
/// Scaled dot-product attention over many independent sequences and heads as ONE tape node
/// (torch.nn.functional.scaled_dot_product_attention semantics, batch_first, heads split by columns).
///
/// Layout: `batch` sequences of equal (padded) length stacked by rows. q is (batch * L) x (>= q_col + E),
/// k and v are (batch * S) x (...); the E = `embed_dim` columns starting at q_col / k_col / v_col are used
/// (so one packed Q|K|V projection needs no slicing). Head h uses columns [h * E/heads, (h + 1) * E/heads).
/// Output: (batch * L) x E, heads concatenated along columns.
/// Masks (true = blocked, torch's boolean convention): key_padding is batch x S, attention is L x S.
/// A query row whose keys are all blocked gets zero output and zero gradient (torch gives NaN there).
/// Memory: keeps the attention probabilities (batch * heads * L * S scalars) for backward when recording.
/// Backward accumulates (+=) into q, k and v; per (sequence, head) it is four small GEMMs.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dyngraph/autodiff/mask.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

/// Where the sequences, heads and columns are (see file comment).
struct AttentionLayout {
  Index batch = 1;       ///< number of independent sequences
  Index heads = 1;       ///< number of heads; must divide embed_dim
  Index embed_dim = -1;  ///< E; -1 means q.cols() - q_col
  Index q_col = 0;       ///< first column of the queries inside q
  Index k_col = 0;       ///< first column of the keys inside k
  Index v_col = 0;       ///< first column of the values inside v
};

/// Optional boolean masks (non-owning, read during the call only).
struct AttentionMasks {
  const Mask* key_padding = nullptr;  ///< batch x S, true = this key is padding
  const Mask* attention = nullptr;    ///< L x S, true = query i may not attend to key j
};

/// softmax(Q K^T / sqrt(E / heads) + masks) V for every sequence and head; see the file comment.
template <class Scalar>
Var<Scalar> scaled_dot_product_attention(Var<Scalar> q, Var<Scalar> k, Var<Scalar> v, AttentionLayout lay,
                                         const AttentionMasks& masks = {}) {
  Tape<Scalar>& t = *q.tape;
  t.check_var(q, "attention");
  t.check_var(k, "attention");
  t.check_var(v, "attention");
  const Index E = lay.embed_dim >= 0 ? lay.embed_dim : q.cols() - lay.q_col;
  const Index B = lay.batch, H = lay.heads;
  auto fail = [](const std::string& why) { throw Error("attention: " + why); };
  if (B < 1 || H < 1 || E < 0 || E % H != 0) fail("need batch >= 1, heads >= 1 and heads dividing embed_dim");
  if (q.rows() % B != 0 || k.rows() % B != 0) fail("rows of q and k must be multiples of batch");
  if (v.rows() != k.rows()) fail("k and v must have the same number of rows");
  if (lay.q_col < 0 || lay.q_col + E > q.cols() || lay.k_col < 0 || lay.k_col + E > k.cols() || lay.v_col < 0 ||
      lay.v_col + E > v.cols())
    fail("the embed_dim columns do not fit in q, k or v");
  const Index L = q.rows() / B, S = k.rows() / B, dh = E / H;
  if (masks.key_padding != nullptr && (masks.key_padding->rows() != B || masks.key_padding->cols() != S))
    fail("key_padding mask must be " + std::to_string(B) + "x" + std::to_string(S));
  if (masks.attention != nullptr && (masks.attention->rows() != L || masks.attention->cols() != S))
    fail("attention mask must be " + std::to_string(L) + "x" + std::to_string(S));
  const Scalar scale = dh > 0 ? Scalar(1) / std::sqrt(Scalar(dh)) : Scalar(1);

  const Index out = t.push_op(B * L, E, {q.id, k.id, v.id});
  const bool record = t.requires_grad(out);
  std::vector<Scalar> probs(record ? static_cast<std::size_t>(B * H * L * S) : 0);
  {
    const auto& Q = t.value(q.id);
    const auto& K = t.value(k.id);
    const auto& V = t.value(v.id);
    auto& Y = t.value_mut(out);
    RowMatrix<Scalar> P(L, S);
    for (Index b = 0; b < B; ++b)
      for (Index h = 0; h < H; ++h) {
        P.noalias() = Q.block(b * L, lay.q_col + h * dh, L, dh) * K.block(b * S, lay.k_col + h * dh, S, dh).transpose();
        for (Index i = 0; i < L; ++i) {
          Scalar* row = P.data() + i * S;
          Scalar m = -std::numeric_limits<Scalar>::infinity();
          for (Index j = 0; j < S; ++j) {
            const bool blocked = (masks.key_padding != nullptr && (*masks.key_padding)(b, j)) ||
                                 (masks.attention != nullptr && (*masks.attention)(i, j));
            row[j] = blocked ? -std::numeric_limits<Scalar>::infinity() : row[j] * scale;
            if (row[j] > m) m = row[j];
          }
          if (m == -std::numeric_limits<Scalar>::infinity()) {
            for (Index j = 0; j < S; ++j) row[j] = Scalar(0);
            continue;
          }
          Scalar s = 0;
          for (Index j = 0; j < S; ++j) {
            row[j] = std::exp(row[j] - m);
            s += row[j];
          }
          const Scalar inv = Scalar(1) / s;
          for (Index j = 0; j < S; ++j) row[j] *= inv;
        }
        Y.block(b * L, h * dh, L, dh).noalias() = P * V.block(b * S, lay.v_col + h * dh, S, dh);
        if (record) {
          Scalar* dst = probs.data() + (b * H + h) * L * S;
          for (Index n = 0; n < L * S; ++n) dst[n] = P.data()[n];
        }
      }
  }
  if (record)
    t.set_backward(out, [iq = q.id, ik = k.id, iv = v.id, out, lay, B, H, L, S, dh, scale,
                         probs = std::move(probs)](Tape<Scalar>& tp) {
      using MapC = Eigen::Map<const RowMatrix<Scalar>>;
      const auto& G = tp.grad(out);
      const auto& Q = tp.value(iq);
      const auto& K = tp.value(ik);
      const auto& V = tp.value(iv);
      const bool gq = tp.requires_grad(iq), gk = tp.requires_grad(ik), gv = tp.requires_grad(iv);
      RowMatrix<Scalar> dP(L, S);
      for (Index b = 0; b < B; ++b)
        for (Index h = 0; h < H; ++h) {
          const MapC P(probs.data() + (b * H + h) * L * S, L, S);
          const Eigen::Block<const RowMatrix<Scalar>> Gb = G.block(b * L, h * dh, L, dh);
          if (gv) tp.grad_acc(iv).block(b * S, lay.v_col + h * dh, S, dh).noalias() += P.transpose() * Gb;
          if (!gq && !gk) continue;
          dP.noalias() = Gb * V.block(b * S, lay.v_col + h * dh, S, dh).transpose();
          for (Index i = 0; i < L; ++i) {
            Scalar* d = dP.data() + i * S;
            const Scalar* p = P.data() + i * S;
            Scalar dot = 0;
            for (Index j = 0; j < S; ++j) dot += d[j] * p[j];
            for (Index j = 0; j < S; ++j) d[j] = scale * p[j] * (d[j] - dot);
          }
          if (gq)
            tp.grad_acc(iq).block(b * L, lay.q_col + h * dh, L, dh).noalias() +=
                dP * K.block(b * S, lay.k_col + h * dh, S, dh);
          if (gk)
            tp.grad_acc(ik).block(b * S, lay.k_col + h * dh, S, dh).noalias() +=
                dP.transpose() * Q.block(b * L, lay.q_col + h * dh, L, dh);
        }
    });
  return t.var(out);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_ATTENTION(PREFIX, Scalar) \
  PREFIX template Var<Scalar> scaled_dot_product_attention<Scalar>(Var<Scalar>, Var<Scalar>, Var<Scalar>, AttentionLayout, const AttentionMasks&);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_ATTENTION)

}  // namespace dyngraph::ad
