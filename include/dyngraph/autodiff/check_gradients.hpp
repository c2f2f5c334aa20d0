#pragma once
/// \file
/// `check_gradients`: compares reverse-mode gradients with central finite differences, in double, in the
/// spirit of dlib's `test_layer`.
///
/// For a function f(tape, inputs) -> out (any shape, parameters may be read from a ParameterStore<double>):
///  - draws a random cotangent r of out's shape and checks d<out, r>/d(each input, each parameter);
///  - seeds every input and parameter gradient with random non-zero values before backward and subtracts
///    them afterwards, so a backward that assigns instead of adding (+=) is caught;
///  - checks that a no-grad forward gives the same value;
///  - central differences with step eps_rel * max(1, |x|) per element;
///  - error per matrix: ||analytic - numeric|| / max(||analytic|| + ||numeric||, denominator_floor).
/// f must be deterministic (same value for the same inputs). Cost: 2 forward passes per scalar checked.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/autodiff/tape.hpp"

namespace dyngraph::ad {

struct GradCheckOptions {
  double eps_rel = 1e-5;            ///< finite-difference step relative to max(1, |x|)
  double tolerance = 1e-6;          ///< largest accepted error (see file comment)
  double denominator_floor = 1e-2;  ///< keeps the error finite when both gradients are ~0
  std::uint64_t seed = 12345;       ///< seeds the cotangent and the pre-seeded gradients
};

struct GradCheckResult {
  bool ok = true;
  double max_error = 0.0;  ///< largest error over all inputs and parameters
  std::string report;      ///< one line per checked matrix, plus any failure reason
  explicit operator bool() const noexcept { return ok; }
};

namespace detail {

inline RowMatrix<double> random_matrix(Index rows, Index cols, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  RowMatrix<double> m(rows, cols);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = u(rng);
  return m;
}

inline double gradient_error(const RowMatrix<double>& analytic, const RowMatrix<double>& numeric, double floor) {
  if (analytic.size() == 0) return 0.0;
  const double diff = (analytic - numeric).norm();
  return diff / std::max(analytic.norm() + numeric.norm(), floor);
}

// The function check_gradients checks, with its type erased: `call(context, tape, inputs)`.
struct GradCheckFunction {
  void* context;
  Var<double> (*call)(void* context, Tape<double>& tape, const std::vector<Var<double>>& inputs);
  Var<double> operator()(Tape<double>& tape, const std::vector<Var<double>>& inputs) const {
    return call(context, tape, inputs);
  }
};

// The body of check_gradients, one copy whatever the number of functions checked. A template (instantiated for
// double only: Scalar stands for double) so that only a file that checks gradients compiles it; with
// DYNGRAPH_COMPILED it is compiled once, in the dyngraph::compiled library (the list at the end of this header).
template <class Scalar>
GradCheckResult check_gradients_erased(const GradCheckFunction& f, const std::vector<RowMatrix<Scalar>>& inputs,
                                       ParameterStore<Scalar>* params, GradCheckOptions opt) {
  GradCheckResult result;
  std::ostringstream report;
  std::mt19937_64 rng(opt.seed);
  auto fail = [&](const std::string& why) {
    result.ok = false;
    report << "FAIL: " << why << "\n";
  };

  // Analytic pass with pre-seeded gradients.
  Tape<Scalar> tape;
  std::vector<Var<Scalar>> vars;
  for (const auto& m : inputs) vars.push_back(tape.input(m));
  const Var<Scalar> out = f(tape, vars);
  const RowMatrix<Scalar> out_value = out.value();
  if (!out_value.allFinite()) fail("the output has non-finite entries");
  const RowMatrix<Scalar> cotangent = detail::random_matrix(out_value.rows(), out_value.cols(), rng);

  std::vector<RowMatrix<Scalar>> input_seed;
  for (const auto& v : vars) {
    input_seed.push_back(detail::random_matrix(v.rows(), v.cols(), rng));
    tape.grad_acc(v.id) += input_seed.back();
  }
  std::vector<RowMatrix<Scalar>> saved_grad, param_seed;
  const Index np = params != nullptr ? params->size() : 0;
  for (Index i = 0; i < np; ++i) {
    Parameter<Scalar>& p = (*params)[i];
    saved_grad.push_back(p.grad);
    param_seed.push_back(detail::random_matrix(p.value.rows(), p.value.cols(), rng));
    p.grad = param_seed.back();
  }
  tape.backward(out, cotangent);
  std::vector<RowMatrix<Scalar>> analytic_inputs, analytic_params;
  for (std::size_t i = 0; i < vars.size(); ++i) analytic_inputs.push_back(vars[i].grad() - input_seed[i]);
  for (Index i = 0; i < np; ++i) {
    Parameter<Scalar>& p = (*params)[i];
    analytic_params.push_back(p.grad - param_seed[static_cast<std::size_t>(i)]);
    p.grad = saved_grad[static_cast<std::size_t>(i)];
  }

  // <f(inputs), cotangent> without recording gradients.
  auto objective = [&](const std::vector<RowMatrix<Scalar>>& xs, RowMatrix<Scalar>* value_out) {
    Tape<Scalar> t;
    NoGradGuard<Scalar> guard(t);
    std::vector<Var<Scalar>> vs;
    for (const auto& m : xs) vs.push_back(t.input(m));
    const Var<Scalar> o = f(t, vs);
    if (value_out != nullptr) *value_out = o.value();
    return (o.value().array() * cotangent.array()).sum();
  };
  {
    RowMatrix<Scalar> nograd_value;
    objective(inputs, &nograd_value);
    if (nograd_value.rows() != out_value.rows() || nograd_value.cols() != out_value.cols() ||
        !((nograd_value - out_value).array().abs() <= 1e-12 * (1.0 + out_value.array().abs())).all())
      fail("the no-grad forward differs from the recording forward");
  }
  auto step_for = [&](double x) { return opt.eps_rel * std::max(1.0, std::abs(x)); };
  auto record = [&](const std::string& what, const RowMatrix<Scalar>& analytic, const RowMatrix<Scalar>& numeric) {
    const double e = detail::gradient_error(analytic, numeric, opt.denominator_floor);
    result.max_error = std::max(result.max_error, e);
    report << what << " (" << analytic.rows() << "x" << analytic.cols() << "): error " << e << "\n";
    if (!(e <= opt.tolerance)) fail(what + ": analytic and numeric gradients differ");
  };

  std::vector<RowMatrix<Scalar>> xs = inputs;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    RowMatrix<Scalar> numeric(xs[i].rows(), xs[i].cols());
    for (Index k = 0; k < xs[i].size(); ++k) {
      const double x0 = xs[i].data()[k];
      const double h = step_for(x0);
      xs[i].data()[k] = x0 + h;
      const double fp = objective(xs, nullptr);
      xs[i].data()[k] = x0 - h;
      const double fm = objective(xs, nullptr);
      xs[i].data()[k] = x0;
      numeric.data()[k] = (fp - fm) / (2.0 * h);
    }
    if (analytic_inputs[i].rows() != numeric.rows() || analytic_inputs[i].cols() != numeric.cols()) {
      fail("input " + std::to_string(i) + ": gradient has the wrong shape");
      continue;
    }
    record("input " + std::to_string(i), analytic_inputs[i], numeric);
  }
  for (Index i = 0; i < np; ++i) {
    Parameter<Scalar>& p = (*params)[i];
    RowMatrix<Scalar> numeric(p.value.rows(), p.value.cols());
    for (Index k = 0; k < p.value.size(); ++k) {
      const double x0 = p.value.data()[k];
      const double h = step_for(x0);
      p.value.data()[k] = x0 + h;
      const double fp = objective(inputs, nullptr);
      p.value.data()[k] = x0 - h;
      const double fm = objective(inputs, nullptr);
      p.value.data()[k] = x0;
      numeric.data()[k] = (fp - fm) / (2.0 * h);
    }
    record("parameter " + p.name, analytic_params[static_cast<std::size_t>(i)], numeric);
  }
  result.report = report.str();
  return result;
}

}  // namespace detail

