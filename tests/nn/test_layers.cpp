// Layers: names, shapes, init ranges, semantics, and check_gradients for every layer (double).
#include <doctest/doctest.h>

#include <cmath>
#include <functional>
#include <random>
#include <thread>

#include "dyngraph/nn.hpp"

using namespace dyngraph;
using namespace dyngraph::nn;
using ad::check_gradients;
using ad::Mask;

namespace {
using M = RowMatrix<double>;
using Vs = std::vector<Var<double>>;

M rnd(Index r, Index c, unsigned seed) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  M m(r, c);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = u(g);
  return m;
}
std::vector<std::string> names(const ParameterStore<double>& s) {
  std::vector<std::string> out;
  for (const auto& p : s) out.push_back(p.name);
  return out;
}
// Biases and LayerNorm parameters start at constants; randomise every parameter so gradient checks see
// generic values.
void randomise(ParameterStore<double>& s, unsigned seed) {
  for (auto& p : s) p.value = rnd(p.value.rows(), p.value.cols(), seed++);
}
// check_gradients is a template on the function: one std::function type for every lambda compiles it once here
// instead of once per lambda (docs/performance.md, "Build cost").
using GradFunction = std::function<Var<double>(Tape<double>&, const Vs&)>;
void grad_ok(const GradFunction& f, const std::vector<M>& in, ParameterStore<double>& store) {
  const auto r = check_gradients(f, in, &store);
  CHECK_MESSAGE(r.ok, r.report);
}
}  // namespace

TEST_CASE("Linear: torch layout, init bound, forward, gradients, empty batch") {
  ParameterStore<double> store;
  Rng rng(1);
  Linear<double> lin(store, "enc.proj", 16, 3, rng);
  CHECK(names(store) == std::vector<std::string>{"enc.proj.weight", "enc.proj.bias"});
  CHECK(store.at("enc.proj.weight").value.rows() == 3);
  CHECK(store.at("enc.proj.weight").value.cols() == 16);
  CHECK(store.at("enc.proj.weight").value.cwiseAbs().maxCoeff() <= 0.25);  // 1/sqrt(16)
  CHECK(store.at("enc.proj.bias").value.cwiseAbs().maxCoeff() <= 0.25);
  CHECK(store.at("enc.proj.weight").value.cwiseAbs().maxCoeff() > 0.15);
  Tape<double> t;
  const M x = rnd(2, 16, 2);
  auto y = lin.forward(t, t.constant(x));
  const M expect = (x * store.at("enc.proj.weight").value.transpose()).rowwise() +
                   store.at("enc.proj.bias").value.row(0);
  CHECK((y.value() - expect).cwiseAbs().maxCoeff() < 1e-14);
  CHECK_THROWS_AS(lin.forward(t, t.constant(M(2, 15))), Error);

  ParameterStore<double> s2;
  Linear<double> small(s2, "l", 3, 2, rng);
  Linear<double> nobias(s2, "nb", 2, 2, rng, false);
  CHECK_FALSE(s2.contains("nb.bias"));
  randomise(s2, 10);
  for (Index n : {0, 1, 4})
    grad_ok([&](Tape<double>& tp, const Vs& v) { return nobias.forward(tp, small.forward(tp, v[0])); },
            {rnd(n, 3, 3)}, s2);
  // forward_relu is relu(forward), with and without a bias, as one node when there is a bias.
  const M x3 = rnd(5, 3, 6), x2 = rnd(5, 2, 7);
  const Index before = t.size();
  // Values are copied out before more operations are recorded: recording may move the tape's nodes.
  const M fused = small.forward_relu(t, t.constant(x3)).value();
  CHECK(t.size() == before + 4);  // input, weight, bias, the fused node
  const M composed = ad::relu(small.forward(t, t.constant(x3))).value();
  CHECK(fused == composed);
  CHECK((fused.array() == 0).any());
  const M fused_nobias = nobias.forward_relu(t, t.constant(x2)).value();
  const M composed_nobias = ad::relu(nobias.forward(t, t.constant(x2))).value();
  CHECK(fused_nobias == composed_nobias);
  CHECK_THROWS_AS(small.forward_relu(t, t.constant(M(2, 4))), Error);
  grad_ok([&](Tape<double>& tp, const Vs& v) { return nobias.forward_relu(tp, small.forward_relu(tp, v[0])); },
          {rnd(4, 3, 8)}, s2);
}

