#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "dyngraph/optim.hpp"

using namespace dyngraph;
using ad::ParameterStore;

namespace {

// A store with one 1 x 1 parameter "w" holding `w0`.
ParameterStore<double> scalar_store(double w0) {
  ParameterStore<double> s;
  s.add("w", RowMatrix<double>::Constant(1, 1, w0));
  return s;
}

// Sets the gradient of "w" and takes one step; returns the new value.
double step_with(optim::Optimizer<double>& opt, ParameterStore<double>& s, double g) {
  s.at("w").grad = RowMatrix<double>::Constant(1, 1, g);
  opt.step(s);
  return s.at("w").value(0, 0);
}

}  // namespace

TEST_CASE("Adam: two hand-computed steps with bias correction") {
  // lr 0.1, betas (0.9, 0.999), eps 1e-8, w0 = 1, gradients 0.5 then -1.
  // Step 1: m = 0.05, v = 0.00025, m_hat = 0.5, sqrt(v_hat) = 0.5: w = 1 - 0.1 * 0.5 / (0.5 + 1e-8).
  // Step 2: m = -0.055, v = 0.00124975, bias1 = 0.19, bias2 = 0.001999:
  //         w = w1 + 0.1 / 0.19 * 0.055 / (sqrt(0.00124975) / sqrt(0.001999) + 1e-8).
  auto s = scalar_store(1.0);
  optim::Adam<double> adam({.lr = 0.1});
  const double w1 = 1.0 - 0.1 * 0.5 / (0.5 + 1e-8);
  CHECK(step_with(adam, s, 0.5) == doctest::Approx(w1).epsilon(1e-15));
  const double w2 = w1 + 0.1 / 0.19 * 0.055 / (std::sqrt(0.00124975) / std::sqrt(0.001999) + 1e-8);
  CHECK(step_with(adam, s, -1.0) == doctest::Approx(w2).epsilon(1e-14));
  CHECK(w2 == doctest::Approx(0.9366101).epsilon(1e-6));  // the same number, evaluated by hand
  CHECK(adam.steps() == 2);
  CHECK(adam.state().at("w").step == 2);
  CHECK(adam.state().at("w").buffers.at("exp_avg")(0, 0) == doctest::Approx(-0.055).epsilon(1e-14));
  CHECK(adam.state().at("w").buffers.at("exp_avg_sq")(0, 0) == doctest::Approx(0.00124975).epsilon(1e-14));
}

TEST_CASE("Adam adds L2 decay to the gradient, AdamW decays the weight directly") {
  // First step: m_hat / sqrt(v_hat) = sign(g) = 1 for any g > 0.
  auto a = scalar_store(1.0);
  optim::Adam<double> adam({.lr = 0.1, .weight_decay = 0.1});
  // g = 0.5 + 0.1 * 1 = 0.6: w = 1 - 0.1 * 0.6 / (0.6 + 1e-8)
  CHECK(step_with(adam, a, 0.5) == doctest::Approx(1.0 - 0.1 * 0.6 / (0.6 + 1e-8)).epsilon(1e-15));
  auto b = scalar_store(1.0);
  optim::AdamW<double> adamw({.lr = 0.1, .weight_decay = 0.1});
  // w = 1 * (1 - 0.1 * 0.1) - 0.1 * 0.5 / (0.5 + 1e-8)
  CHECK(step_with(adamw, b, 0.5) == doctest::Approx(0.99 - 0.1 * 0.5 / (0.5 + 1e-8)).epsilon(1e-15));
  CHECK(optim::AdamW<double>().options().weight_decay == 0.01);
}

TEST_CASE("SGD: plain, momentum, dampening, Nesterov and weight decay, by hand") {
  {
    auto s = scalar_store(1.0);
    optim::SGD<double> sgd({.lr = 0.1, .momentum = 0.9});
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(0.9));   // b = 1
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(0.71));  // b = 0.9 + 1 = 1.9
  }
  {
    auto s = scalar_store(1.0);
    optim::SGD<double> sgd({.lr = 0.1, .momentum = 0.9, .dampening = 0.5});
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(0.9));   // the first buffer is g, undamped
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(0.76));  // b = 0.9 + 0.5 = 1.4
  }
  {
    auto s = scalar_store(1.0);
    optim::SGD<double> sgd({.lr = 0.1, .momentum = 0.9, .nesterov = true});
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(0.81));   // d = 1 + 0.9 * 1
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(0.539));  // b = 1.9, d = 1 + 0.9 * 1.9 = 2.71
  }
  {
    auto s = scalar_store(2.0);
    optim::SGD<double> sgd({.lr = 0.1, .weight_decay = 0.5});
    CHECK(step_with(sgd, s, 1.0) == doctest::Approx(1.8));  // g = 1 + 0.5 * 2 = 2
    CHECK(sgd.state().at("w").buffers.empty());
  }
  CHECK_THROWS_AS(optim::SGD<double>({.lr = 0.1, .nesterov = true}), Error);
}

