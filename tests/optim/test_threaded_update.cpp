// The whole-store passes split over intra-op threads (ParameterStore::for_each_gradient_chunk): which chunks they
// visit, the gradient norm against a long-double brute-force sum, and that zero_grad, the norm, clipping and the
// Adam, AdamW and SGD steps give the same values and buffers, bit for bit, at 1, 2 and 3 threads (also when a
// step zeroes the gradients it read).
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <initializer_list>
#include <limits>
#include <mutex>
#include <random>
#include <set>
#include <thread>
#include <tuple>
#include <vector>

#include "dyngraph/optim.hpp"
#include "dyngraph/parallel.hpp"

using namespace dyngraph;

namespace {

// Parameters of awkward sizes (one chunk exactly, one element past a chunk, a long one, small ones) and one
// without a gradient; gradients spread over six orders of magnitude, both signs. About 420 k scalars: enough for
// the passes to split over the threads (parallel::min_parallel_elements).
void fill(ad::ParameterStore<float>& store, unsigned seed) {
  const std::vector<std::pair<Index, Index>> shapes{{300, 1000}, {7, 3}, {1, ad::gradient_chunk},
                                                     {1, ad::gradient_chunk + 1}, {256, 256}, {1, 1}, {40, 5}};
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0), exponent(-3.0, 3.0);
  for (std::size_t k = 0; k < shapes.size(); ++k) {
    auto& p = store.add("p" + std::to_string(k), RowMatrix<float>::Zero(shapes[k].first, shapes[k].second));
    p.grad.resize(p.value.rows(), p.value.cols());
    for (Index i = 0; i < p.value.size(); ++i) {
      p.value.data()[i] = static_cast<float>(mantissa(rng));
      p.grad.data()[i] = static_cast<float>(mantissa(rng) * std::pow(10.0, exponent(rng)));
    }
  }
  store.add("no_grad", 3, 3);
}

std::vector<RowMatrix<float>> values_and_grads(const ad::ParameterStore<float>& store) {
  std::vector<RowMatrix<float>> out;
  for (const auto& p : store) {
    out.push_back(p.value);
    out.push_back(p.grad);
  }
  return out;
}

bool identical(const std::vector<RowMatrix<float>>& a, const std::vector<RowMatrix<float>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].rows() != b[i].rows() || a[i].cols() != b[i].cols() || !(a[i].array() == b[i].array()).all()) return false;
  return true;
}

// Three steps of `opt` from a fresh store, each on its own gradient: the values, the gradients and every state
// buffer afterwards.
template <class Opt>
std::vector<RowMatrix<float>> after_three_steps(Opt opt) {
  ad::ParameterStore<float> store;
  fill(store, 5);
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (int step = 0; step < 3; ++step) {
    for (auto& p : store)
      if (p.has_grad())
        for (Index i = 0; i < p.grad.size(); ++i) p.grad.data()[i] = u(rng);
    opt.step(store);
  }
  std::vector<RowMatrix<float>> out = values_and_grads(store);
  for (const auto& [name, s] : opt.state())
    for (const auto& [buffer, m] : s.buffers) out.push_back(m);
  return out;
}

// New gradients, uniform in [-3, 3), the same in every store of `stores` (of the same shapes).
void refill_gradients(std::initializer_list<ad::ParameterStore<float>*> stores, unsigned seed) {
  for (auto* s : stores) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-3.f, 3.f);
    for (auto& p : *s)
      if (p.has_grad())
        for (Index i = 0; i < p.grad.size(); ++i) p.grad.data()[i] = u(rng);
  }
}

// Every state buffer of `reference` equals the one of the same name in `other`.
template <class Opt>
void check_same_state(const Opt& reference, const Opt& other) {
  for (const auto& [name, state] : reference.state())
    for (const auto& [buffer, m] : state.buffers)
      CHECK((other.state().at(name).buffers.at(buffer).array() == m.array()).all());
}

}  // namespace