TEST_CASE("LayerNorm and MLP (depth, activation, optional LayerNorm)") {
  ParameterStore<double> store;
  Rng rng(2);
  LayerNorm<double> ln(store, "ln", 4);
  CHECK(store.at("ln.weight").value == M::Ones(1, 4));
  CHECK(store.at("ln.bias").value == M::Zero(1, 4));
  const MLPOptions opt{.in = 4, .hidden = 5, .out = 2, .depth = 3, .activation = Activation::GELU, .layer_norm = true};
  MLP<double> mlp(store, "head", opt, rng);
  CHECK(names(store) == std::vector<std::string>{"ln.weight", "ln.bias", "head.layers.0.weight", "head.layers.0.bias",
                                                 "head.norms.0.weight", "head.norms.0.bias", "head.layers.1.weight",
                                                 "head.layers.1.bias", "head.norms.1.weight", "head.norms.1.bias",
                                                 "head.layers.2.weight", "head.layers.2.bias"});
  randomise(store, 20);
  for (Index n : {0, 3})
    grad_ok([&](Tape<double>& tp, const Vs& v) { return mlp.forward(tp, ln.forward(tp, v[0])); }, {rnd(n, 4, 4)},
            store);
  // depth 1 is a single Linear
  ParameterStore<double> s1;
  MLP<double> one(s1, "m", {.in = 3, .hidden = 9, .out = 2, .depth = 1}, rng);
  CHECK(s1.size() == 2);
  CHECK(s1.at("m.layers.0.weight").value.cols() == 3);
  CHECK_THROWS_AS(MLP<double>(s1, "bad", {.in = 3, .hidden = 9, .out = 2, .depth = 0}, rng), Error);
  for (Activation a : {Activation::ReLU, Activation::Tanh, Activation::Sigmoid, Activation::Identity}) {
    ParameterStore<double> sa;
    MLP<double> m(sa, "m", {.in = 3, .hidden = 4, .out = 2, .depth = 2, .activation = a}, rng);
    randomise(sa, 30);
    grad_ok([&](Tape<double>& tp, const Vs& v) { return m.forward(tp, v[0]); }, {rnd(3, 3, 5)}, sa);
  }
}

TEST_CASE("Embedding, learned and sinusoidal positional encodings") {
  ParameterStore<double> store;
  Rng rng(3);
  Embedding<double> emb(store, "tok", 5, 3, rng);
  LearnedPositionalEncoding<double> pos(store, "pos", 4, 3, rng);
  const std::vector<Index> ids = {4, 0, 4}, at = {0, 1, 3};
  Tape<double> t;
  auto e = emb.forward(t, ids);
  CHECK(e.value().row(0) == store.at("tok.weight").value.row(4));
  CHECK_THROWS_AS(emb.forward(t, std::vector<Index>{5}), Error);
  grad_ok([&](Tape<double>& tp, const Vs& v) { return pos.forward(tp, add(emb.forward(tp, ids), v[0]), at); },
          {rnd(3, 3, 6)}, store);
  const std::vector<Index> no_ids;
  grad_ok([&](Tape<double>& tp, const Vs& v) { return pos.forward(tp, add(emb.forward(tp, no_ids), v[0]), no_ids); },
          {M(0, 3)}, store);
  // sinusoidal: hand values; odd width
  const std::vector<double> p = {0.0, 1.0, 2.5};
  const M pe = sinusoidal_encoding<double>(p, 5);
  CHECK(pe.row(0) == (M(1, 5) << 0, 1, 0, 1, 0).finished());
  CHECK(pe(1, 0) == doctest::Approx(std::sin(1.0)));
  CHECK(pe(1, 1) == doctest::Approx(std::cos(1.0)));
  CHECK(pe(2, 2) == doctest::Approx(std::sin(2.5 / std::pow(10000.0, 2.0 / 5.0))));
  CHECK(pe(2, 3) == doctest::Approx(std::cos(2.5 / std::pow(10000.0, 2.0 / 5.0))));
  CHECK(pe(2, 4) == doctest::Approx(std::sin(2.5 / std::pow(10000.0, 4.0 / 5.0))));
  ParameterStore<double> none;
  grad_ok([&](Tape<double>& tp, const Vs& v) { return add_sinusoidal_encoding(tp, v[0], p); }, {rnd(3, 4, 7)}, none);
}

