// The optimizer update of one training step on the parameter store of ProgD's `interaction` preset (the real
// model's parameters, about 21 M floats): store.zero_grad(), optim::global_grad_norm, optim::clip_grad_norm (a
// norm above max_norm, so every gradient is rescaled) and AdamW::step, at 1 and 2 intra-op threads. Timed by the
// wall clock (the CPU column is the calling thread's alone). Counter GB/s: bytes each call must read and write
// (4 per float per array touched) per wall second.
// Run: ./dev build && ./build/bench/bench_optim --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "dyngraph/optim.hpp"
#include "dyngraph/parallel.hpp"
#include "progd/progd.hpp"

namespace {

using dyngraph::Index;

// The interaction preset's parameters with a fixed pseudo-random gradient in every one.
struct ProgdStore {
  dyngraph::ad::ParameterStore<float> store;
  progd::Model<float> model{store, progd::interaction_preset()};
  ProgdStore() {
    for (auto& p : store) p.grad = dyngraph::RowMatrix<float>::Random(p.value.rows(), p.value.cols());
  }
};

ProgdStore& progd_store() {
  static ProgdStore s;
  return s;
}

// Sets the intra-op thread count from the benchmark's argument, and the GB/s counter on exit.
struct Threads {
  benchmark::State& state;
  double bytes_per_call;
  dyngraph::parallel::IntraOpThreadsScope scope;
  Threads(benchmark::State& s, double arrays)
      : state(s), bytes_per_call(arrays * 4.0 * double(progd_store().store.scalar_count())),
        scope(static_cast<int>(s.range(0))) {
    state.counters["floats"] = double(progd_store().store.scalar_count());
  }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;
  ~Threads() {
    state.counters["GB/s"] = benchmark::Counter(bytes_per_call * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
  }
};

void BM_ZeroGrad(benchmark::State& state) {
  auto& s = progd_store();
  Threads threads(state, 1);  // writes grad
  for (auto _ : state) {
    s.store.zero_grad();
    benchmark::ClobberMemory();
  }
  for (auto& p : s.store) p.grad.setRandom();
}

void BM_GlobalGradNorm(benchmark::State& state) {
  auto& s = progd_store();
  Threads threads(state, 1);  // reads grad
  for (auto _ : state) benchmark::DoNotOptimize(dyngraph::optim::global_grad_norm(s.store));
}

void BM_ClipGradNorm(benchmark::State& state) {
  auto& s = progd_store();
  Threads threads(state, 3);  // reads grad (norm), reads and writes grad (rescale)
  // Each call's max_norm lies just below the norm the previous call left (about its max_norm), so every call
  // rescales every gradient, by a factor a little below 1 (no drift to denormals within a run).
  double max_norm = dyngraph::optim::global_grad_norm(s.store);
  for (auto _ : state) {
    max_norm *= 0.999999;
    benchmark::DoNotOptimize(dyngraph::optim::clip_grad_norm(s.store, max_norm));
  }
}

void BM_AdamWStep(benchmark::State& state) {
  auto& s = progd_store();
  Threads threads(state, 7);  // reads grad, value, m, v; writes value, m, v
  dyngraph::optim::AdamW<float> adamw;
  adamw.step(s.store);  // allocates the buffers
  for (auto _ : state) {
    adamw.step(s.store);
    benchmark::ClobberMemory();
  }
}

BENCHMARK(BM_ZeroGrad)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_GlobalGradNorm)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ClipGradNorm)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AdamWStep)->ArgName("threads")->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
