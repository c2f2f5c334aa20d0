// Every operation: hand-computed values, and check_gradients on ordinary and empty shapes.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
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

void grad_ok(const GradFunction& f, const std::vector<M>& in, ParameterStore<double>* store = nullptr) {
  const GradCheckResult r = check_gradients(f, in, store);
  CHECK_MESSAGE(r.ok, r.report);
}
}  // namespace

TEST_CASE("matmul, matmul_nt and linear gradients (including 0 rows and 0 inner size)") {
  for (Index n : {0, 1, 4}) {
    for (Index k : {0, 3}) {
      CAPTURE(n);
      CAPTURE(k);
      grad_ok([](Tape<double>&, const Vs& v) { return matmul(v[0], v[1]); }, {rnd(n, k, 1), rnd(k, 5, 2)});
      grad_ok([](Tape<double>&, const Vs& v) { return matmul_nt(v[0], v[1]); }, {rnd(n, k, 3), rnd(5, k, 4)});
      grad_ok([](Tape<double>&, const Vs& v) { return linear(v[0], v[1], v[2]); },
              {rnd(n, k, 5), rnd(2, k, 6), rnd(1, 2, 7)});
    }
  }
  Tape<double> t;
  auto y = linear(t.input(mat(1, 2, {1, 2})), t.input(mat(2, 2, {1, 0, 3, 4})), t.input(mat(1, 2, {10, 20})));
  CHECK(y.value() == mat(1, 2, {11, 31}));
}

TEST_CASE("linear_relu: hand values, the values and gradients of relu(linear), 0 rows") {
  Tape<double> t;
  // x W^T + b = (1 + 10, 11 - 40) = (11, -29): the second column is cut to 0.
  auto y = linear_relu(t.input(mat(1, 2, {1, 2})), t.input(mat(2, 2, {1, 0, 3, 4})), t.input(mat(1, 2, {10, -40})));
  CHECK(y.value() == mat(1, 2, {11, 0}));
  const M x = rnd(6, 4, 11), w = rnd(5, 4, 12), b = rnd(1, 5, 13);
  auto fused = linear_relu(t.input(x), t.input(w), t.input(b));
  auto composed = relu(linear(t.input(x), t.input(w), t.input(b)));
  CHECK(fused.value() == composed.value());
  CHECK((fused.value().array() == 0).any());  // the kink is exercised
  for (Index n : {0, 6}) {
    CAPTURE(n);
    grad_ok([](Tape<double>&, const Vs& v) { return linear_relu(v[0], v[1], v[2]); },
            {rnd(n, 4, 14), rnd(5, 4, 15), rnd(1, 5, 16)});
  }
  CHECK_THROWS_WITH_AS(linear_relu(t.input(x), t.input(w), t.input(M::Zero(1, 4))),
                       doctest::Contains("linear_relu: bias must be 1x5"), Error);
}

TEST_CASE("add_n: hand values, one node for many terms, gradients to every term, errors") {
  Tape<double> t;
  std::vector<Var<double>> terms = {t.input(mat(1, 2, {1, 2})), t.input(mat(1, 2, {10, 20})),
                                    t.input(mat(1, 2, {100, 200}))};
  auto y = add_n(std::span<const Var<double>>(terms));
  CHECK(y.value() == mat(1, 2, {111, 222}));
  t.backward(y, mat(1, 2, {3, 4}));
  for (const auto& v : terms) CHECK(v.grad() == mat(1, 2, {3, 4}));
  grad_ok([](Tape<double>&, const Vs& v) { return add_n(std::span<const Var<double>>(v)); },
          {rnd(4, 3, 21), rnd(4, 3, 22), rnd(4, 3, 23), rnd(4, 3, 24)});
  // The same variable twice gets the gradient twice.
  grad_ok([](Tape<double>&, const Vs& v) { return add_n(std::span<const Var<double>>(Vs{v[0], v[0], v[1]})); },
          {rnd(4, 3, 25), rnd(4, 3, 26)});
  grad_ok([](Tape<double>&, const Vs& v) { return add_n(std::span<const Var<double>>(v)); }, {M(0, 3), M(0, 3)});
  CHECK_THROWS_WITH_AS(add_n(std::span<const Var<double>>()), doctest::Contains("add_n: no terms"), Error);
  std::vector<Var<double>> bad = {t.input(M::Zero(2, 3)), t.input(M::Zero(1, 3))};
  CHECK_THROWS_WITH_AS(add_n(std::span<const Var<double>>(bad)), doctest::Contains("term 1 is 1x3, the first is 2x3"),
                       Error);
}

