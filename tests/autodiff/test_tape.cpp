#include <doctest/doctest.h>

#include <array>
#include <memory>
#include <utility>

#include "autodiff_fixtures.hpp"
#include "dyngraph/autodiff.hpp"

using namespace dyngraph;
using namespace dyngraph::ad;
using namespace autodiff_test;

namespace {
RowMatrix<double> M3() { return RowMatrix<double>::Identity(3, 3); }
}  // namespace

TEST_CASE("matmul value and gradients match a hand-computed case") {
  Tape<double> t;
  auto a = t.input(mat(1, 2, {1, 2}));
  auto b = t.input(mat(2, 1, {3, 4}));
  auto y = matmul(a, b);  // 1*3 + 2*4 = 11
  CHECK(y.value()(0, 0) == 11.0);
  t.backward(y);
  CHECK(a.grad() == mat(1, 2, {3, 4}));
  CHECK(b.grad() == mat(2, 1, {1, 2}));
}

TEST_CASE("a node used twice accumulates both contributions (no double visit)") {
  Tape<double> t;
  auto x = t.input(mat(1, 1, {3}));
  auto y = mul(x, x);      // x^2
  auto z = add(y, x);      // x^2 + x, x has fan-out 3
  t.backward(z);
  CHECK(x.grad()(0, 0) == doctest::Approx(7.0));  // 2x + 1
}

TEST_CASE("backward adds into existing gradients, and parameter gradients land in the store") {
  ParameterStore<double> store;
  auto& w = store.add("layer.weight", mat(1, 2, {2, -1}));
  CHECK_FALSE(w.has_grad());
  for (int step = 0; step < 2; ++step) {
    Tape<double> t;
    auto x = t.constant(mat(1, 2, {1, 5}));
    auto loss = sum(mul(t.param(w), x));
    t.backward(loss);
    // A second backward on the same tape adds the node gradient once more, but never flushes twice.
    CHECK(w.grad == mat(1, 2, {1, 5}) * double(step + 1));
  }
  store.zero_grad();
  CHECK(w.grad == RowMatrix<double>::Zero(1, 2));
}

TEST_CASE("two losses on one tape: each backward adds its own gradient once") {
  Tape<double> t;
  auto x = t.input(mat(1, 1, {3}));
  auto h = mul(x, x);             // shared intermediate
  auto loss1 = scale(h, 2.0);     // d/dx = 4x = 12
  t.backward(loss1);
  CHECK(x.grad()(0, 0) == doctest::Approx(12.0));
  auto loss2 = add(h, x);         // d/dx = 2x + 1 = 7, recorded after the first backward
  t.backward(loss2);
  CHECK(x.grad()(0, 0) == doctest::Approx(19.0));
  CHECK(h.grad().size() == 0);    // intermediate gradients are consumed
  t.backward(loss2);              // the same loss again adds again
  CHECK(x.grad()(0, 0) == doctest::Approx(26.0));
}

TEST_CASE("reset reuses the value buffers of the previous recording") {
  Tape<double> t;
  const double* first = nullptr;
  for (int i = 0; i < 2; ++i) {
    t.reset();
    auto y = matmul(t.input(M3()), t.input(M3()));
    if (i == 0) first = y.value().data();
    else CHECK(y.value().data() == first);
  }
}

TEST_CASE("parameter gradients can stay on the tape for data-parallel reduction") {
  ParameterStore<double> store;
  auto& w = store.add("w", mat(1, 1, {2}));
  Tape<double> t;
  auto loss = mul(t.param(w), t.param(w));  // same node twice
  CHECK(t.size() == 2);
  t.backward(loss, BackwardOptions{.flush_parameter_grads = false});
  CHECK_FALSE(w.has_grad());
  const auto grads = t.parameter_grads();
  REQUIRE(grads.size() == 1);
  CHECK(grads[0].first == &w);
  CHECK((*grads[0].second)(0, 0) == 4.0);
  t.flush_parameter_grads();
  CHECK(w.grad(0, 0) == 4.0);
  CHECK(t.parameter_grads().empty());
}