TEST_CASE("optimizers skip parameters without a gradient and keep per-parameter step counts") {
  ParameterStore<double> s;
  s.add("a", RowMatrix<double>::Constant(1, 2, 1.0));
  s.add("b", RowMatrix<double>::Constant(2, 1, 1.0));
  optim::Adam<double> adam({.lr = 0.1});
  s.at("a").grad = RowMatrix<double>::Constant(1, 2, 1.0);
  adam.step(s);
  CHECK(s.at("b").value == RowMatrix<double>::Constant(2, 1, 1.0));
  CHECK(adam.state().count("b") == 0);
  s.at("b").grad = RowMatrix<double>::Constant(2, 1, 1.0);
  adam.step(s);
  CHECK(adam.state().at("a").step == 2);
  CHECK(adam.state().at("b").step == 1);
  // b's first own step is bias-corrected as a first step: w = 1 - 0.1 * 1 / (1 + 1e-8).
  CHECK(s.at("b").value(1, 0) == doctest::Approx(1.0 - 0.1 / (1.0 + 1e-8)).epsilon(1e-15));
  s.at("a").grad = RowMatrix<double>::Zero(2, 2);
  CHECK_THROWS_AS(adam.step(s), Error);
}

TEST_CASE("clip_grad_norm scales by max_norm / (norm + 1e-6) only when the norm is too large") {
  ParameterStore<double> s;
  s.add("a", 1, 2).grad = (RowMatrix<double>(1, 2) << 3.0, 4.0).finished();
  s.add("b", 1, 1).grad = RowMatrix<double>::Constant(1, 1, 12.0);
  s.add("c", 1, 3);  // no gradient: ignored
  CHECK(optim::global_grad_norm(s) == doctest::Approx(13.0));
  CHECK(optim::clip_grad_norm(s, 20.0) == doctest::Approx(13.0));
  CHECK(s.at("b").grad(0, 0) == 12.0);
  CHECK(optim::clip_grad_norm(s, 6.5) == doctest::Approx(13.0));
  const double k = 6.5 / (13.0 + 1e-6);
  CHECK(s.at("a").grad(0, 1) == doctest::Approx(4.0 * k).epsilon(1e-15));
  CHECK(s.at("b").grad(0, 0) == doctest::Approx(12.0 * k).epsilon(1e-15));
  CHECK(optim::global_grad_norm(s) == doctest::Approx(6.5).epsilon(1e-6));
  CHECK_THROWS_AS(optim::clip_grad_norm(s, 0.0), Error);
}

TEST_CASE("learning-rate schedules and their composition") {
  const auto steps = optim::step_decay(2, 0.5);
  CHECK(steps(0) == 1.0);
  CHECK(steps(1) == 1.0);
  CHECK(steps(2) == 0.5);
  CHECK(steps(5) == 0.25);
  const auto cos = optim::cosine_decay(4);
  CHECK(cos(0) == doctest::Approx(1.0));
  CHECK(cos(1) == doctest::Approx(0.8535533906));  // (1 + cos(pi/4)) / 2
  CHECK(cos(2) == doctest::Approx(0.5));
  CHECK(cos(4) == doctest::Approx(0.0));
  CHECK(cos(9) == doctest::Approx(0.0));
  CHECK(optim::cosine_decay(2, 0.1)(2) == doctest::Approx(0.1));
  const auto warm = optim::linear_warmup(4);
  CHECK(warm(0) == 0.25);
  CHECK(warm(2) == 0.75);
  CHECK(warm(3) == 1.0);
  CHECK(warm(100) == 1.0);
  const auto both = optim::linear_warmup(2).then(2, optim::cosine_decay(2));
  const std::vector<double> want{0.5, 1.0, 1.0, 0.5, 0.0, 0.0};
  for (int i = 0; i < 6; ++i) CHECK(both(i) == doctest::Approx(want[static_cast<std::size_t>(i)]));
  const auto prod = optim::linear_warmup(2) * optim::step_decay(1, 0.5);
  CHECK(prod(0) == doctest::Approx(0.5));
  CHECK(prod(2) == doctest::Approx(0.25));
  CHECK(optim::constant_schedule()(7) == 1.0);
  // Driving an optimizer: the factor is applied before each step.
  auto s = scalar_store(1.0);
  optim::SGD<double> sgd({.lr = 1.0});
  for (int i = 0; i < 2; ++i) {
    sgd.set_learning_rate(0.1 * warm(sgd.steps()));
    step_with(sgd, s, 1.0);
  }
  CHECK(s.at("w").value(0, 0) == doctest::Approx(1.0 - 0.025 - 0.05));
}