TEST_CASE("masked_add_n: hand values, add_n over mul by the masks bit for bit, gradients, errors") {
  Tape<double> t;
  const M a = mat(3, 2, {1, 2, 3, 4, 5, 6}), b = mat(3, 2, {10, 20, 30, 40, 50, 60}),
          c = mat(3, 2, {100, 200, 300, 400, 500, 600});
  const M mb = mat(3, 1, {1, 0, 1}), mc = mat(3, 1, {0, 0, 1});
  std::vector<Var<double>> terms = {t.input(a), t.input(b), t.input(c)};
  const std::vector<const M*> masks = {nullptr, &mb, &mc};
  auto y = masked_add_n(std::span<const Var<double>>(terms), std::span<const M* const>(masks));
  CHECK(y.value() == mat(3, 2, {11, 22, 3, 4, 555, 666}));
  t.backward(y, mat(3, 2, {1, 2, 3, 4, 5, 6}));
  CHECK(terms[0].grad() == mat(3, 2, {1, 2, 3, 4, 5, 6}));
  CHECK(terms[1].grad() == mat(3, 2, {1, 2, 0, 0, 5, 6}));
  CHECK(terms[2].grad() == mat(3, 2, {0, 0, 0, 0, 5, 6}));

  // Against add_n over mul(term, constant(mask)), the first term masked too, bit for bit (the signs of zeros
  // included): values and the gradients of every term.
  const auto same_bits = [](const M& x, const M& z) {
    return x.rows() == z.rows() && x.cols() == z.cols() &&
           std::memcmp(x.data(), z.data(), sizeof(double) * static_cast<std::size_t>(x.size())) == 0;
  };
  for (Index cols : {1, 3, 8}) {
    CAPTURE(cols);
    const std::vector<M> in = {rnd(7, cols, 31), rnd(7, cols, 32), rnd(7, cols, 33)};
    const M m0 = mat(7, 1, {1, 0, 0, 1, 1, 0, 1}), m2 = mat(7, 1, {0, 1, 1, 1, 0, 0, 1});
    const M cot = rnd(7, cols, 34);
    Tape<double> fused_tape, composed_tape;
    std::vector<Var<double>> fv, cv;
    for (const M& x : in) fv.push_back(fused_tape.input(x)), cv.push_back(composed_tape.input(x));
    const std::vector<const M*> mk = {&m0, nullptr, &m2};
    auto fused = masked_add_n(std::span<const Var<double>>(fv), std::span<const M* const>(mk));
    const std::vector<Var<double>> products = {mul(cv[0], composed_tape.constant(m0)), cv[1],
                                               mul(cv[2], composed_tape.constant(m2))};
    auto composed = add_n(std::span<const Var<double>>(products));
    CHECK(same_bits(fused.value(), composed.value()));
    fused_tape.backward(fused, cot);
    composed_tape.backward(composed, cot);
    for (std::size_t i = 0; i < in.size(); ++i) CHECK(same_bits(fv[i].grad(), cv[i].grad()));
    grad_ok(
        [&](Tape<double>&, const Vs& v) { return masked_add_n(std::span<const Var<double>>(v), std::span<const M* const>(mk)); },
        in);
  }
  // All masks null: add_n. 0 rows.
  const std::vector<const M*> none = {nullptr, nullptr};
  std::vector<Var<double>> two = {t.input(a), t.input(b)};
  CHECK(masked_add_n(std::span<const Var<double>>(two), std::span<const M* const>(none)).value() ==
        add_n(std::span<const Var<double>>(two)).value());
  const M empty_mask(0, 1);
  const std::vector<const M*> zero_rows_masks = {&empty_mask, nullptr};
  grad_ok([&](Tape<double>&, const Vs& v) {
    return masked_add_n(std::span<const Var<double>>(v), std::span<const M* const>(zero_rows_masks));
  }, {M(0, 3), M(0, 3)});

  CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(), std::span<const M* const>()),
                       doctest::Contains("masked_add_n: no terms"), Error);
  CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(two), std::span<const M* const>(masks)),
                       doctest::Contains("masked_add_n: 3 masks for 2 terms"), Error);
  const M wide = M::Ones(3, 2), half = mat(3, 1, {1, 0.5, 0});
  const std::vector<const M*> bad_shape = {nullptr, &wide}, bad_entry = {&half, nullptr};
  CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(two), std::span<const M* const>(bad_shape)),
                       doctest::Contains("masked_add_n: the mask of term 1 is 3x2, expected 3x1"), Error);
  CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(two), std::span<const M* const>(bad_entry)),
                       doctest::Contains("masked_add_n: the mask of term 0 has 0.5"), Error);
  std::vector<Var<double>> mismatched = {t.input(a), t.input(M::Zero(2, 2))};
  CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(mismatched), std::span<const M* const>(none)),
                       doctest::Contains("masked_add_n: term 1 is 2x2, the first is 3x2"), Error);
}

TEST_CASE("masked_add_n: the same bits without a gradient, the masks read only during the call, the check") {
  const auto same_bits = [](const M& x, const M& z) {
    return x.rows() == z.rows() && x.cols() == z.cols() &&
           std::memcmp(x.data(), z.data(), sizeof(double) * static_cast<std::size_t>(x.size())) == 0;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Masked-out rows hold -0, a NaN and an infinity: the products with 0 are -0 or 0, NaN, NaN.
  const M a = mat(4, 2, {-0.0, 1, nan, 2, 3, -4, 5, 6});
  const M b = mat(4, 2, {7, -8, 9, std::numeric_limits<double>::infinity(), -0.0, 0.5, 1.5, -2.5});
  const M c = rnd(4, 2, 41), d = rnd(4, 2, 42);
  const M ma = mat(4, 1, {0, 0, 1, 1}), mb = mat(4, 1, {1, 0, 0, 1}), md = mat(4, 1, {0, 1, 1, 0});
  const M cot = rnd(4, 2, 43);
  // Term 0 is a constant (no gradient), so only the masks of terms 1 and 3 are kept for backward.
  M grad_path;
  std::vector<M> grads;
  {
    Tape<double> t;
    std::vector<Var<double>> v = {t.constant(a), t.input(b), t.input(c), t.input(d)};
    std::vector<M> masks = {ma, mb, md};
    const std::vector<const M*> row_masks = {&masks[0], &masks[1], nullptr, &masks[2]};
    auto y = masked_add_n(std::span<const Var<double>>(v), std::span<const M* const>(row_masks));
    grad_path = y.value();
    // The caller's masks need not outlive the call: overwritten before backward, which reads its copies.
    for (M& m : masks) m.setConstant(7);
    t.backward(y, cot);
    for (std::size_t i = 1; i < v.size(); ++i) grads.push_back(v[i].grad());
  }
  // A gradient starts at +0 and adds cot * mask, so a masked-out row is +0 whatever the sign of cot.
  M expected_b = M::Zero(4, 2), expected_d = M::Zero(4, 2);
  for (Index r = 0; r < 4; ++r)
    for (Index j = 0; j < 2; ++j) expected_b(r, j) += cot(r, j) * mb(r, 0), expected_d(r, j) += cot(r, j) * md(r, 0);
  CHECK(same_bits(grads[0], expected_b));
  CHECK(same_bits(grads[1], cot));
  CHECK(same_bits(grads[2], expected_d));
  {
    Tape<double> t;
    NoGradGuard<double> no_grad(t);
    std::vector<Var<double>> v = {t.constant(a), t.input(b), t.input(c), t.input(d)};
    const std::vector<const M*> row_masks = {&ma, &mb, nullptr, &md};
    auto y = masked_add_n(std::span<const Var<double>>(v), std::span<const M* const>(row_masks));
    CHECK_FALSE(y.requires_grad());
    CHECK(same_bits(y.value(), grad_path));
  }
  // The check: the first entry other than 0 and 1 in term and row order, named with its row and value, with
  // or without a gradient recorded; the tape is left as it was.
  for (bool record : {true, false}) {
    CAPTURE(record);
    Tape<double> t;
    std::optional<NoGradGuard<double>> no_grad;
    if (!record) no_grad.emplace(t);
    std::vector<Var<double>> v = {t.input(b), t.input(c)};
    const M two_bad = mat(4, 1, {1, 0, 2, 0.5}), nan_mask = mat(4, 1, {0, nan, 1, 1});
    const std::vector<const M*> bad = {&mb, &two_bad}, with_nan = {&nan_mask, &two_bad};
    const Index nodes = t.size();
    CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(v), std::span<const M* const>(bad)),
                         "masked_add_n: the mask of term 1 has 2.000000 at row 2, expected 0 or 1", Error);
    CHECK_THROWS_WITH_AS(masked_add_n(std::span<const Var<double>>(v), std::span<const M* const>(with_nan)),
                         "masked_add_n: the mask of term 0 has nan at row 1, expected 0 or 1", Error);
    CHECK(t.size() == nodes);
  }
}

