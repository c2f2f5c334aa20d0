// Partner of torch_optim_reference.py: replays the recorded gradients through dyngraph's optimizers (float)
// and compares the final parameters with torch.optim's. Exits non-zero, printing the worst element, when
// any element differs by more than 1e-6 * max(1, |torch value|).
#include <cmath>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "dyngraph/io.hpp"
#include "dyngraph/optim.hpp"

using namespace dyngraph;

namespace {

std::unique_ptr<optim::Optimizer<float>> make_optimizer(const nlohmann::json& c) {
  const std::string kind = c.at("kind");
  if (kind == "sgd")
    return std::make_unique<optim::SGD<float>>(
        optim::SGDOptions{c.at("lr"), c.at("momentum"), c.at("dampening"), c.at("weight_decay"), c.at("nesterov")});
  const optim::AdamOptions o{c.at("lr"), c.at("beta1"), c.at("beta2"), c.at("eps"), c.at("weight_decay")};
  if (kind == "adam") return std::make_unique<optim::Adam<float>>(o);
  return std::make_unique<optim::AdamW<float>>(o);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: compare_optimizers FILE\n";
    return 2;
  }
  try {
    const io::TensorFile f = io::load_safetensors(argv[1]);
    const auto configs = nlohmann::json::parse(f.meta("configs"));
    const int steps = std::stoi(f.meta("steps"));
    const char* names[] = {"a", "b", "c"};
    bool ok = true;
    for (const auto& [config, c] : configs.items()) {
      ad::ParameterStore<float> store;
      for (const char* p : names) store.add(p, f.matrix<float>(std::string("init/") + p));
      auto opt = make_optimizer(c);
      for (int t = 0; t < steps; ++t) {
        for (const char* p : names) {
          const std::string key = "grad/" + std::to_string(t) + "/" + p;
          store.at(p).grad = f.tensors.count(key) ? f.matrix<float>(key) : RowMatrix<float>();
        }
        if (!c.at("clip").is_null()) optim::clip_grad_norm(store, c.at("clip").get<double>());
        opt->step(store);
      }
      double worst = 0;
      for (const char* p : names) {
        const RowMatrix<float> want = f.matrix<float>(config + "/final/" + p);
        const RowMatrix<float>& got = store.at(p).value;
        for (Index i = 0; i < want.size(); ++i) {
          const double err =
              std::abs(double(got.data()[i]) - want.data()[i]) / std::max(1.0, std::abs(double(want.data()[i])));
          worst = std::max(worst, err);
        }
      }
      std::cout << config << ": largest relative difference to torch.optim " << worst << "\n";
      if (!(worst <= 1e-6)) ok = false;
    }
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "compare_optimizers: " << e.what() << "\n";
    return 1;
  }
}
