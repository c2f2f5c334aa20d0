// column_blocks.hpp: linear_blocks (several linear maps of one input as one node) and relu_gather_add_blocks (the
// fused edge hidden layer reading column blocks): hand-computed values, the same values as the separate
// operations they replace, finite-difference gradients, errors.
#include <doctest/doctest.h>

#include <functional>
#include <span>
#include <vector>

#include "autodiff_fixtures.hpp"
#include "dyngraph/autodiff.hpp"

using namespace dyngraph;
using namespace dyngraph::ad;
using namespace autodiff_test;

namespace {
using M = RowMatrix<double>;
using Vs = std::vector<Var<double>>;

void gradients_ok(const std::function<Var<double>(Tape<double>&, const Vs&)>& f, const std::vector<M>& in) {
  const GradCheckResult r = check_gradients(f, in);
  CHECK_MESSAGE(r.ok, r.report);
}

// x (n x 3) against three blocks: a 2 x 3 weight with bias and ReLU, the columns [1, 4) of a 4 x 5 weight, and a
// 3 x 3 weight with a bias.
Var<double> three_blocks(const Vs& v) {
  const std::vector<WeightBlock<double>> blocks{{v[1], 0, v[2], true}, {v[3], 1}, {v[4], 0, v[5]}};
  return linear_blocks(v[0], std::span<const WeightBlock<double>>(blocks));
}
}  // namespace

TEST_CASE("linear_blocks: hand values, the separate linear maps side by side, finite-difference gradients") {
  Tape<double> t;
  auto x = t.input(mat(2, 2, {1, 2, -1, 3}));
  auto w0 = t.input(mat(2, 2, {1, 0, 0, -1})), b0 = t.input(mat(1, 2, {0.5, 1}));
  auto w1 = t.input(mat(1, 3, {7, 2, 1}));  // block reads columns [1, 3): (2, 1)
  const std::vector<WeightBlock<double>> blocks{{w0, 0, b0, true}, {w1, 1}};
  const auto span = std::span<const WeightBlock<double>>(blocks);
  CHECK(linear_blocks_offsets(span) == std::vector<Index>{0, 2, 3});
  auto y = linear_blocks(x, span);
  // Block 0: relu(x w0^T + b0) = relu((1.5, -1), (-0.5, -2)); block 1: x (2, 1)^T = (4, 1), no ReLU.
  CHECK(y.value() == mat(2, 3, {1.5, 0, 4, 0, 0, 1}));
  t.backward(y, mat(2, 3, {1, 2, 3, 4, 5, 6}));
  // Only (0, 0) of block 0 passes its cotangent (1); block 1 passes (3, 6).
  CHECK(b0.grad() == mat(1, 2, {1, 0}));
  CHECK(w0.grad() == mat(2, 2, {1, 2, 0, 0}));
  CHECK(w1.grad() == mat(1, 3, {0, -3, 24}));
  CHECK(x.grad() == mat(2, 2, {1 + 6, 3, 12, 6}));

  const M xv = rnd(5, 3, 1), a = rnd(2, 3, 2), ab = rnd(1, 2, 3), c = rnd(4, 5, 4), d = rnd(3, 3, 5),
          db = rnd(1, 3, 6);
  Tape<double> s;
  const Vs v{s.input(xv), s.input(a), s.input(ab), s.input(c), s.input(d), s.input(db)};
  const M separate = concat_cols<double>({linear_relu(v[0], v[1], v[2]), linear(v[0], slice_cols(v[3], 1, 3)),
                                          linear(v[0], v[4], v[5])})
                         .value();
  CHECK((three_blocks(v).value() - separate).cwiseAbs().maxCoeff() < 1e-12);
  gradients_ok([](Tape<double>&, const Vs& w) { return three_blocks(w); }, {xv, a, ab, c, d, db});
  gradients_ok([](Tape<double>&, const Vs& w) { return three_blocks(w); }, {M(0, 3), a, ab, c, d, db});
  // The same weight twice (a message layer's receiver and sender columns): both gradients add into it.
  gradients_ok(
      [](Tape<double>&, const Vs& w) {
        const std::vector<WeightBlock<double>> twice{{w[1], 0}, {w[1], 2}};
        return linear_blocks(w[0], std::span<const WeightBlock<double>>(twice));
      },
      {rnd(4, 2, 7), rnd(3, 5, 8)});
}

