// The fused attention node against an attention composed from the basic ops, and gradient checks.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>

#include "autodiff_fixtures.hpp"
#include "dyngraph/autodiff.hpp"

using namespace dyngraph;
using namespace dyngraph::ad;
using namespace autodiff_test;

namespace {
using M = RowMatrix<double>;
using Vs = std::vector<Var<double>>;

// Inputs of the attention tests: values in [-1.5, 1.5).
M attention_input(Index r, Index c, unsigned seed) { return rnd(r, c, seed, -1.5, 1.5); }

// Reference: per sequence and head, softmax(q k^T / sqrt(dh) masked) v, from separate tape ops.
Var<double> composed(const Vs& v, Index batch, Index heads, const Mask* kpm, const Mask* am) {
  const Index E = v[0].cols(), L = v[0].rows() / batch, S = v[1].rows() / batch, dh = E / heads;
  Vs seqs;
  for (Index b = 0; b < batch; ++b) {
    Vs hs;
    for (Index h = 0; h < heads; ++h) {
      auto q = slice(v[0], b * L, L, h * dh, dh);
      auto k = slice(v[1], b * S, S, h * dh, dh);
      auto vv = slice(v[2], b * S, S, h * dh, dh);
      auto s = scale(matmul_nt(q, k), 1.0 / std::sqrt(double(dh)));
      Mask m = Mask::Zero(L, S);
      for (Index i = 0; i < L; ++i)
        for (Index j = 0; j < S; ++j) m(i, j) = (kpm && (*kpm)(b, j)) || (am && (*am)(i, j));
      hs.push_back(matmul(softmax_rows(masked_fill(s, m, -std::numeric_limits<double>::infinity())), vv));
    }
    seqs.push_back(concat_cols(hs));
  }
  return concat_rows(seqs);
}
}  // namespace

TEST_CASE("fused attention equals the composed ops, with and without masks") {
  const Index B = 3, L = 4, S = 5, E = 6, H = 2;
  Mask kpm = Mask::Zero(B, S);
  kpm(0, 4) = kpm(0, 3) = kpm(2, 0) = true;
  Mask am = Mask::Zero(L, S);
  am(1, 2) = am(3, 0) = true;
  const std::vector<M> in = {attention_input(B * L, E, 1), attention_input(B * S, E, 2), attention_input(B * S, E, 3)};
  for (int variant = 0; variant < 3; ++variant) {
    CAPTURE(variant);
    const Mask* k = variant >= 1 ? &kpm : nullptr;
    const Mask* a = variant >= 2 ? &am : nullptr;
    Tape<double> t;
    Vs v{t.input(in[0]), t.input(in[1]), t.input(in[2])};
    auto fused = scaled_dot_product_attention(v[0], v[1], v[2], {.batch = B, .heads = H}, {k, a});
    auto ref = composed(v, B, H, k, a);
    CHECK((fused.value() - ref.value()).cwiseAbs().maxCoeff() < 1e-12);
    const GradFunction f = [&](Tape<double>&, const Vs& x) {
      return scaled_dot_product_attention(x[0], x[1], x[2], {.batch = B, .heads = H}, {k, a});
    };
    const auto r = check_gradients(f, in);
    CHECK_MESSAGE(r.ok, r.report);
  }
}

TEST_CASE("attention reads packed Q|K|V columns, self-attention through one node") {
  const Index B = 2, L = 3, E = 4, H = 2;
  const M qkv = attention_input(B * L, 3 * E, 7);
  const AttentionLayout packed_layout{.batch = B, .heads = H, .embed_dim = E, .q_col = 0, .k_col = E, .v_col = 2 * E};
  const GradFunction f = [&](Tape<double>&, const Vs& x) {
    return scaled_dot_product_attention(x[0], x[0], x[0], packed_layout);
  };
  const auto r = check_gradients(f, {qkv});
  CHECK_MESSAGE(r.ok, r.report);
  Tape<double> t;
  auto x = t.input(qkv);
  auto packed = scaled_dot_product_attention(x, x, x, packed_layout);
  auto sep = scaled_dot_product_attention(slice_cols(x, 0, E), slice_cols(x, E, E), slice_cols(x, 2 * E, E),
                                          {.batch = B, .heads = H});
  CHECK((packed.value() - sep.value()).cwiseAbs().maxCoeff() < 1e-14);
}

TEST_CASE("attention: fully masked query rows give zeros; empty batches and bad shapes") {
  const Index B = 1, L = 2, S = 2, E = 2;
  Mask kpm = Mask::Constant(B, S, true);
  Tape<double> t;
  auto q = t.input(attention_input(B * L, E, 1));
  auto y = scaled_dot_product_attention(q, q, q, {.batch = B, .heads = 1}, {&kpm, nullptr});
  CHECK(y.value() == M::Zero(L, E));
  t.backward(sum(y));
  CHECK(q.grad() == M::Zero(L, E));
  // zero-length sequences
  const GradFunction f = [&](Tape<double>&, const Vs& x) {
    return scaled_dot_product_attention(x[0], x[1], x[1], {.batch = 2, .heads = 2});
  };
  auto r = check_gradients(f, {M(0, 4), M(0, 4)});
  CHECK_MESSAGE(r.ok, r.report);
  r = check_gradients(f, {attention_input(2, 4, 3), M(0, 4)});  // queries with no keys at all
  CHECK_MESSAGE(r.ok, r.report);
  CHECK_THROWS_AS(scaled_dot_product_attention(q, q, q, {.batch = 1, .heads = 3}), Error);
  CHECK_THROWS_AS(scaled_dot_product_attention(q, q, q, {.batch = 3, .heads = 1}), Error);
  Mask bad = Mask::Zero(2, 2);
  CHECK_THROWS_AS(scaled_dot_product_attention(q, q, q, {.batch = 1, .heads = 1}, {&bad, nullptr}), Error);
}