TEST_CASE("a flushing backward adds into Parameter::grad, also after a non-flushing one on the same tape") {
  ParameterStore<double> store;
  auto& w = store.add("w", mat(1, 1, {2}));
  auto& u = store.add("u", mat(1, 1, {3}));
  w.grad = mat(1, 1, {10});  // an earlier gradient is kept and added to
  Tape<double> t;
  auto loss = mul(t.param(w), t.param(w));  // d/dw = 2w = 4
  t.backward(loss, BackwardOptions{.flush_parameter_grads = false});
  CHECK(w.grad(0, 0) == 10.0);
  auto loss2 = mul(t.param(w), t.param(u));  // d/dw = u = 3, d/du = w = 2
  t.backward(loss2);  // w's tape gradient (4) accumulates 3 on the tape and is flushed; u's goes to u.grad
  CHECK(w.grad(0, 0) == 17.0);
  CHECK(u.grad(0, 0) == 2.0);
  CHECK(t.parameter_grads().empty());
  CHECK(t.param(u).grad().size() == 0);  // nothing left on the tape
  t.backward(loss2);
  CHECK(w.grad(0, 0) == 20.0);
  CHECK(u.grad(0, 0) == 4.0);
  t.backward(loss2, BackwardOptions{.flush_parameter_grads = false});  // after a flushing one: on the tape again
  CHECK(u.grad(0, 0) == 4.0);
  REQUIRE(t.parameter_grads().size() == 2);
  t.flush_parameter_grads();
  CHECK(w.grad(0, 0) == 23.0);
  CHECK(u.grad(0, 0) == 6.0);
}

TEST_CASE("no-grad mode records values only and allocates no gradient") {
  ParameterStore<double> store;
  auto& w = store.add("w", mat(2, 2, {1, 2, 3, 4}));
  Tape<double> t;
  {
    NoGradGuard<double> guard(t);
    auto y = matmul(t.input(mat(1, 2, {1, 1})), t.param(w));
    CHECK(y.value() == mat(1, 2, {4, 6}));
    CHECK_FALSE(y.requires_grad());
    t.backward(sum(y));  // nothing to do
    CHECK(y.grad().size() == 0);
  }
  CHECK(t.grad_enabled());
  CHECK_FALSE(w.has_grad());
}

TEST_CASE("reset keeps slots and lets the same program run again with the same results") {
  Tape<double> t;
  RowMatrix<double> first;
  for (int i = 0; i < 3; ++i) {
    t.reset();
    auto x = t.input(mat(2, 2, {1, -2, 3, -4}));
    auto y = sum(relu(x));
    t.backward(y);
    if (i == 0) first = x.grad();
    CHECK(x.grad() == first);
    CHECK(x.grad() == mat(2, 2, {1, 0, 1, 0}));
  }
  CHECK(t.size() == 3);
}

TEST_CASE("tape errors are reported, not undefined") {
  Tape<double> t, other;
  auto a = t.input(mat(2, 3, {1, 2, 3, 4, 5, 6}));
  auto b = other.input(mat(3, 1, {1, 2, 3}));
  CHECK_THROWS_AS(matmul(a, b), Error);
  CHECK_THROWS_AS(matmul(a, t.input(mat(2, 1, {1, 2}))), Error);
  CHECK_THROWS_AS(t.backward(a), Error);  // not 1x1
  CHECK_THROWS_AS(t.backward(a, RowMatrix<double>::Zero(3, 2)), Error);
  CHECK_THROWS_AS(add(a, t.input(RowMatrix<double>::Zero(3, 3))), Error);
}

TEST_CASE("ParameterStore: names, order, lookup") {
  ParameterStore<float> store;
  store.add("encoder.agent.layers.0.attn.q_proj.weight", 4, 4);
  store.add("encoder.agent.layers.0.attn.q_proj.bias", 1, 4);
  store.add("head.weight", 2, 4);
  CHECK(store.size() == 3);
  CHECK(store.scalar_count() == 16 + 4 + 8);
  std::vector<std::string> names;
  for (const auto& p : store) names.push_back(p.name);
  CHECK(names == std::vector<std::string>{"encoder.agent.layers.0.attn.q_proj.weight",
                                          "encoder.agent.layers.0.attn.q_proj.bias", "head.weight"});
  CHECK(store.at("head.weight").index == 2);
  CHECK(store.find("nope") == nullptr);
  CHECK_THROWS_AS(store.at("nope"), Error);
  CHECK_THROWS_AS(store.add("head.weight", 1, 1), Error);
  CHECK_THROWS_AS(store.add("bad..name", 1, 1), Error);
  CHECK_THROWS_AS(store.add("", 1, 1), Error);
  CHECK_THROWS_AS(store.add("trailing.", 1, 1), Error);
  CHECK_THROWS_AS(store.add("sp ace", 1, 1), Error);
  CHECK(join_name("encoder", "weight") == "encoder.weight");
  CHECK(join_name("", "weight") == "weight");
}

