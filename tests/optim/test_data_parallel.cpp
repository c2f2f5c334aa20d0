#include <doctest/doctest.h>

#include <cstring>
#include <random>

#include "dyngraph/autodiff.hpp"
#include "dyngraph/core.hpp"
#include "dyngraph/mp.hpp"
#include "dyngraph/parallel.hpp"

using namespace dyngraph;

namespace {

struct Dot {
  static constexpr std::string_view name = "dot";
};
struct Close {
  static constexpr std::string_view name = "close";
};
using Dots = Schema<NodeTypes<Dot>, Relations<Relation<Dot, Close, Dot>>>;

// Sample s: a random graph of 5 + s % 4 nodes with 3 features and a target per node.
struct Sample {
  HeteroGraph<Dots, float> graph;
  RowMatrix<float> target;
};

std::vector<Sample> make_samples(int n) {
  std::vector<Sample> out;
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (int s = 0; s < n; ++s) {
    const Index nodes = 5 + s % 4;
    Coordinates c(nodes, 2);
    RowMatrix<float> x(nodes, 3), y(nodes, 2);
    for (Index i = 0; i < c.size(); ++i) c.data()[i] = 3.0 * u(rng);
    for (Index i = 0; i < x.size(); ++i) x.data()[i] = u(rng);
    for (Index i = 0; i < y.size(); ++i) y.data()[i] = u(rng);
    std::vector<Index> src, dst;
    for (Index i = 0; i < nodes; ++i)
      for (Index j = 0; j < nodes; ++j)
        if (i != j && (c.row(i) - c.row(j)).norm() < 3.0) {
          src.push_back(j);
          dst.push_back(i);
        }
    Sample smp;
    smp.graph.set_nodes<Dot>(NodeStore<float>::with_coordinates(c, x));
    smp.graph.set_edges<Relation<Dot, Close, Dot>>(RelationStore<float>::from_edges(nodes, nodes, src, dst));
    smp.target = y;
    out.push_back(std::move(smp));
  }
  return out;
}

mp::HeteroConvOptions options() {
  mp::HeteroConvOptions o;
  o.in_dims = {3};
  o.out_dim = 2;
  o.hidden = 8;
  return o;
}

ad::Var<float> sample_loss(const mp::HeteroConv<Dots, float>& conv, const Sample& s, ad::Tape<float>& tape) {
  const auto z = conv.forward(tape, s.graph, mp::input_features(tape, s.graph)).get<Dot>();
  return ad::mean(ad::square(ad::sub(z, tape.constant(s.target))));
}

std::vector<RowMatrix<float>> grads_of(const ad::ParameterStore<float>& store) {
  std::vector<RowMatrix<float>> g;
  for (const auto& p : store) g.push_back(p.grad);
  return g;
}

bool bitwise_equal(const std::vector<RowMatrix<float>>& a, const std::vector<RowMatrix<float>>& b) {
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a[i].size() != b[i].size() ||
        std::memcmp(a[i].data(), b[i].data(), sizeof(float) * static_cast<std::size_t>(a[i].size())) != 0)
      return false;
  return true;
}

}  // namespace