TEST_CASE("for_each_gradient_chunk visits every chunk of every gradient once, at any thread count") {
  ad::ParameterStore<float> store;
  fill(store, 1);
  // Expected: per parameter with a gradient, ranges of gradient_chunk elements in order, numbered consecutively.
  std::set<std::tuple<Index, Index, Index, Index>> expected;  // chunk, parameter, begin, end
  Index chunk = 0;
  for (const auto& p : store)
    if (p.has_grad())
      for (Index b = 0; b < p.grad.size(); b += ad::gradient_chunk)
        expected.emplace(chunk++, p.index, b, std::min(p.grad.size(), b + ad::gradient_chunk));
  CHECK(store.gradient_chunks() == chunk);
  CHECK(chunk == 19 + 1 + 1 + 2 + 4 + 1 + 1);  // 300 000 = 18 x 16 384 + 5 088, ...
  for (int threads : {1, 2, 3}) {
    CAPTURE(threads);
    parallel::IntraOpThreadsScope scope(threads);
    std::mutex mutex;
    std::multiset<std::tuple<Index, Index, Index, Index>> seen;
    std::set<std::thread::id> ids;
    const ad::ParameterStore<float>& read_only = store;
    read_only.for_each_gradient_chunk([&](const ad::Parameter<float>& p, Index c, Index begin, Index end) {
      std::lock_guard<std::mutex> lock(mutex);
      seen.emplace(c, p.index, begin, end);
    });
    CHECK(std::set<std::tuple<Index, Index, Index, Index>>(seen.begin(), seen.end()) == expected);
    CHECK(seen.size() == expected.size());
    {
      parallel::SingleThreadedScope single;  // a DataParallel worker: everything on the calling thread
      store.for_each_gradient_chunk([&](ad::Parameter<float>&, Index, Index, Index) {
        std::lock_guard<std::mutex> lock(mutex);
        ids.insert(std::this_thread::get_id());
      });
    }
    CHECK(ids == std::set<std::thread::id>{std::this_thread::get_id()});
  }
}

TEST_CASE("global_grad_norm: within its derived bound of a long-double brute-force sum, the same at 1, 2, 3 threads") {
  ad::ParameterStore<float> store;
  fill(store, 2);
  long double exact = 0;
  Index scalars = 0;
  for (const auto& p : store)
    for (Index i = 0; i < p.grad.size(); ++i) {
      exact += static_cast<long double>(p.grad.data()[i]) * p.grad.data()[i];
      ++scalars;
    }
  // Squares of floats are exact in double (and in long double). Every term passes through at most
  // gradient_chunk / 16 additions in its lane, 4 pairwise lane additions and one addition per chunk sum: a sum of
  // non-negative terms with at most m additions on any path is within gamma_m = m u / (1 - m u) relative (u =
  // 2^-53); the square root halves that and adds one rounding. The brute-force sum itself is within
  // scalars * 2^-64 (long double, x86 extended precision: 64-bit mantissa).
  const double u = std::ldexp(1.0, -53);
  const double m = double(ad::gradient_chunk / 16 + 4 + store.gradient_chunks());
  const double gamma = m * u / (1 - m * u);
  const double bound = gamma / 2 + u + double(scalars) * std::ldexp(1.0, -std::numeric_limits<long double>::digits);
  const double reference = static_cast<double>(std::sqrt(exact));
  const double one = optim::global_grad_norm(store);
  CHECK(std::abs(one - reference) <= bound * reference);
  CHECK(bound < 1e-13);
  for (int threads : {2, 3}) {
    CAPTURE(threads);
    parallel::IntraOpThreadsScope scope(threads);
    CHECK(optim::global_grad_norm(store) == one);
  }
}

TEST_CASE("zero_grad and clip_grad_norm give the same gradients at 1, 2 and 3 threads") {
  auto run = [](int threads) {
    parallel::IntraOpThreadsScope scope(threads);
    ad::ParameterStore<float> store;
    fill(store, 3);
    const double norm = optim::clip_grad_norm(store, 1.0);
    auto clipped = values_and_grads(store);
    store.zero_grad();
    for (const auto& p : store) CHECK((p.grad.array() == 0.f).all());
    CHECK(store.at("no_grad").grad.size() == 0);
    clipped.push_back(RowMatrix<float>::Constant(1, 1, static_cast<float>(norm)));
    return clipped;
  };
  const auto one = run(1);
  CHECK(one.back()(0, 0) > 1.0f);  // the gradients were clipped
  CHECK(identical(run(2), one));
  CHECK(identical(run(3), one));
}

TEST_CASE("Adam, AdamW and SGD steps give the same values and buffers at 1, 2 and 3 threads") {
  auto check = [](const auto& make) {
    std::vector<RowMatrix<float>> one;
    {
      parallel::IntraOpThreadsScope scope(1);
      one = after_three_steps(make());
    }
    for (int threads : {2, 3}) {
      CAPTURE(threads);
      parallel::IntraOpThreadsScope scope(threads);
      CHECK(identical(after_three_steps(make()), one));
    }
  };
  check([] { return optim::Adam<float>({.lr = 0.01, .weight_decay = 0.1}); });
  check([] { return optim::AdamW<float>({.lr = 0.01, .weight_decay = 0.1}); });
  check([] { return optim::SGD<float>({.lr = 0.01, .momentum = 0.9, .weight_decay = 0.1, .nesterov = true}); });
  check([] { return optim::SGD<float>({.lr = 0.01, .momentum = 0.9, .dampening = 0.2}); });
  check([] { return optim::SGD<float>({.lr = 0.01}); });
}