TEST_CASE("a gradient's first contribution assigns it and later ones add, in either sweep order and on a reused tape") {
  // h = x * x feeds operations whose first contribution assigns h's gradient (add, relu, layer_norm's x, the
  // per-edge term of relu_gather_add_rows, add_n) and ones that always add (gather_rows' scatter-add, a
  // broadcast operand of add); the sweep meets them in creation order reversed, so both orders are recorded.
  const std::vector<Index> rows{0, 2, 2, 1}, sources{1, 0, 4, 4};
  const auto program = [&](const std::vector<Var<double>>& in, bool accumulating_first) {
    const Var<double> h = mul(in[0], in[0]);
    const Var<double> row = mul(in[1], in[1]);  // 1 x 3, broadcast down h's rows
    std::vector<Var<double>> terms;
    const auto accumulating = [&] {
      terms.push_back(gather_rows(h, std::span<const Index>(rows)));
      terms.push_back(add(h, row));
    };
    if (accumulating_first) accumulating();
    terms.push_back(relu(h));
    terms.push_back(layer_norm(h, in[1], in[1]));
    terms.push_back(relu_gather_add_rows(in[2], std::span<const Index>(sources), in[2],
                                         std::span<const Index>(rows), h));
    terms.push_back(h);  // add_n's own term
    if (!accumulating_first) accumulating();
    return add_n(std::span<const Var<double>>(terms));
  };
  const std::vector<RowMatrix<double>> inputs{
      mat(4, 3, {0.5, -1, 2, 0.3, 1.5, -0.7, -2, 0.2, 0.9, 1.1, -0.4, 0.6}), mat(1, 3, {0.8, -1.2, 0.5}),
      mat(5, 3, {1, -2, 0.5, 0.1, 0.7, -0.3, -1, 0.4, 2, 0.6, -0.8, 0.2, 1.3, -0.1, -0.9})};
  for (bool accumulating_first : {false, true}) {
    CAPTURE(accumulating_first);
    const GradFunction f = [&](Tape<double>&, const std::vector<Var<double>>& in) {
      return program(in, accumulating_first);
    };
    const auto r = check_gradients(f, inputs);
    CHECK_MESSAGE(r.ok, r.report);
    // A reused tape keeps the previous pass's gradient buffers: an assigned gradient must not see them.
    const auto gradients = [&](Tape<double>& t) {
      std::vector<Var<double>> in;
      for (const auto& m : inputs) in.push_back(t.input(m));
      t.backward(program(in, accumulating_first), RowMatrix<double>::Constant(4, 3, 0.25));
      std::vector<RowMatrix<double>> out;
      for (const auto& v : in) out.push_back(v.grad());
      return out;
    };
    Tape<double> fresh, reused;
    const auto expected = gradients(fresh);
    (void)gradients(reused);
    reused.reset();
    const auto again = gradients(reused);
    for (std::size_t i = 0; i < expected.size(); ++i) CHECK(again[i] == expected[i]);
  }
}

TEST_CASE("layer_norm of a row that is also its own gamma and beta: every contribution reaches the row") {
  // h is an operation node, so layer_norm may assign its gradient; gamma's and beta's terms land in the same one.
  const GradFunction f = [](Tape<double>&, const std::vector<Var<double>>& in) {
    const Var<double> h = mul(in[0], in[0]);
    return layer_norm(h, h, h);
  };
  const auto r = check_gradients(f, {mat(1, 4, {0.5, -1.2, 2.0, 0.3})});
  CHECK_MESSAGE(r.ok, r.report);
}