TEST_CASE("SinusoidalTable: hand values, the same table added to every stacked sequence, gradients") {
  const std::vector<double> p = {0.0, 1.0, 2.5};
  const SinusoidalTable<double> table(p, 4);
  CHECK(table.length() == 3);
  CHECK(table.dim() == 4);
  // Columns 0, 1: angle pos / 10000^0 = pos; columns 2, 3: pos / 10000^(2/4) = pos / 100.
  const M expect = (M(3, 4) << 0, 1, 0, 1,                                              //
                    std::sin(1.0), std::cos(1.0), std::sin(0.01), std::cos(0.01),        //
                    std::sin(2.5), std::cos(2.5), std::sin(0.025), std::cos(0.025))
                       .finished();
  CHECK((table.table() - expect).cwiseAbs().maxCoeff() < 1e-15);
  Tape<double> t;
  const M x = rnd(2 * 3, 4, 20);
  const M y = table.add_to(t, t.constant(x), 2).value();
  for (Index i = 0; i < 6; ++i) CHECK((y.row(i) - x.row(i) - expect.row(i % 3)).cwiseAbs().maxCoeff() < 1e-15);
  const Index before = t.size();
  table.add_to(t, t.constant(x), 2);
  CHECK(t.size() == before + 2);  // the constant x and one node: the table is not copied onto the tape
  CHECK_THROWS_AS(table.add_to(t, t.constant(x), 3), Error);
  CHECK_THROWS_AS(table.add_to(t, t.constant(M(6, 5)), 2), Error);
  CHECK_THROWS_AS(SinusoidalTable<double>(p, -1), Error);
  // add_sinusoidal_encoding is the table with one sequence
  CHECK(add_sinusoidal_encoding(t, t.constant(x.topRows(3)), p).value() == y.topRows(3));
  ParameterStore<double> none;
  grad_ok([&](Tape<double>& tp, const Vs& v) { return table.add_to(tp, v[0], 2); }, {rnd(6, 4, 21)}, none);
  grad_ok([&](Tape<double>& tp, const Vs& v) { return table.add_to(tp, v[0], 0); }, {M(0, 4)}, none);
}

