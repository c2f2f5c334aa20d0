// Linear and MultiHeadAttention on the tape, forward and forward+backward, in GFLOP/s beside a plain Eigen
// GEMM of the same size measured in the same run (the machine's ceiling for these shapes).
// Run: build-*/bench/bench_layers --benchmark_counters_tabular=true
#include <benchmark/benchmark.h>

#include "dyngraph/nn.hpp"

using namespace dyngraph;
using namespace dyngraph::nn;

namespace {

constexpr Index kRows = 1024;  // tokens (rows)
constexpr Index kDim = 256;    // d_model
constexpr Index kSeqLen = 32;  // attention: 32 sequences of 32 tokens
constexpr Index kHeads = 8;

void set_gflops(benchmark::State& state, double flops_per_iteration) {
  state.counters["GFLOP/s"] =
      benchmark::Counter(flops_per_iteration * 1e-9, benchmark::Counter::kIsIterationInvariantRate);
}

RowMatrix<float> random_matrix(Index r, Index c) { return RowMatrix<float>::Random(r, c); }

// C = A B with A rows x k and B k x n: the ceiling.
void BM_EigenGemm(benchmark::State& state) {
  const Index rows = state.range(0), k = state.range(1), n = state.range(2);
  const RowMatrix<float> a = random_matrix(rows, k), b = random_matrix(k, n);
  RowMatrix<float> c(rows, n);
  for (auto _ : state) {
    c.noalias() = a * b;
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  set_gflops(state, 2.0 * double(rows) * double(k) * double(n));
}
BENCHMARK(BM_EigenGemm)->Args({kRows, kDim, kDim})->Unit(benchmark::kMicrosecond);

void BM_LinearForward(benchmark::State& state) {
  ParameterStore<float> store;
  Rng rng(1);
  Linear<float> lin(store, "lin", kDim, kDim, rng);
  const RowMatrix<float> x = random_matrix(kRows, kDim);
  Tape<float> tape;
  for (auto _ : state) {
    tape.reset();
    auto y = lin.forward(tape, tape.input(x));
    benchmark::DoNotOptimize(y.value().data());
  }
  set_gflops(state, 2.0 * kRows * kDim * kDim);
}
BENCHMARK(BM_LinearForward)->Unit(benchmark::kMicrosecond);

void BM_LinearForwardBackward(benchmark::State& state) {
  ParameterStore<float> store;
  Rng rng(1);
  Linear<float> lin(store, "lin", kDim, kDim, rng);
  const RowMatrix<float> x = random_matrix(kRows, kDim), cot = random_matrix(kRows, kDim);
  Tape<float> tape;
  for (auto _ : state) {
    tape.reset();
    auto xv = tape.input(x);
    auto y = lin.forward(tape, xv);
    tape.backward(y, cot);
    benchmark::DoNotOptimize(xv.grad().data());
  }
  // forward x W^T, backward dX = G W and dW = G^T X: three GEMMs of the same size
  set_gflops(state, 3 * 2.0 * kRows * kDim * kDim);
}
BENCHMARK(BM_LinearForwardBackward)->Unit(benchmark::kMicrosecond);

// Multiply-adds of one self-attention call: packed in-projection (3 E^2 per token), scores and weighted sum
// (2 L E per token), out-projection (E^2 per token).
double mha_forward_flops() {
  const double n = kRows, e = kDim, l = kSeqLen;
  return 2.0 * (n * 3 * e * e + 2 * n * l * e + n * e * e);
}

void BM_MultiHeadAttentionForward(benchmark::State& state) {
  ParameterStore<float> store;
  Rng rng(2);
  MultiHeadAttention<float> mha(store, "attn", kDim, kHeads, rng);
  const RowMatrix<float> x = random_matrix(kRows, kDim);
  Tape<float> tape;
  for (auto _ : state) {
    tape.reset();
    auto xv = tape.input(x);
    auto y = mha.forward(tape, xv, xv, xv, kRows / kSeqLen);
    benchmark::DoNotOptimize(y.value().data());
  }
  set_gflops(state, mha_forward_flops());
}
BENCHMARK(BM_MultiHeadAttentionForward)->Unit(benchmark::kMicrosecond);

void BM_MultiHeadAttentionForwardBackward(benchmark::State& state) {
  ParameterStore<float> store;
  Rng rng(2);
  MultiHeadAttention<float> mha(store, "attn", kDim, kHeads, rng);
  const RowMatrix<float> x = random_matrix(kRows, kDim), cot = random_matrix(kRows, kDim);
  Tape<float> tape;
  for (auto _ : state) {
    tape.reset();
    auto xv = tape.input(x);
    auto y = mha.forward(tape, xv, xv, xv, kRows / kSeqLen);
    tape.backward(y, cot);
    benchmark::DoNotOptimize(xv.grad().data());
  }
  set_gflops(state, 3 * mha_forward_flops());  // every product has two backward products of the same size
}
BENCHMARK(BM_MultiHeadAttentionForwardBackward)->Unit(benchmark::kMicrosecond);

}  // namespace