TEST_CASE("DataParallel: mean-loss gradients equal a serial loop; reproducible per thread count") {
  const auto samples = make_samples(7);
  ad::ParameterStore<float> store;
  nn::Rng rng(3);
  const mp::HeteroConv<Dots, float> conv(store, "conv", options(), rng);

  // Serial reference: one tape, backward of each sample loss with weight 1/n, in sample order.
  store.zero_grad();
  double ref_loss = 0;
  {
    ad::Tape<float> tape;
    for (const Sample& s : samples) {
      tape.reset();
      const auto loss = sample_loss(conv, s, tape);
      ref_loss += loss.value()(0, 0);
      tape.backward(loss, RowMatrix<float>::Constant(1, 1, 1.0f / 7));
    }
  }
  ref_loss /= 7;
  const auto ref = grads_of(store);

  auto run = [&](int threads) {
    store.zero_grad();
    parallel::DataParallel<float> dp(threads);
    const double loss = dp.run(store, 7, [&](ad::Tape<float>& t, Index s) {
      return sample_loss(conv, samples[static_cast<std::size_t>(s)], t);
    });
    CHECK(loss == doctest::Approx(ref_loss).epsilon(1e-6));
    return grads_of(store);
  };
  CHECK(bitwise_equal(run(1), ref));  // one thread sums in the serial order
  const auto two = run(2);
  CHECK(bitwise_equal(run(2), two));  // fixed thread count: bit-for-bit reproducible
  for (int threads : {2, 3, 8}) {
    CAPTURE(threads);
    const auto g = threads == 2 ? two : run(threads);
    for (std::size_t i = 0; i < g.size(); ++i) {
      const double scale = std::max(1e-3, static_cast<double>(ref[i].cwiseAbs().maxCoeff()));
      CHECK((g[i] - ref[i]).cwiseAbs().maxCoeff() / scale < 1e-5);
    }
  }
}

TEST_CASE("DataParallel accumulates into existing gradients and rethrows a sample's exception") {
  const auto samples = make_samples(4);
  ad::ParameterStore<float> store;
  nn::Rng rng(4);
  const mp::HeteroConv<Dots, float> conv(store, "conv", options(), rng);
  parallel::DataParallel<float> dp(2);
  auto f = [&](ad::Tape<float>& t, Index s) { return sample_loss(conv, samples[static_cast<std::size_t>(s)], t); };
  store.zero_grad();
  dp.run(store, 4, f);
  const auto once = grads_of(store);
  dp.run(store, 4, f);
  for (std::size_t i = 0; i < once.size(); ++i) CHECK(store[static_cast<Index>(i)].grad.isApprox(2 * once[i]));
  const auto before = grads_of(store);
  CHECK_THROWS_WITH_AS(dp.run(store, 4,
                              [&](ad::Tape<float>& t, Index s) {
                                if (s == 3) throw Error("sample 3 is broken");
                                return f(t, s);
                              }),
                       "sample 3 is broken", Error);
  CHECK(bitwise_equal(grads_of(store), before));
  CHECK(dp.run(store, 0, f) == 0.0);
  ad::ParameterStore<float> other;
  CHECK_THROWS_WITH_AS(dp.run(other, 4, f), doctest::Contains("that is not in the store passed to run()"), Error);
  CHECK_THROWS_AS(parallel::DataParallel<float>(0), Error);
}

TEST_CASE("DataParallel::run_slice: slices of one thread each, summed in slice order, equal run() on that many threads") {
  const auto samples = make_samples(7);
  ad::ParameterStore<float> store;
  nn::Rng rng(5);
  const mp::HeteroConv<Dots, float> conv(store, "conv", options(), rng);
  auto f = [&](ad::Tape<float>& t, Index s) { return sample_loss(conv, samples[static_cast<std::size_t>(s)], t); };
  store.zero_grad();
  parallel::DataParallel<float> three(3);
  const double mean = three.run(store, 7, f);
  const auto whole = grads_of(store);

  // What three processes of one thread each do (train::Communicator): slice r = [r 7 / 3, (r + 1) 7 / 3), then the
  // gradients are added in slice order.
  parallel::DataParallel<float> one(1);
  std::vector<RowMatrix<float>> summed;
  double loss_sum = 0;
  for (Index r = 0; r < 3; ++r) {
    store.zero_grad();
    loss_sum += one.run_slice(store, r * 7 / 3, (r + 1) * 7 / 3 - r * 7 / 3, 7, f);
    const auto g = grads_of(store);
    if (r == 0) summed = g;
    else
      for (std::size_t i = 0; i < g.size(); ++i) summed[i] += g[i];
  }
  CHECK(bitwise_equal(summed, whole));
  CHECK(loss_sum / 7 == mean);
  CHECK(one.run_slice(store, 7, 0, 7, f) == 0.0);
  CHECK_THROWS_WITH_AS(one.run_slice(store, 5, 3, 7, f), doctest::Contains("must lie in the batch"), Error);
}