TEST_CASE("Dropout: no generator or p = 0 is identity; masks drawn row-major from the caller's generator") {
  Tape<double> t;
  const Dropout<double> d(0.25);
  auto x = t.constant(M::Ones(200, 50));
  Rng untouched(7);
  CHECK(d.forward(t, x, nullptr).id == x.id);
  CHECK(Dropout<double>(0.0).forward(t, x, &untouched).id == x.id);
  CHECK(untouched == Rng(7));  // p = 0 draws nothing
  Rng a(7), b(7);
  const M first = d.forward(t, x, &a).value();
  CHECK(first == d.forward(t, x, &b).value());  // same seed, same mask
  CHECK(first != d.forward(t, x, &a).value());  // the generator advanced
  // The mask: one Bernoulli(1 - p) draw per entry, row-major, kept entries scaled by 1 / (1 - p).
  Rng oracle(7);
  std::bernoulli_distribution keep(0.75);
  M expect(200, 50);
  for (Index k = 0; k < expect.size(); ++k) expect.data()[k] = keep(oracle) ? 1.0 / 0.75 : 0.0;
  CHECK(first == expect);
  // 10000 Bernoulli(0.75) draws: mean 7500, sd ~43; 6 sd bounds.
  const Index kept = (first.array() != 0.0).count();
  CHECK(kept > 7500 - 260);
  CHECK(kept < 7500 + 260);
  Rng all(1);
  CHECK(Dropout<double>(1.0).forward(t, x, &all).value() == M::Zero(200, 50));
  CHECK_THROWS_AS(Dropout<double>(1.5), Error);
  CHECK_THROWS_AS(Dropout<double>(-0.1), Error);
  ParameterStore<double> none;
  const Dropout<double> half(0.5);
  grad_ok([&](Tape<double>& tp, const Vs& v) { Rng fixed(3); return half.forward(tp, v[0], &fixed); },
          {rnd(4, 5, 8)}, none);
}

TEST_CASE("Conv1d with kernel size 1 is a Linear over positions") {
  ParameterStore<double> store;
  Rng rng(4);
  Conv1dK1<double> conv(store, "conv", 6, 2, rng);
  CHECK(store.at("conv.weight").value.rows() == 2);
  CHECK(store.at("conv.weight").value.cols() == 6);
  randomise(store, 40);
  grad_ok([&](Tape<double>& tp, const Vs& v) { return conv.forward(tp, v[0]); }, {rnd(7, 6, 9)}, store);
  grad_ok([&](Tape<double>& tp, const Vs& v) { return conv.forward(tp, v[0]); }, {M(0, 6)}, store);
}

TEST_CASE("MultiHeadAttention: names, shapes, self and cross attention gradients with masks") {
  ParameterStore<double> store;
  Rng rng(5);
  MultiHeadAttention<double> mha(store, "attn", 4, 2, rng);
  CHECK(names(store) == std::vector<std::string>{"attn.in_proj_weight", "attn.in_proj_bias", "attn.out_proj.weight",
                                                 "attn.out_proj.bias"});
  CHECK(store.at("attn.in_proj_weight").value.rows() == 12);
  CHECK(store.at("attn.in_proj_weight").value.cwiseAbs().maxCoeff() <= std::sqrt(6.0 / 16.0));
  CHECK_THROWS_AS(MultiHeadAttention<double>(store, "bad", 5, 2, rng), Error);
  randomise(store, 50);
  Mask kpm = Mask::Zero(2, 3);
  kpm(1, 2) = true;
  Mask causal = Mask::Zero(3, 3);
  for (Index i = 0; i < 3; ++i)
    for (Index j = i + 1; j < 3; ++j) causal(i, j) = true;
  grad_ok([&](Tape<double>& tp, const Vs& v) { return mha.forward(tp, v[0], v[0], v[0], 2, {&kpm, &causal}); },
          {rnd(6, 4, 10)}, store);
  // cross attention: 2 queries per sequence over 3 keys
  grad_ok([&](Tape<double>& tp, const Vs& v) { return mha.forward(tp, v[0], v[1], v[2], 2, {&kpm, nullptr}); },
          {rnd(4, 4, 11), rnd(6, 4, 12), rnd(6, 4, 13)}, store);
  // packed self-attention equals the unpacked path
  Tape<double> t;
  const M x = rnd(6, 4, 14);
  auto a = t.constant(x), b = t.constant(x);
  CHECK((mha.forward(t, a, a, a, 2).value() - mha.forward(t, a, b, b, 2).value()).cwiseAbs().maxCoeff() < 1e-14);
  // zero sequences
  grad_ok([&](Tape<double>& tp, const Vs& v) { return mha.forward(tp, v[0], v[0], v[0], 3); }, {M(0, 4)}, store);
}