TEST_CASE("elementwise ops broadcast rows, columns and scalars") {
  const std::vector<std::pair<Index, Index>> shapes = {{3, 4}, {1, 4}, {3, 1}, {1, 1}};
  for (auto [r, c] : shapes) {
    CAPTURE(r);
    CAPTURE(c);
    const M a = rnd(3, 4, 11), b = rnd(r, c, 12, 0.5, 2.0);  // b away from 0 for div
    grad_ok([](Tape<double>&, const Vs& v) { return add(v[0], v[1]); }, {a, b});
    grad_ok([](Tape<double>&, const Vs& v) { return sub(v[1], v[0]); }, {a, b});
    grad_ok([](Tape<double>&, const Vs& v) { return mul(v[0], v[1]); }, {a, b});
    grad_ok([](Tape<double>&, const Vs& v) { return div(v[0], v[1]); }, {a, b});
  }
  grad_ok([](Tape<double>&, const Vs& v) { return add(v[0], v[1]); }, {rnd(0, 4, 1), rnd(1, 4, 2)});
  grad_ok([](Tape<double>&, const Vs& v) { return mul(v[0], v[1]); }, {rnd(0, 4, 1), rnd(0, 1, 2)});
  grad_ok([](Tape<double>&, const Vs& v) { return scale(v[0], 2.5) - v[0] * 0.5; }, {rnd(2, 3, 3)});
  grad_ok([](Tape<double>&, const Vs& v) { return -add_scalar(v[0], 3.0); }, {rnd(2, 3, 3)});
  Tape<double> t;
  auto y = div(t.input(mat(2, 2, {1, 2, 3, 4})), t.input(mat(2, 1, {2, 4})));
  CHECK(y.value() == mat(2, 2, {0.5, 1, 0.75, 1}));
  auto z = sub(t.input(mat(2, 2, {1, 2, 3, 4})), t.input(mat(1, 2, {1, 1})));
  CHECK(z.value() == mat(2, 2, {0, 1, 2, 3}));
}