TEST_CASE("check_gradients catches a wrong gradient and an overwriting backward") {
  // A deliberately wrong op: value x^2, backward claims 3x.
  const GradFunction wrong = [](Tape<double>& t, const std::vector<Var<double>>& in) {
    const Index out = t.push_op(in[0].rows(), in[0].cols(), {in[0].id});
    t.value_mut(out) = in[0].value().array().square().matrix();
    if (t.requires_grad(out))
      t.set_backward(out, [ia = in[0].id, out](Tape<double>& tp) {
        tp.grad_acc(ia).array() += 3.0 * tp.value(ia).array() * tp.grad(out).array();
      });
    return t.var(out);
  };
  CHECK_FALSE(check_gradients(wrong, {mat(1, 3, {0.5, -1, 2})}).ok);
  // Right derivative but assigns instead of adding.
  const GradFunction overwrite = [](Tape<double>& t, const std::vector<Var<double>>& in) {
    const Index out = t.push_op(in[0].rows(), in[0].cols(), {in[0].id});
    t.value_mut(out) = in[0].value().array().square().matrix();
    if (t.requires_grad(out))
      t.set_backward(out, [ia = in[0].id, out](Tape<double>& tp) {
        tp.grad_acc(ia) = (2.0 * tp.value(ia).array() * tp.grad(out).array()).matrix();
      });
    return t.var(out);
  };
  CHECK_FALSE(check_gradients(overwrite, {mat(1, 3, {0.5, -1, 2})}).ok);
  const GradFunction right = [](Tape<double>&, const std::vector<Var<double>>& in) { return square(in[0]); };
  const auto r = check_gradients(right, {mat(1, 3, {0.5, -1, 2})});
  CHECK_MESSAGE(r.ok, r.report);
}

TEST_CASE("BackwardClosure calls, moves and destroys its callable exactly once, in place or on the heap") {
  Tape<double> t;
  BackwardClosure<double> empty;
  CHECK_FALSE(empty);
  BackwardClosure<double> cleared = nullptr;
  CHECK_FALSE(cleared);

  // Trivially copyable and small: stored in place, moved by copying its bytes.
  int calls = 0;
  BackwardClosure<double> small = [&calls, step = 2](Tape<double>&) { calls += step; };
  BackwardClosure<double> moved_small = std::move(small);
  CHECK_FALSE(small);  // a moved-from closure is empty
  REQUIRE(moved_small);
  moved_small(t);
  CHECK(calls == 2);

  // Not trivially copyable (owns a shared_ptr), small and larger than the inline storage: each copy of the
  // shared_ptr that the closure holds is alive while the closure holds it and gone once it is cleared.
  auto token = std::make_shared<int>(5);
  std::array<double, 2 * BackwardClosure<double>::inline_bytes / sizeof(double)> big_capture{};
  big_capture.back() = 3.0;
  BackwardClosure<double> owning = [token, &calls](Tape<double>&) { calls += *token; };
  BackwardClosure<double> heap = [token, big_capture, &calls](Tape<double>&) {
    calls += static_cast<int>(big_capture.back());
  };
  CHECK(token.use_count() == 3);
  BackwardClosure<double> owning_moved = std::move(owning);
  BackwardClosure<double> heap_moved = std::move(heap);
  CHECK(token.use_count() == 3);
  CHECK_FALSE(owning);
  CHECK_FALSE(heap);  
  owning_moved(t);
  heap_moved(t);
  CHECK(calls == 2 + 5 + 3);

  // Move assignment destroys the callable it replaces; = nullptr destroys the held one.
  owning_moved = std::move(heap_moved);
  CHECK(token.use_count() == 2);
  owning_moved(t);
  CHECK(calls == 13);
  owning_moved = nullptr;
  CHECK_FALSE(owning_moved);
  CHECK(token.use_count() == 1);
}

TEST_CASE("backward closures that own memory survive the tape's growth and are released by reset") {
  auto token = std::make_shared<int>(1);
  Tape<double> t;
  auto x = t.input(mat(1, 1, {2}));
  Var<double> y = x;
  for (int k = 0; k < 100; ++k) {  // the node vector reallocates several times with the closures in it
    const Index out = t.push_op(1, 1, {y.id});
    t.value_mut(out) = y.value();
    t.set_backward(out, [iy = y.id, out, token](Tape<double>& tp) {
      tp.grad_acc(iy) += tp.grad(out) * double(*token);
    });
    y = t.var(out);
  }
  CHECK(token.use_count() == 101);
  t.backward(y);
  CHECK(x.grad()(0, 0) == 1.0);
  t.reset();
  CHECK(token.use_count() == 1);
}