TEST_CASE("a step with the clip's scale equals clip_grad_norm then step, bit for bit, and leaves the gradients; "
          "with Gradients::zero it zeroes them as zero_grad") {
  // Adam with L2 decay is where a scaled gradient could be contracted into the decay's multiply-add; SGD with
  // Nesterov momentum reads the gradient twice. max_norm 1 clips these gradients, 1e9 does not (scale 1).
  auto check = [](const auto& make, double max_norm) {
    CAPTURE(max_norm);
    for (int threads : {1, 2, 3}) {
      CAPTURE(threads);
      parallel::IntraOpThreadsScope scope(threads);
      ad::ParameterStore<float> clipped, fused, zeroed;
      fill(clipped, 9);
      fill(fused, 9);
      fill(zeroed, 9);
      auto opt_clipped = make();
      auto opt_fused = make();
      auto opt_zeroed = make();
      for (int step = 0; step < 2; ++step) {
        opt_zeroed.step(zeroed, optim::clip_scale<float>(optim::global_grad_norm(zeroed), max_norm),
                        optim::Optimizer<float>::Gradients::zero);
        const double norm = optim::clip_grad_norm(clipped, max_norm);
        opt_clipped.step(clipped);
        const auto grads_before = values_and_grads(fused);
        const float scale = optim::clip_scale<float>(optim::global_grad_norm(fused), max_norm);
        CHECK((scale == 1.0f) == (max_norm > 1e3));
        CHECK(optim::global_grad_norm(fused) == norm);
        opt_fused.step(fused, scale);
        const auto after = values_and_grads(fused), reference = values_and_grads(clipped);
        for (std::size_t i = 0; i < after.size(); i += 2) {  // values, then gradients
          CHECK((after[i].array() == reference[i].array()).all());
          CHECK((after[i + 1].array() == grads_before[i + 1].array()).all());
        }
        clipped.zero_grad();
        CHECK(identical(values_and_grads(zeroed), values_and_grads(clipped)));
        // The next step's gradients: the clipped store's are scaled in place, so both start again from the same.
        refill_gradients({&clipped, &fused, &zeroed}, static_cast<unsigned>(10 + step));
      }
      check_same_state(opt_clipped, opt_fused);
      check_same_state(opt_clipped, opt_zeroed);
    }
  };
  for (double max_norm : {1.0, 1e9}) {
    check([] { return optim::Adam<float>({.lr = 0.01, .weight_decay = 0.1}); }, max_norm);
    check([] { return optim::AdamW<float>({.lr = 0.01, .weight_decay = 0.1}); }, max_norm);
    check([] { return optim::SGD<float>({.lr = 0.01, .momentum = 0.9, .weight_decay = 0.1, .nesterov = true}); },
          max_norm);
    check([] { return optim::SGD<float>({.lr = 0.01, .weight_decay = 0.1}); }, max_norm);
  }
  CHECK_THROWS_AS(optim::clip_scale<float>(1.0, 0.0), Error);
}

TEST_CASE_TEMPLATE("Adam's vectorised square_roots equal std::sqrt bit for bit, special values included", Scalar, float,
                   double) {
  using limits = std::numeric_limits<Scalar>;
  std::vector<Scalar> x{Scalar(0), -Scalar(0), limits::denorm_min(), limits::min(), limits::max(), limits::infinity(),
                        Scalar(2), Scalar(1e-30), Scalar(0.25)};
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> e(-30.0, 30.0);
  while (x.size() < 203) x.push_back(static_cast<Scalar>(std::pow(10.0, e(rng))));  // not a multiple of any width
  std::vector<Scalar> out(x.size());
  for (std::size_t n : {std::size_t(0), std::size_t(3), x.size()}) {
    CAPTURE(n);
    optim::detail::square_roots(x.data(), out.data(), static_cast<Index>(n));
    for (std::size_t i = 0; i < n; ++i) {
      CAPTURE(x[i]);
      const Scalar want = std::sqrt(x[i]);
      CHECK(std::memcmp(&out[i], &want, sizeof(Scalar)) == 0);
    }
  }
  const std::vector<Scalar> negative(33, Scalar(-1));  // through the vector instructions and the scalar tail
  optim::detail::square_roots(negative.data(), out.data(), 33);
  for (std::size_t i = 0; i < 33; ++i) CHECK(std::isnan(out[i]));
}