TEST_CASE("TransformerEncoderLayer: torch names, post- and pre-norm gradients, eval determinism") {
  for (bool norm_first : {false, true}) {
    CAPTURE(norm_first);
    ParameterStore<double> store;
    Rng rng(6);
    TransformerEncoderLayer<double> layer(store, "enc.layers.0",
                                          {.d_model = 4, .num_heads = 2, .dim_feedforward = 6,
                                           .activation = Activation::GELU, .norm_first = norm_first},
                                          rng);
    CHECK(names(store) == std::vector<std::string>{
                              "enc.layers.0.self_attn.in_proj_weight", "enc.layers.0.self_attn.in_proj_bias",
                              "enc.layers.0.self_attn.out_proj.weight", "enc.layers.0.self_attn.out_proj.bias",
                              "enc.layers.0.linear1.weight", "enc.layers.0.linear1.bias", "enc.layers.0.linear2.weight",
                              "enc.layers.0.linear2.bias", "enc.layers.0.norm1.weight", "enc.layers.0.norm1.bias",
                              "enc.layers.0.norm2.weight", "enc.layers.0.norm2.bias"});
    randomise(store, 60);
    Mask kpm = Mask::Zero(2, 3);
    kpm(0, 0) = true;
    grad_ok([&](Tape<double>& tp, const Vs& v) { return layer.forward(tp, v[0], 2, {&kpm, nullptr}); },
            {rnd(6, 4, 15)}, store);
    grad_ok([&](Tape<double>& tp, const Vs& v) { return layer.forward(tp, v[0], 2); }, {M(0, 4)}, store);
    // with a generator (training): the dropout masks are constants, so gradients still check
    grad_ok([&](Tape<double>& tp, const Vs& v) { Rng fixed(9); return layer.forward(tp, v[0], 2, {}, &fixed); },
            {rnd(6, 4, 17)}, store);
    Tape<double> t;
    const M x = rnd(6, 4, 16);
    const M eval_out = layer.forward(t, t.constant(x), 2).value();
    CHECK(layer.forward(t, t.constant(x), 2).value() == eval_out);
    Rng a(11), b(11);
    const M train_out = layer.forward(t, t.constant(x), 2, {}, &a).value();
    CHECK((train_out - eval_out).cwiseAbs().maxCoeff() > 1e-3);
    CHECK(layer.forward(t, t.constant(x), 2, {}, &b).value() == train_out);
    // One draw per entry of the three dropout inputs: (B L) x (d_model + dim_feedforward + d_model) = 6 x 14.
    Rng drawn(11);
    std::bernoulli_distribution keep(0.9);
    for (int k = 0; k < 6 * 14; ++k) (void)keep(drawn);
    CHECK(a == drawn);
  }
}