TEST_CASE("linear_blocks: errors name the block and the expected shape") {
  Tape<double> t;
  auto x = t.input(rnd(2, 3, 9));
  auto w = t.input(rnd(2, 4, 10));
  const auto run = [&](std::vector<WeightBlock<double>> blocks) {
    return linear_blocks(x, std::span<const WeightBlock<double>>(blocks));
  };
  CHECK_THROWS_WITH_AS(run({}), doctest::Contains("linear_blocks: no weight blocks"), Error);
  CHECK_THROWS_WITH_AS(run({{w, 0}, {w, 2}}),
                       doctest::Contains("block 1 reads weight columns [2, 5), the weight has 4"), Error);
  CHECK_THROWS_WITH_AS(run({{w, 1, t.input(rnd(1, 3, 11))}}),
                       doctest::Contains("the bias of block 0 must be 1x2, got 1x3"), Error);
}

TEST_CASE("relu_gather_add_blocks: hand values, relu_gather_add_rows on column slices, gradients, errors") {
  Tape<double> t;
  // a's block at column 1 is (2, 3), (5, 6); b's block at column 0 is (10, 20), (30, 40).
  auto a = t.input(mat(2, 3, {1, 2, 3, 4, 5, 6}));
  auto b = t.input(mat(2, 3, {10, 20, 0, 30, 40, 0}));
  auto c = t.input(mat(3, 2, {-40, 0, 0, -50, 1, 1}));
  const std::vector<Index> ia = {1, 0, 1}, ib = {1, 1, 0};
  auto y = relu_gather_add_blocks(a, 1, ia, b, 0, ib, c);
  // (35, 46) + c0 -> (0, 46); (32, 43) + c1 -> (32, 0); (15, 26) + c2 -> (16, 27).
  CHECK(y.value() == mat(3, 2, {0, 46, 32, 0, 16, 27}));
  t.backward(y, mat(3, 2, {1, 2, 3, 4, 5, 6}));
  CHECK(c.grad() == mat(3, 2, {0, 2, 3, 0, 5, 6}));
  CHECK(a.grad() == mat(2, 3, {0, 3, 0, 0, 5, 8}));
  CHECK(b.grad() == mat(2, 3, {5, 6, 0, 3, 2, 0}));

  const std::vector<Index> ga = {4, 0, 0, 3, 1, 4}, gb = {1, 1, 0, 2, 2, 0};
  const M xa = rnd(5, 7, 12), xb = rnd(3, 4, 13), xc = rnd(6, 3, 14);
  Tape<double> s;
  const Vs v{s.input(xa), s.input(xb), s.input(xc)};
  CHECK(relu_gather_add_blocks(v[0], 2, ga, v[1], 1, gb, v[2]).value() ==
        relu_gather_add_rows(slice_cols(v[0], 2, 3), ga, slice_cols(v[1], 1, 3), gb, v[2]).value());
  gradients_ok([&](Tape<double>&, const Vs& w) { return relu_gather_add_blocks(w[0], 2, ga, w[1], 1, gb, w[2]); },
               {xa, xb, xc});
  // Two blocks of the same matrix (a lane->lane relation's receiver and sender terms).
  gradients_ok([&](Tape<double>&, const Vs& w) { return relu_gather_add_blocks(w[0], 4, ga, w[0], 0, ga, w[1]); },
               {xa, xc});
  const std::vector<Index> none;
  gradients_ok([&](Tape<double>&, const Vs& w) { return relu_gather_add_blocks(w[0], 0, none, w[1], 0, none, w[2]); },
               {rnd(5, 3, 15), rnd(0, 3, 16), M(0, 3)});

  CHECK_THROWS_WITH_AS(relu_gather_add_blocks(a, 0, ia, b, 0, ib, t.input(M::Zero(2, 2))),
                       doctest::Contains("ia has 3 entries, ib 3, c has 2 rows"), Error);
  CHECK_THROWS_WITH_AS(relu_gather_add_blocks(a, 2, ia, b, 0, ib, c),
                       doctest::Contains("the blocks of 2 columns at a column 2 and b column 0 do not fit"), Error);
  CHECK_THROWS_WITH_AS(relu_gather_add_blocks(a, 0, std::vector<Index>{0, 2, 0}, b, 0, ib, c),
                       doctest::Contains("ia[1] = 2 is outside [0, 2)"), Error);
}
