// A small sequence encoder: per-token MLP embedding, sinusoidal time encoding, one Transformer encoder
// layer over many padded sequences at once, and a regression head. Trains a few steps with plain SGD, then
// runs inference without recording gradients.
#include <iostream>
#include <vector>

#include <dyngraph/nn.hpp>

using namespace dyngraph;
using namespace dyngraph::nn;

int main() {
  constexpr Index kSequences = 8, kLength = 10, kFeatures = 4, kDim = 32;
  ParameterStore<float> store;
  Rng rng(42);
  MLP<float> embed(store, "embed", {.in = kFeatures, .hidden = kDim, .out = kDim, .depth = 2}, rng);
  TransformerEncoderLayer<float> encoder(store, "encoder.layers.0",
                                         {.d_model = kDim, .num_heads = 4, .dim_feedforward = 64,
                                          .activation = Activation::GELU, .norm_first = true, .dropout = 0.1},
                                         rng);
  Linear<float> head(store, "head", kDim, 1, rng);
  std::cout << store.size() << " parameters, " << store.scalar_count() << " scalars\n";

  // kSequences sequences of kLength tokens, stacked by rows; the last 3 tokens of sequence 0 are padding.
  const RowMatrix<float> tokens = RowMatrix<float>::Random(kSequences * kLength, kFeatures);
  const RowMatrix<float> target = tokens.rowwise().sum();
  ad::Mask padding = ad::Mask::Zero(kSequences, kLength);
  padding.block(0, kLength - 3, 1, 3).setConstant(true);
  std::vector<double> time;
  for (Index t = 0; t < kLength; ++t) time.push_back(double(t));
  const SinusoidalTable<float> time_encoding(time, kDim);  // kLength x kDim, built once, added to every sequence

  // dropout_rng == nullptr: eval mode (no dropout). The model is const: only the generator changes.
  auto forward = [&](Tape<float>& tape, Rng* dropout_rng) {
    Var<float> h = embed.forward(tape, tape.constant_ref(tokens));  // (8*10) x 32
    h = time_encoding.add_to(tape, h, kSequences);
    h = encoder.forward(tape, h, kSequences, {.key_padding = &padding}, dropout_rng);  // within each sequence
    return head.forward(tape, h);                                                     // (8*10) x 1
  };

  Tape<float> tape;
  Rng dropout_rng(7);
  for (int step = 0; step < 30; ++step) {
    tape.reset();
    store.zero_grad();
    Var<float> loss = ad::mean(ad::smooth_l1(forward(tape, &dropout_rng), tape.constant_ref(target), 1.0f));
    tape.backward(loss);
    for (Parameter<float>& p : store)
      if (p.has_grad()) p.value -= 0.05f * p.grad;
    if (step % 10 == 0) std::cout << "step " << step << "  loss " << loss.value()(0, 0) << "\n";
  }

  tape.reset();
  ad::NoGradGuard<float> no_grad(tape);  // values only: no closures, no gradient memory
  const RowMatrix<float> prediction = forward(tape, nullptr).value();  // eval mode: no dropout
  std::cout << "prediction for token 0: " << prediction(0, 0) << " (target " << target(0, 0) << ")\n";
}