/// Checks the gradients of `f` with respect to every matrix of `inputs` and every parameter of `params`
/// (nullptr: none). `f` is called as `Var<double> f(Tape<double>&, const std::vector<Var<double>>& inputs)`
/// and may call `tape.param(params->at(name))`. Parameter values are perturbed in place and restored;
/// parameter gradients are restored to what they were. (Only the call of f depends on F: the check itself is
/// compiled once per translation unit, or once in dyngraph::compiled.)
template <class F>
GradCheckResult check_gradients(F&& f, const std::vector<RowMatrix<double>>& inputs,
                                ParameterStore<double>* params = nullptr, GradCheckOptions opt = {}) {
  using Fn = std::remove_reference_t<F>;
  const detail::GradCheckFunction erased{
      const_cast<void*>(static_cast<const void*>(std::addressof(f))),
      [](void* context, Tape<double>& tape, const std::vector<Var<double>>& vars) -> Var<double> {
        return (*static_cast<Fn*>(context))(tape, vars);
      }};
  return detail::check_gradients_erased<double>(erased, inputs, params, opt);
}

// The one instantiation of this header (double only, so not a float-and-double list): extern with
// DYNGRAPH_COMPILED, defined once in the dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_CHECK_GRADIENTS_DOUBLE(PREFIX)                                       \
  PREFIX template GradCheckResult detail::check_gradients_erased<double>(                              \
      const detail::GradCheckFunction&, const std::vector<RowMatrix<double>>&, ParameterStore<double>*, \
      GradCheckOptions);
#if defined(DYNGRAPH_COMPILED)
DYNGRAPH_INSTANTIATIONS_AD_CHECK_GRADIENTS_DOUBLE(extern)
#endif

}  // namespace dyngraph::ad