TEST_CASE("TransformerEncoderLayer: dropout masks come from the generator in the documented order") {
  for (bool norm_first : {false, true}) {
    CAPTURE(norm_first);
    ParameterStore<double> store, parts_store;
    Rng rng(13);
    const TransformerEncoderLayer<double> layer(
        store, "enc", {.d_model = 4, .num_heads = 2, .dim_feedforward = 6, .norm_first = norm_first, .dropout = 0.3},
        rng);
    randomise(store, 70);
    // The same computation from the parts, with the dropouts applied in the order the header documents.
    const MultiHeadAttention<double> attn(parts_store, "enc.self_attn", 4, 2, rng);
    const Linear<double> linear1(parts_store, "enc.linear1", 4, 6, rng), linear2(parts_store, "enc.linear2", 6, 4, rng);
    const LayerNorm<double> norm1(parts_store, "enc.norm1", 4), norm2(parts_store, "enc.norm2", 4);
    for (auto& p : parts_store) p.value = store.at(p.name).value;
    const Dropout<double> drop(0.3);
    Tape<double> t;
    const Var<double> x = t.constant(rnd(6, 4, 18));
    Rng for_layer(21), for_parts(21);
    auto self_attention = [&](Var<double> h) { return drop.forward(t, attn.forward(t, h, h, h, 2), &for_parts); };
    auto feed_forward = [&](Var<double> h) {
      const Var<double> hidden = drop.forward(t, relu(linear1.forward(t, h)), &for_parts);
      return drop.forward(t, linear2.forward(t, hidden), &for_parts);
    };
    Var<double> expect;
    if (norm_first) {
      const Var<double> h = add(x, self_attention(norm1.forward(t, x)));
      expect = add(h, feed_forward(norm2.forward(t, h)));
    } else {
      const Var<double> h = norm1.forward(t, add(x, self_attention(x)));
      expect = norm2.forward(t, add(h, feed_forward(h)));
    }
    // Both values are read after the last operation is recorded (a value is a reference into the tape).
    const Var<double> got = layer.forward(t, x, 2, {}, &for_layer);
    CHECK(got.value() == expect.value());
    CHECK(for_layer == for_parts);
  }
}

TEST_CASE("TransformerEncoderLayer: one const layer on two threads with their own generators matches serial runs") {
  ParameterStore<float> store;
  Rng init(12);
  const TransformerEncoderLayer<float> layer(
      store, "enc", {.d_model = 8, .num_heads = 2, .dim_feedforward = 16, .dropout = 0.2}, init);
  const RowMatrix<float> x = RowMatrix<float>::Random(3 * 5, 8);
  constexpr int kRuns = 20;
  // Each run: forward in training mode, backward of the sum; the output and the input gradient.
  auto run = [&](std::uint64_t seed, std::vector<RowMatrix<float>>& out) {
    Tape<float> tape;
    Rng rng(seed);
    for (int r = 0; r < kRuns; ++r) {
      tape.reset();
      const Var<float> in = tape.input(x);
      const Var<float> y = layer.forward(tape, in, 3, {}, &rng);
      tape.backward(ad::sum(y), {.flush_parameter_grads = false});
      out.push_back(y.value());
      out.push_back(in.grad());
    }
  };
  std::vector<RowMatrix<float>> serial_a, serial_b, thread_a, thread_b;
  run(1, serial_a);
  run(2, serial_b);
  std::thread ta([&] { run(1, thread_a); });
  std::thread tb([&] { run(2, thread_b); });
  ta.join();
  tb.join();
  REQUIRE(thread_a.size() == serial_a.size());
  REQUIRE(thread_b.size() == serial_b.size());
  for (std::size_t k = 0; k < serial_a.size(); ++k) {
    CHECK(thread_a[k] == serial_a[k]);
    CHECK(thread_b[k] == serial_b[k]);
  }
  CHECK(serial_a[0] != serial_b[0]);  // different generators, different masks
}

TEST_CASE("a float model trains: loss decreases with plain gradient steps") {
  ParameterStore<float> store;
  Rng rng(7);
  MLP<float> mlp(store, "m", {.in = 2, .hidden = 16, .out = 1, .depth = 2, .activation = Activation::Tanh}, rng);
  RowMatrix<float> x = RowMatrix<float>::Random(64, 2), y(64, 1);
  for (Index i = 0; i < 64; ++i) y(i, 0) = x(i, 0) * x(i, 1);
  Tape<float> t;
  float first = 0, last = 0;
  for (int step = 0; step < 300; ++step) {
    t.reset();
    store.zero_grad();
    auto loss = ad::mean(ad::square(ad::sub(mlp.forward(t, t.constant_ref(x)), t.constant_ref(y))));
    t.backward(loss);
    for (auto& p : store) p.value -= 0.2f * p.grad;
    (step == 0 ? first : last) = loss.value()(0, 0);
  }
  CHECK(last < 0.5f * first);
}