TEST_CASE("unary functions: values and gradients") {
  Tape<double> t;
  auto x = t.input(mat(1, 3, {-1.0, 0.0, 2.0}));
  CHECK(relu(x).value() == mat(1, 3, {0, 0, 2}));
  // gelu(1) = 0.5 (1 + erf(1/sqrt 2)) = 0.8413447460685429 (standard normal CDF at 1).
  auto g = gelu(t.input(mat(1, 2, {1.0, -1.0})));
  CHECK(g.value()(0, 0) == doctest::Approx(0.8413447460685429).epsilon(1e-14));
  CHECK(g.value()(0, 1) == doctest::Approx(-0.15865525393145707).epsilon(1e-14));
  CHECK(sigmoid(t.input(mat(1, 2, {0.0, -800.0}))).value() == mat(1, 2, {0.5, 0.0}));
  CHECK(sigmoid(t.input(mat(1, 1, {800.0}))).value()(0, 0) == 1.0);
  const M a = rnd(3, 5, 21);
  grad_ok([](Tape<double>&, const Vs& v) { return relu(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return gelu(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return tanh(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return sigmoid(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return exp(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return square(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return log(v[0]); }, {rnd(3, 5, 22, 0.2, 3.0)});
  grad_ok([](Tape<double>&, const Vs& v) { return sqrt(v[0]); }, {rnd(3, 5, 23, 0.2, 3.0)});
  grad_ok([](Tape<double>&, const Vs& v) { return gelu(v[0]); }, {M(0, 5)});
}

TEST_CASE("softmax and log-softmax by row") {
  Tape<double> t;
  auto s = softmax_rows(t.input(mat(2, 2, {0.0, std::log(3.0), 1000.0, 1000.0})));
  CHECK(s.value()(0, 0) == doctest::Approx(0.25));
  CHECK(s.value()(0, 1) == doctest::Approx(0.75));
  CHECK(s.value()(1, 0) == doctest::Approx(0.5));  // no overflow
  auto l = log_softmax_rows(t.input(mat(1, 2, {0.0, std::log(3.0)})));
  CHECK(l.value()(0, 0) == doctest::Approx(std::log(0.25)));
  for (Index r : {0, 1, 4}) {
    grad_ok([](Tape<double>&, const Vs& v) { return softmax_rows(v[0]); }, {rnd(r, 5, 31)});
    grad_ok([](Tape<double>&, const Vs& v) { return log_softmax_rows(v[0]); }, {rnd(r, 5, 32)});
  }
}

TEST_CASE("layer norm over rows") {
  Tape<double> t;
  // Row (1, 3): mean 2, biased variance 1 -> (-1, 1) / sqrt(1 + eps).
  auto y = layer_norm(t.input(mat(1, 2, {1, 3})), t.input(mat(1, 2, {2, 1})), t.input(mat(1, 2, {0, 5})), 0.0);
  CHECK(y.value()(0, 0) == doctest::Approx(-2.0));
  CHECK(y.value()(0, 1) == doctest::Approx(6.0));
  for (Index r : {0, 1, 3})
    grad_ok([](Tape<double>&, const Vs& v) { return layer_norm(v[0], v[1], v[2]); },
            {rnd(r, 6, 41), rnd(1, 6, 42), rnd(1, 6, 43)});
  CHECK_THROWS_AS(layer_norm(t.input(M(2, 0)), t.input(M(1, 0)), t.input(M(1, 0))), Error);
}

TEST_CASE("reductions by row, column and in total") {
  Tape<double> t;
  auto x = t.input(mat(2, 3, {1, 2, 3, 4, 5, 6}));
  CHECK(row_sums(x).value() == mat(2, 1, {6, 15}));
  CHECK(col_sums(x).value() == mat(1, 3, {5, 7, 9}));
  CHECK(sum(x).value()(0, 0) == 21);
  CHECK(row_means(x).value() == mat(2, 1, {2, 5}));
  CHECK(col_means(x).value() == mat(1, 3, {2.5, 3.5, 4.5}));
  CHECK(mean(x).value()(0, 0) == 3.5);
  CHECK(mean(t.input(M(0, 3))).value()(0, 0) == 0.0);
  for (auto [r, c] : std::vector<std::pair<Index, Index>>{{3, 4}, {0, 4}, {3, 0}}) {
    const M a = rnd(r, c, 51);
    grad_ok([](Tape<double>&, const Vs& v) { return row_sums(v[0]); }, {a});
    grad_ok([](Tape<double>&, const Vs& v) { return col_sums(v[0]); }, {a});
    grad_ok([](Tape<double>&, const Vs& v) { return sum(v[0]); }, {a});
    grad_ok([](Tape<double>&, const Vs& v) { return row_means(v[0]); }, {a});
    grad_ok([](Tape<double>&, const Vs& v) { return col_means(v[0]); }, {a});
    grad_ok([](Tape<double>&, const Vs& v) { return mean(v[0]); }, {a});
  }
}

TEST_CASE("masked_mean: hand values, fractional weights, all-zero mask, padding ignored, gradients") {
  Tape<double> t;
  auto x = t.input(mat(2, 2, {1, 2, 3, 4}));
  const M w = mat(2, 2, {1, 0, 1, 1});
  auto m = masked_mean(x, w);
  CHECK(m.value()(0, 0) == doctest::Approx(8.0 / 3.0));  // (1 + 3 + 4) / 3
  t.backward(m);
  CHECK((x.grad() - w / 3.0).cwiseAbs().maxCoeff() < 1e-15);  // d/dx = w / sum(w)
  // non-negative weights: (0.5 * 4 + 2 * 1) / 2.5
  CHECK(masked_mean(t.input(mat(1, 2, {4, 1})), mat(1, 2, {0.5, 2})).value()(0, 0) == doctest::Approx(1.6));
  // a weight-0 entry may hold NaN (padding)
  CHECK(masked_mean(t.input(mat(1, 3, {std::nan(""), 2, 6})), mat(1, 3, {0, 1, 1})).value()(0, 0) == 4.0);
  // all-zero mask: 0 and a zero gradient
  Tape<double> t0;
  auto z = t0.input(mat(2, 2, {1, 2, 3, 4}));
  auto m0 = masked_mean(z, M::Zero(2, 2));
  CHECK(m0.value()(0, 0) == 0.0);
  t0.backward(m0);
  CHECK((z.grad().size() == 0 || z.grad() == M::Zero(2, 2)));
  CHECK(masked_mean(t0.input(M(0, 3)), M(0, 3)).value()(0, 0) == 0.0);
  CHECK_THROWS_AS(masked_mean(z, M::Ones(2, 3)), Error);
  CHECK_THROWS_AS(masked_mean(z, mat(2, 2, {1, -1, 0, 0})), Error);
  CHECK_THROWS_AS(masked_mean(z, mat(2, 2, {1, std::nan(""), 0, 0})), Error);
  CHECK_THROWS_AS(masked_mean(z, mat(2, 2, {1, INFINITY, 0, 0})), Error);
  const M a = rnd(3, 4, 52);
  const M binary = mat(3, 4, {1, 0, 1, 1, 0, 0, 1, 0, 1, 1, 1, 0});
  const M fractional = rnd(3, 4, 53, 0.0, 2.0);
  grad_ok([&](Tape<double>&, const Vs& v) { return masked_mean(v[0], binary); }, {a});
  grad_ok([&](Tape<double>&, const Vs& v) { return masked_mean(v[0], fractional); }, {a});
  grad_ok([&](Tape<double>&, const Vs& v) { return masked_mean(v[0], M::Zero(3, 4)); }, {a});
  grad_ok([&](Tape<double>&, const Vs& v) { return masked_mean(v[0], M(0, 4)); }, {M(0, 4)});
}

TEST_CASE("add_tiled_rows adds the table to every block of rows; the gradient goes to x unchanged") {
  Tape<double> t;
  const M table = mat(2, 2, {10, 20, 30, 40});
  auto y = add_tiled_rows(t.input(mat(4, 2, {1, 2, 3, 4, 5, 6, 7, 8})), table);
  CHECK(y.value() == mat(4, 2, {11, 22, 33, 44, 15, 26, 37, 48}));
  CHECK(add_tiled_rows(t.input(M(0, 2)), table).rows() == 0);
  CHECK(add_tiled_rows(t.input(M(0, 2)), M(0, 2)).rows() == 0);
  CHECK_THROWS_AS(add_tiled_rows(t.input(M(3, 2)), table), Error);
  CHECK_THROWS_AS(add_tiled_rows(t.input(M(4, 3)), table), Error);
  CHECK_THROWS_AS(add_tiled_rows(t.input(M(2, 2)), M(0, 2)), Error);
  const M tall = rnd(3, 5, 54);
  grad_ok([&](Tape<double>&, const Vs& v) { return add_tiled_rows(v[0], tall); }, {rnd(6, 5, 55)});
  grad_ok([&](Tape<double>&, const Vs& v) { return add_tiled_rows(v[0], tall); }, {rnd(3, 5, 56)});
  grad_ok([&](Tape<double>&, const Vs& v) { return add_tiled_rows(v[0], tall); }, {M(0, 5)});
}

TEST_CASE("shape ops: transpose, reshape, concat, slice") {
  Tape<double> t;
  auto x = t.input(mat(2, 3, {1, 2, 3, 4, 5, 6}));
  CHECK(transpose(x).value() == mat(3, 2, {1, 4, 2, 5, 3, 6}));
  CHECK(reshape(x, 3, 2).value() == mat(3, 2, {1, 2, 3, 4, 5, 6}));
  CHECK(slice(x, 1, 1, 1, 2).value() == mat(1, 2, {5, 6}));
  CHECK(concat_cols(Vs{x, slice_cols(x, 0, 1)}).value() == mat(2, 4, {1, 2, 3, 1, 4, 5, 6, 4}));
  CHECK(concat_rows(Vs{x, slice_rows(x, 1, 1)}).value() == mat(3, 3, {1, 2, 3, 4, 5, 6, 4, 5, 6}));
  CHECK_THROWS_AS(slice(x, 1, 2, 0, 1), Error);
  CHECK_THROWS_AS(reshape(x, 4, 2), Error);
  CHECK_THROWS_AS(concat_rows(Vs{x, transpose(x)}), Error);
  const M a = rnd(3, 4, 61);
  grad_ok([](Tape<double>&, const Vs& v) { return transpose(v[0]); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return reshape(v[0], 6, 2); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return slice(v[0], 1, 2, 1, 3); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return slice(v[0], 1, 0, 1, 3); }, {a});
  grad_ok([](Tape<double>&, const Vs& v) { return concat_rows(Vs{v[0], v[1], v[0]}); }, {a, rnd(0, 4, 62)});
  grad_ok([](Tape<double>&, const Vs& v) { return concat_cols(Vs{v[1], v[0], v[1]}); }, {a, rnd(3, 2, 63)});
  grad_ok([](Tape<double>&, const Vs& v) { return transpose(v[0]); }, {M(0, 3)});
}

TEST_CASE("gather and scatter rows against brute force, with empty and isolated segments") {
  Tape<double> t;
  auto x = t.input(mat(3, 2, {1, 2, 3, 4, 5, 6}));
  const std::vector<Index> idx = {2, 0, 2};
  CHECK(gather_rows(x, idx).value() == mat(3, 2, {5, 6, 1, 2, 5, 6}));
  const std::vector<Index> seg = {0, 3, 0};  // segments 1 and 2 are empty
  CHECK(scatter_add_rows(x, seg, 4).value() == mat(4, 2, {6, 8, 0, 0, 0, 0, 3, 4}));
  CHECK(scatter_mean_rows(x, seg, 4).value() == mat(4, 2, {3, 4, 0, 0, 0, 0, 3, 4}));
  auto mx = scatter_max_rows(t.input(mat(3, 2, {1, 9, -3, -4, 5, -6})), seg, 4);
  CHECK(mx.value() == mat(4, 2, {5, 9, 0, 0, 0, 0, -3, -4}));
  CHECK_THROWS_AS(gather_rows(x, std::vector<Index>{3}), Error);
  CHECK_THROWS_AS(scatter_add_rows(x, std::vector<Index>{0, 1}, 2), Error);
  CHECK_THROWS_AS(scatter_add_rows(x, std::vector<Index>{0, 1, 2}, 2), Error);

  // gradient of scatter_max goes to the arg-max only
  auto src = t.input(mat(3, 1, {1, 7, 7}));
  auto m2 = scatter_max_rows(src, std::vector<Index>{0, 0, 0}, 1);
  t.backward(m2, mat(1, 1, {2.0}));
  CHECK(src.grad() == mat(3, 1, {0, 2, 0}));

  const std::vector<Index> gidx = {4, 0, 0, 3, 1};
  const std::vector<Index> sg = {1, 1, 3, 0, 1, 3};  // segment 2 and 4 isolated
  grad_ok([&](Tape<double>&, const Vs& v) { return gather_rows(v[0], gidx); }, {rnd(5, 3, 71)});
  grad_ok([&](Tape<double>&, const Vs& v) { return scatter_add_rows(v[0], sg, 5); }, {rnd(6, 3, 72)});
  grad_ok([&](Tape<double>&, const Vs& v) { return scatter_mean_rows(v[0], sg, 5); }, {rnd(6, 3, 73)});
  grad_ok([&](Tape<double>&, const Vs& v) { return scatter_max_rows(v[0], sg, 5); }, {rnd(6, 3, 74)});
  // 0 edges
  const std::vector<Index> none;
  grad_ok([&](Tape<double>&, const Vs& v) { return gather_rows(v[0], none); }, {rnd(5, 3, 75)});
  grad_ok([&](Tape<double>&, const Vs& v) { return scatter_add_rows(v[0], none, 3); }, {M(0, 3)});
  grad_ok([&](Tape<double>&, const Vs& v) { return scatter_mean_rows(v[0], none, 3); }, {M(0, 3)});
  grad_ok([&](Tape<double>&, const Vs& v) { return scatter_max_rows(v[0], none, 3); }, {M(0, 3)});
  grad_ok([&](Tape<double>&, const Vs& v) { return segment_softmax(v[0], none, 3); }, {M(0, 2)});
}

TEST_CASE("scatter_max_rows without a gradient: the gradient path's values, empty segments 0, ties, NaN") {
  // The value of scatter_max_rows(src, segment, n) on a tape that records gradients (arg-max path) and under a
  // NoGradGuard (no arg-max kept, no zero-fill), and with a constant source (no input needs a gradient).
  const auto both = [](const M& src, const std::vector<Index>& segment, Index n) {
    Tape<double> grad_tape, no_grad_tape, constant_tape;
    const M with_grad = scatter_max_rows(grad_tape.input(src), segment, n).value();
    NoGradGuard<double> guard(no_grad_tape);
    const M without = scatter_max_rows(no_grad_tape.input(src), segment, n).value();
    const M constant = scatter_max_rows(constant_tape.constant(src), segment, n).value();
    return std::array<M, 3>{with_grad, without, constant};
  };
  // Hand values: segments 0, 2 and 4 are empty; ties in segment 1 (7 twice in column 0, -2 twice in column 1).
  const std::vector<Index> seg = {1, 3, 1, 1};
  const M src = mat(4, 2, {7, -2, 4, 8, 7, -2, 1, -5});
  for (const M& y : both(src, seg, 5)) CHECK(y == mat(5, 2, {0, 0, 7, -2, 0, 0, 4, 8, 0, 0}));
  // Ties are won by the first row: -0 before +0 gives -0, +0 before -0 gives +0, on both paths.
  for (const M& y : both(mat(2, 2, {-0.0, 0.0, 0.0, -0.0}), {0, 0}, 1)) {
    CHECK(std::signbit(y(0, 0)));
    CHECK(!std::signbit(y(0, 1)));
  }
  // NaN: in a segment's first row it stays; in a later row it is ignored.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const M& y : both(mat(3, 2, {nan, 1, 2, nan, 5, 0}), {0, 0, 0}, 1)) {
    CHECK(std::isnan(y(0, 0)));
    CHECK(y(0, 1) == 1);
  }
  // Random sources with many ties (small integers), rows in only every third segment: the three paths agree.
  for (Index cols : {1, 3, 17}) {
    CAPTURE(cols);
    M r = rnd(60, cols, 81);
    r = (r.array() * 3).round().matrix();
    std::vector<Index> s;
    for (Index k = 0; k < 60; ++k) s.push_back((k * 7) % 30 / 3 * 3 + 1);
    const auto y = both(r, s, 31);
    CHECK(y[0] == y[1]);
    CHECK(y[0] == y[2]);
    CHECK(y[0].row(0).isZero());
  }
  // No rows at all: every segment is empty.
  for (const M& y : both(M(0, 2), {}, 3)) CHECK(y == M::Zero(3, 2));
}

TEST_CASE("gather_add_rows: hand-computed values and scatter-added gradients, range and shape errors") {
  Tape<double> t;
  auto a = t.input(mat(3, 2, {1, 2, 3, 4, 5, 6}));
  auto b = t.input(mat(2, 2, {10, 20, 30, 40}));
  const std::vector<Index> ia = {2, 0, 2, 1}, ib = {1, 1, 0, 0};
  auto y = gather_add_rows(a, ia, b, ib);
  CHECK(y.value() == mat(4, 2, {35, 46, 31, 42, 15, 26, 13, 24}));
  // Row e of the cotangent goes to a's row ia[e] and b's row ib[e]; a's row 2 is used twice, b's rows twice.
  t.backward(y, mat(4, 2, {1, 2, 3, 4, 5, 6, 7, 8}));
  CHECK(a.grad() == mat(3, 2, {3, 4, 7, 8, 6, 8}));
  CHECK(b.grad() == mat(2, 2, {12, 14, 4, 6}));

  Tape<double> u;
  auto x = u.input(mat(3, 2, {1, 2, 3, 4, 5, 6}));
  CHECK(gather_add_rows(x, std::vector<Index>{0, 2}, x, std::vector<Index>{1, 1}).value() ==
        mat(2, 2, {4, 6, 8, 10}));
  CHECK_THROWS_WITH_AS(gather_add_rows(x, std::vector<Index>{0, 3}, x, std::vector<Index>{0, 0}),
                       doctest::Contains("ia[1] = 3 is outside [0, 3)"), Error);
  CHECK_THROWS_WITH_AS(gather_add_rows(x, std::vector<Index>{0}, x, std::vector<Index>{-1}),
                       doctest::Contains("ib[0] = -1 is outside [0, 3)"), Error);
  CHECK_THROWS_WITH_AS(gather_add_rows(x, std::vector<Index>{0}, x, std::vector<Index>{0, 1}),
                       doctest::Contains("ia has 1 entries, ib has 2"), Error);
  CHECK_THROWS_WITH_AS(gather_add_rows(x, std::vector<Index>{0}, u.input(M::Zero(2, 3)), std::vector<Index>{0}),
                       doctest::Contains("a has 2 columns, b has 3"), Error);

  const std::vector<Index> ga = {4, 0, 0, 3, 1, 4}, gb = {1, 1, 0, 2, 2, 0};
  grad_ok([&](Tape<double>&, const Vs& v) { return gather_add_rows(v[0], ga, v[1], gb); },
          {rnd(5, 3, 91), rnd(3, 3, 92)});
  // The same variable on both sides, and a constant on one side (only the other gets a gradient).
  grad_ok([&](Tape<double>&, const Vs& v) { return gather_add_rows(v[0], ga, v[0], ga); }, {rnd(5, 3, 93)});
  const M fixed = rnd(3, 3, 94);
  grad_ok([&](Tape<double>& tp, const Vs& v) { return gather_add_rows(v[0], ga, tp.constant(fixed), gb); },
          {rnd(5, 3, 95)});
  const std::vector<Index> none;
  grad_ok([&](Tape<double>&, const Vs& v) { return gather_add_rows(v[0], none, v[1], none); },
          {rnd(5, 3, 96), rnd(0, 3, 97)});
}

TEST_CASE("relu_gather_add_rows: hand values, the values and gradients of relu(gather_add_rows + c), errors") {
  Tape<double> t;
  auto a = t.input(mat(3, 2, {1, 2, 3, 4, 5, 6}));
  auto b = t.input(mat(2, 2, {10, 20, 30, 40}));
  auto c = t.input(mat(4, 2, {-40, 0, 0, -50, 1, 1, -13, -30}));
  const std::vector<Index> ia = {2, 0, 2, 1}, ib = {1, 1, 0, 0};
  // gather_add_rows gives (35, 46, 31, 42, 15, 26, 13, 24); + c, then cut below 0.
  auto y = relu_gather_add_rows(a, ia, b, ib, c);
  CHECK(y.value() == mat(4, 2, {0, 46, 31, 0, 16, 27, 0, 0}));
  // Only the positive entries pass the cotangent: to c as it is, to a's and b's rows scatter-added.
  t.backward(y, mat(4, 2, {1, 2, 3, 4, 5, 6, 7, 8}));
  CHECK(c.grad() == mat(4, 2, {0, 2, 3, 0, 5, 6, 0, 0}));
  CHECK(a.grad() == mat(3, 2, {3, 0, 0, 0, 5, 8}));
  CHECK(b.grad() == mat(2, 2, {5, 6, 3, 2}));

  const std::vector<Index> ga = {4, 0, 0, 3, 1, 4}, gb = {1, 1, 0, 2, 2, 0};
  const M xa = rnd(5, 3, 101), xb = rnd(3, 3, 102), xc = rnd(6, 3, 103);
  auto fused = relu_gather_add_rows(t.input(xa), ga, t.input(xb), gb, t.input(xc));
  auto composed = relu(add(gather_add_rows(t.input(xa), ga, t.input(xb), gb), t.input(xc)));
  CHECK(fused.value() == composed.value());
  grad_ok([&](Tape<double>&, const Vs& v) { return relu_gather_add_rows(v[0], ga, v[1], gb, v[2]); },
          {xa, xb, xc});
  grad_ok([&](Tape<double>& tp, const Vs& v) { return relu_gather_add_rows(v[0], ga, v[0], ga, tp.constant(xc)); },
          {xa});
  const std::vector<Index> none;
  grad_ok([&](Tape<double>&, const Vs& v) { return relu_gather_add_rows(v[0], none, v[1], none, v[2]); },
          {rnd(5, 3, 104), rnd(0, 3, 105), M(0, 3)});
  CHECK_THROWS_WITH_AS(relu_gather_add_rows(a, ia, b, ib, t.input(M::Zero(3, 2))),
                       doctest::Contains("relu_gather_add_rows: c is 3x2, expected 4x2"), Error);
  CHECK_THROWS_WITH_AS(relu_gather_add_rows(a, std::vector<Index>{0, 3}, b, std::vector<Index>{0, 0}, c),
                       doctest::Contains("ia[1] = 3 is outside [0, 3)"), Error);
}

TEST_CASE("segment softmax normalises each segment and column") {
  const std::vector<Index> seg = {2, 0, 2, 2, 0};  // segment 1 isolated
  Tape<double> t;
  const M s = rnd(5, 2, 81);
  auto y = segment_softmax(t.input(s), seg, 3);
  for (Index j = 0; j < 2; ++j) {
    // brute force for segment 2: rows 0, 2, 3
    const double den = std::exp(s(0, j)) + std::exp(s(2, j)) + std::exp(s(3, j));
    CHECK(y.value()(0, j) == doctest::Approx(std::exp(s(0, j)) / den));
    CHECK(y.value()(3, j) == doctest::Approx(std::exp(s(3, j)) / den));
    CHECK(y.value()(1, j) + y.value()(4, j) == doctest::Approx(1.0));
  }
  grad_ok([&](Tape<double>&, const Vs& v) { return segment_softmax(v[0], seg, 3); }, {s});
}

TEST_CASE("masked_fill with full and broadcast masks") {
  Tape<double> t;
  Mask m(1, 3);
  m << true, false, false;
  auto y = masked_fill(t.input(mat(2, 3, {1, 2, 3, 4, 5, 6})), m, -1.0);
  CHECK(y.value() == mat(2, 3, {-1, 2, 3, -1, 5, 6}));
  Mask full = Mask::Zero(2, 3);
  full(1, 2) = true;
  grad_ok([&](Tape<double>&, const Vs& v) { return masked_fill(v[0], m, 7.0); }, {rnd(2, 3, 91)});
  grad_ok([&](Tape<double>&, const Vs& v) { return masked_fill(v[0], full, 7.0); }, {rnd(2, 3, 92)});
  // -inf fill then softmax: masked keys get exactly zero weight
  auto p = softmax_rows(masked_fill(t.input(mat(1, 3, {1, 2, 3})), m, -std::numeric_limits<double>::infinity()));
  CHECK(p.value()(0, 0) == 0.0);
  CHECK_THROWS_AS(masked_fill(t.input(M(2, 2)), m, 0.0), Error);
}

TEST_CASE("smooth L1 follows torch (beta, beta = 0)") {
  Tape<double> t;
  auto a = t.input(mat(1, 4, {0.0, 0.5, 3.0, -2.0}));
  auto b = t.input(mat(1, 4, {0.0, 0.0, 0.0, 0.0}));
  // beta = 1: 0, 0.5*0.25, 3 - 0.5, 2 - 0.5
  CHECK(smooth_l1(a, b, 1.0).value() == mat(1, 4, {0, 0.125, 2.5, 1.5}));
  CHECK(smooth_l1(a, b, 0.0).value() == mat(1, 4, {0, 0.5, 3, 2}));
  grad_ok([](Tape<double>&, const Vs& v) { return smooth_l1(v[0], v[1], 0.7); }, {rnd(3, 4, 101), rnd(3, 4, 102)});
  grad_ok([](Tape<double>&, const Vs& v) { return smooth_l1(v[0], v[1], 0.7); }, {M(0, 2), rnd(1, 2, 103)});
}

TEST_CASE("cross-entropy and winner-take-all") {
  Tape<double> t;
  auto ce = cross_entropy(t.input(mat(1, 2, {0.0, std::log(3.0)})), std::vector<Index>{1});
  CHECK(ce.value()(0, 0) == doctest::Approx(-std::log(0.75)));
  CHECK_THROWS_AS(cross_entropy(t.input(mat(1, 2, {0, 0})), std::vector<Index>{2}), Error);
  const std::vector<Index> target = {0, 3, 2};
  grad_ok([&](Tape<double>&, const Vs& v) { return cross_entropy(v[0], target); }, {rnd(3, 4, 111)});
  grad_ok([&](Tape<double>&, const Vs& v) { return cross_entropy(v[0], std::vector<Index>{}); }, {M(0, 4)});

  auto costs = t.input(mat(2, 3, {3, 1, 2, 0, 5, 0}));
  auto w = winner_take_all(costs);
  CHECK(w.value() == mat(2, 1, {1, 0}));
  CHECK(argmin_rows(costs.value()) == std::vector<Index>{1, 0});
  t.backward(w, mat(2, 1, {1, 1}));
  CHECK(costs.grad() == mat(2, 3, {0, 1, 0, 1, 0, 0}));  // tie -> first mode
  grad_ok([](Tape<double>&, const Vs& v) { return winner_take_all(v[0]); }, {rnd(4, 6, 112)});
  grad_ok([](Tape<double>&, const Vs& v) { return winner_take_all(v[0]); }, {M(0, 6)});
}

TEST_CASE("a composite graph with fan-out checks end to end, with parameters") {
  ParameterStore<double> store;
  store.add("w1", rnd(4, 3, 121));
  store.add("b1", rnd(1, 4, 122));
  store.add("g", rnd(1, 4, 123));
  store.add("b", rnd(1, 4, 124));
  const std::vector<Index> seg = {0, 1, 1, 0, 2};
  auto f = [&](Tape<double>& t, const Vs& v) {
    auto h = gelu(linear(v[0], t.param(store.at("w1")), t.param(store.at("b1"))));     // 5 x 4
    auto pooled = gather_rows(scatter_mean_rows(h, seg, 5), seg);                          // h used 3 times
    auto n = layer_norm(add(h, pooled), t.param(store.at("g")), t.param(store.at("b")));  // 5 x 4
    auto a = segment_softmax(matmul(n, t.param(store.at("w1"))), seg, 5);                 // w1 used twice
    return mean(mul(a, tanh(slice_cols(n, 0, 3))));
  };
  grad_ok(f, {rnd(5, 3, 125)}, &store);
}

// column_blocks.hpp: linear_blocks and relu_gather_add_blocks against hand values and the separate operations.
namespace {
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
  grad_ok([](Tape<double>&, const Vs& w) { return three_blocks(w); }, {xv, a, ab, c, d, db});
  grad_ok([](Tape<double>&, const Vs& w) { return three_blocks(w); }, {M(0, 3), a, ab, c, d, db});
  // The same weight twice (a message layer's receiver and sender columns): both gradients add into it.
  grad_ok(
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
  grad_ok([&](Tape<double>&, const Vs& w) { return relu_gather_add_blocks(w[0], 2, ga, w[1], 1, gb, w[2]); },
               {xa, xb, xc});
  // Two blocks of the same matrix (a lane->lane relation's receiver and sender terms).
  grad_ok([&](Tape<double>&, const Vs& w) { return relu_gather_add_blocks(w[0], 4, ga, w[0], 0, ga, w[1]); },
               {xa, xc});
  const std::vector<Index> none;
  grad_ok([&](Tape<double>&, const Vs& w) { return relu_gather_add_blocks(w[0], 0, none, w[1], 0, none, w[2]); },
               {rnd(5, 3, 15), rnd(0, 3, 16), M(0, 3)});

  CHECK_THROWS_WITH_AS(relu_gather_add_blocks(a, 0, ia, b, 0, ib, t.input(M::Zero(2, 2))),
                       doctest::Contains("ia has 3 entries, ib 3, c has 2 rows"), Error);
  CHECK_THROWS_WITH_AS(relu_gather_add_blocks(a, 2, ia, b, 0, ib, c),
                       doctest::Contains("the blocks of 2 columns at a column 2 and b column 0 do not fit"), Error);
  CHECK_THROWS_WITH_AS(relu_gather_add_blocks(a, 0, std::vector<Index>{0, 2, 0}, b, 0, ib, c),
                       doctest::Contains("ia[1] = 2 is outside [0, 2)"), Error);
}
