// Fits y = 3 x0 - 2 x1 + 0.5 with a hand-written model on the tape, then checks the model's gradients with
// check_gradients. Prints the loss every 50 steps and "gradients ok".
#include <iostream>

#include <dyngraph/autodiff.hpp>

using namespace dyngraph;
using namespace dyngraph::ad;

int main() {
  // Parameters live in a store, outside any tape, under dotted names.
  ParameterStore<float> store;
  Parameter<float>& w = store.add("model.weight", 1, 2);  // out x in, zero-initialised
  Parameter<float>& b = store.add("model.bias", 1, 1);

  RowMatrix<float> x = RowMatrix<float>::Random(256, 2);
  RowMatrix<float> y = (x.col(0) * 3.0f - x.col(1) * 2.0f).array() + 0.5f;

  Tape<float> tape;
  for (int step = 0; step <= 200; ++step) {
    tape.reset();  // keeps the node buffers from the previous step
    store.zero_grad();
    Var<float> pred = linear(tape.constant_ref(x), tape.param(w), tape.param(b));  // 256 x 1
    Var<float> loss = mean(square(sub(pred, tape.constant_ref(y))));                // 1 x 1
    tape.backward(loss);                                                            // w.grad, b.grad +=
    for (Parameter<float>& p : store) p.value -= 0.1f * p.grad;
    if (step % 50 == 0) std::cout << "step " << step << "  loss " << loss.value()(0, 0) << "\n";
  }
  std::cout << "weight " << w.value << "  bias " << b.value << "\n";

  // The same model in double, checked against central differences.
  ParameterStore<double> checked;
  checked.add("model.weight", RowMatrix<double>::Random(1, 2));
  checked.add("model.bias", RowMatrix<double>::Random(1, 1));
  auto model = [&](Tape<double>& t, const std::vector<Var<double>>& in) {
    return square(linear(in[0], t.param(checked.at("model.weight")), t.param(checked.at("model.bias"))));
  };
  const GradCheckResult r = check_gradients(model, {RowMatrix<double>::Random(5, 2)}, &checked);
  std::cout << (r.ok ? "gradients ok" : "gradient mismatch:\n" + r.report) << "\n";
  return r.ok ? 0 : 1;
}
