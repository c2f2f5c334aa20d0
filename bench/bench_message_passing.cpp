// Message passing and training throughput.
//
// Aggregation of "linear of x_j" messages over a random relation (N nodes, 16 in-edges per node, F -> H):
//   Plain:  gather_rows(x, src) -> linear (E x F times F x H) -> scatter_{add,max}_rows    (E x F, E x H built)
//   Fused:  linear(x) (N x F times F x H) -> aggregate_neighbors over the CSC arrays     (nothing per edge)
//   Gemm:   a bare Eigen GEMM of the size of each path's linear, for scale.
// Counters: GFLOP/s counts 2 m k n per GEMM and one flop per aggregated element; "fwd+bwd" adds the
// backward's two GEMMs and its scatter. DataParallelStep: one training step (forward + backward of 16 sample
// graphs, HeteroConv with MLP messages) at 1 and 2 threads, wall-clock time. HeteroConvMlp and
// GraphTransformer: the layers' split forms against their concatenating references at d = 256.
#include <benchmark/benchmark.h>

#include <map>
#include <random>
#include <string>

#include "dyngraph/dyngraph.hpp"
#include "../tests/mp/reference_layers.hpp"

using namespace dyngraph;

namespace {

constexpr Index kDegree = 16;

struct Problem {
  Index n, f, h;
  RelationStore<float> edges;
  RowMatrix<float> x, w, b;
};

Problem make_problem(Index n, Index f, Index h) {
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<Index> src, dst;
  for (Index d = 0; d < n; ++d)
    for (Index k = 0; k < kDegree; ++k) {
      src.push_back(static_cast<Index>(rng() % static_cast<std::uint64_t>(n)));
      dst.push_back(d);
    }
  Problem p{n,
            f,
            h,
            RelationStore<float>::from_edges(n, n, src, dst),
            RowMatrix<float>(n, f),
            RowMatrix<float>(h, f),
            RowMatrix<float>(1, h)};
  for (Index i = 0; i < p.x.size(); ++i) p.x.data()[i] = u(rng);
  for (Index i = 0; i < p.w.size(); ++i) p.w.data()[i] = u(rng);
  for (Index i = 0; i < p.b.size(); ++i) p.b.data()[i] = u(rng);
  return p;
}

const Problem& problem(Index n) {
  static std::map<Index, Problem> cache;
  auto it = cache.find(n);
  if (it == cache.end()) it = cache.emplace(n, make_problem(n, 64, 64)).first;
  return it->second;
}

// Flops of one path: GEMM rows x F x H, plus one per aggregated element; backward doubles the GEMM work
// twice (grad x and grad W) and repeats the scatter.
double flops(Index gemm_rows, const Problem& p, bool backward) {
  const double gemm = 2.0 * static_cast<double>(gemm_rows) * static_cast<double>(p.f) * static_cast<double>(p.h);
  const double agg = static_cast<double>(p.edges.num_edges()) * static_cast<double>(p.h);
  return backward ? 3 * gemm + 2 * agg : gemm + agg;
}

void set_counters(benchmark::State& state, double flop_count) {
  state.counters["GFLOP/s"] = benchmark::Counter(flop_count * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

// mode: 0 sum forward, 1 sum forward + backward, 2 max forward, 3 max forward + backward
void run_path(benchmark::State& state, bool fused) {
  const Problem& p = problem(state.range(0));
  const int mode = static_cast<int>(state.range(1));
  const bool backward = mode % 2 == 1;
  const mp::Aggregation agg = mode < 2 ? mp::Aggregation::Sum : mp::Aggregation::Max;
  ad::Tape<float> tape;
  ad::ParameterStore<float> store;
  auto& w = store.add("w", p.w);
  auto& b = store.add("b", p.b);
  const RowMatrix<float> cot = RowMatrix<float>::Ones(p.n, p.h);
  for (auto _ : state) {
    tape.reset();
    const auto x = tape.constant_ref(p.x);
    ad::Var<float> out;
    if (fused) {
      out = mp::aggregate_neighbors(ad::linear(x, tape.param(w), tape.param(b)), p.edges, agg);
    } else {
      const auto m = ad::linear(ad::gather_rows(x, p.edges.src()), tape.param(w), tape.param(b));
      out = agg == mp::Aggregation::Sum ? ad::scatter_add_rows(m, p.edges.dst(), p.n)
                                        : ad::scatter_max_rows(m, p.edges.dst(), p.n);
    }
    if (backward) tape.backward(out, cot);
    benchmark::DoNotOptimize(out.value().data());
  }
  set_counters(state, flops(fused ? p.n : p.edges.num_edges(), p, backward));
  state.SetLabel(std::string(mp::aggregation_name(agg)) + (backward ? " fwd+bwd" : " fwd"));
}

void BM_Plain(benchmark::State& state) { run_path(state, false); }
void BM_Fused(benchmark::State& state) { run_path(state, true); }

// A bare Eigen GEMM (rows x F) * (F x H), rows = N (fused path's size) or E (plain path's size).
void BM_Gemm(benchmark::State& state) {
  const Problem& p = problem(state.range(0));
  const Index rows = state.range(1) == 0 ? p.n : p.edges.num_edges();
  RowMatrix<float> a = RowMatrix<float>::Random(rows, p.f);
  RowMatrix<float> c(rows, p.h);
  for (auto _ : state) {
    c.noalias() = a * p.w.transpose();
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOP/s"] =
      benchmark::Counter(2.0 * rows * p.f * p.h * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  state.SetLabel(state.range(1) == 0 ? "N x F x H" : "E x F x H");
}

#define PATH_ARGS ArgsProduct({{4096, 32768}, {0, 1, 2, 3}})->Unit(benchmark::kMillisecond)
BENCHMARK(BM_Plain)->PATH_ARGS;
BENCHMARK(BM_Fused)->PATH_ARGS;
BENCHMARK(BM_Gemm)->ArgsProduct({{4096, 32768}, {0, 1}})->Unit(benchmark::kMillisecond);

// ---- data-parallel training step

struct Dot {
  static constexpr std::string_view name = "dot";
};
struct Close {
  static constexpr std::string_view name = "close";
};
using DotClose = Relation<Dot, Close, Dot>;
using Dots = Schema<NodeTypes<Dot>, Relations<DotClose>>;

// Arguments: threads, and whether keep_freed_memory_in_process() is in force (it is process-wide and cannot be
// undone, so the default-allocator rows must run first: registration order below).
void BM_DataParallelStep(benchmark::State& state) {
  const int threads = static_cast<int>(state.range(0));
  if (state.range(1) == 1 && !parallel::keep_freed_memory_in_process()) {
    state.SkipWithError("keep_freed_memory_in_process is not available on this C library");
    return;
  }
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(0.0, 10.0);
  std::vector<HeteroGraph<Dots, float>> graphs(16);
  for (auto& g : graphs) {
    Coordinates c(128, 2);
    for (Index i = 0; i < c.size(); ++i) c.data()[i] = u(rng);
    g.set_nodes<Dot>(NodeStore<float>::with_coordinates(c, RowMatrix<float>::Random(128, 32)));
    g.set_edges<DotClose>(
        to_relation_store<float>(radius_edges(c, RadiusOptions{.radius = 1.5}), DistanceAttribute::none));
  }
  ad::ParameterStore<float> store;
  nn::Rng init(3);
  mp::HeteroConvOptions o;
  o.in_dims = {32};
  o.out_dim = 32;
  const mp::HeteroConv<Dots, float> conv(store, "conv", o, init);
  parallel::DataParallel<float> dp(threads);
  for (auto _ : state) {
    store.zero_grad();
    const double loss = dp.run(store, 16, [&](ad::Tape<float>& t, Index s) {
      const auto& g = graphs[static_cast<std::size_t>(s)];
      return ad::mean(ad::square(conv.forward(t, g, mp::input_features(t, g)).get<Dot>()));
    });
    benchmark::DoNotOptimize(loss);
  }
  state.SetLabel(std::to_string(threads) + " threads, 16 graphs of 128 nodes, " +
                 (state.range(1) ? "freed memory kept" : "default allocator"));
}
BENCHMARK(BM_DataParallelStep)
    ->Args({1, 0})
    ->Args({2, 0})
    ->Args({1, 1})
    ->Args({2, 1})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ---- split layers vs the concatenating references, d = 256
//
// HeteroConv with Mlp messages (max aggregation) and GraphTransformerLayer (8 heads) on one random relation of
// N nodes with kDegree in-edges each (coordinates in a 100 m square). Arguments: N, form (0: the library's
// split form, node terms once per node; 1: tests/mp/reference_layers.hpp, the first message layer on the
// E x (2d + 3) concatenation and per-edge key/value projections), and 0 forward / 1 forward + backward.

constexpr Index kLayerWidth = 256;

const HeteroGraph<Dots, float>& layer_graph(Index n) {
  static std::map<Index, HeteroGraph<Dots, float>> cache;
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(0.0, 100.0);
  Coordinates c(n, 2);
  for (Index i = 0; i < c.size(); ++i) c.data()[i] = u(rng);
  std::vector<Index> src, dst;
  for (Index d = 0; d < n; ++d)
    for (Index k = 0; k < kDegree; ++k) {
      src.push_back(static_cast<Index>(rng() % static_cast<std::uint64_t>(n)));
      dst.push_back(d);
    }
  HeteroGraph<Dots, float> g;
  g.set_nodes<Dot>(NodeStore<float>::with_coordinates(c, RowMatrix<float>::Random(n, kLayerWidth)));
  g.set_edges<DotClose>(RelationStore<float>::from_edges(n, n, src, dst));
  return cache.emplace(n, std::move(g)).first->second;
}

// Runs `layer(tape, x)` (x: the node features as a differentiable input) per iteration, with backward of a
// ones cotangent when asked.
template <class Layer>
void run_layer(benchmark::State& state, const HeteroGraph<Dots, float>& g, Layer layer) {
  const bool backward = state.range(2) == 1;
  const RowMatrix<float> cot = RowMatrix<float>::Ones(g.num_nodes<Dot>(), kLayerWidth);
  ad::Tape<float> tape;
  for (auto _ : state) {
    tape.reset();
    mp::NodeFeatures<Dots, float> x;
    x.get<Dot>() = tape.input(g.nodes<Dot>().features());
    const ad::Var<float> y = layer(tape, x).template get<Dot>();
    if (backward) tape.backward(y, cot);
    benchmark::DoNotOptimize(y.value().data());
  }
  state.SetLabel(std::string(state.range(1) == 0 ? "split" : "concatenating reference") +
                 (backward ? " fwd+bwd" : " fwd") + ", " + std::to_string(g.num_edges<DotClose>()) + " edges");
}

void BM_HeteroConvMlp(benchmark::State& state) {
  const auto& g = layer_graph(state.range(0));
  ad::ParameterStore<float> store;
  nn::Rng init(5);
  mp::HeteroConvOptions o;
  o.in_dims = {kLayerWidth};
  o.out_dim = kLayerWidth;
  const mp::HeteroConv<Dots, float> conv(store, "conv", o, init);
  run_layer(state, g, [&](ad::Tape<float>& tape, const mp::NodeFeatures<Dots, float>& x) {
    return state.range(1) == 0 ? conv.forward(tape, g, x)
                               : mp_reference::hetero_conv(tape, store, "conv", conv.options(), g, x);
  });
}

void BM_GraphTransformer(benchmark::State& state) {
  const auto& g = layer_graph(state.range(0));
  ad::ParameterStore<float> store;
  nn::Rng init(6);
  const mp::GraphTransformerLayer<Dots, Dot, float> gt(store, "gt", {.d_model = kLayerWidth, .heads = 8}, init);
  run_layer(state, g, [&](ad::Tape<float>& tape, const mp::NodeFeatures<Dots, float>& x) {
    return state.range(1) == 0 ? gt.forward(tape, g, x)
                               : mp_reference::graph_transformer<Dots, Dot>(tape, store, "gt", gt.options(), g, x);
  });
}

#define LAYER_ARGS ArgsProduct({{1024}, {0, 1}, {0, 1}})->Unit(benchmark::kMillisecond)
BENCHMARK(BM_HeteroConvMlp)->LAYER_ARGS;
BENCHMARK(BM_GraphTransformer)->LAYER_ARGS;

}  // namespace
