// The C++ side of the PyTorch twin check (tests/progd/twin/check_twin.py): builds a batch, runs ProgD forward,
// the loss and backward, and writes what the twin must reproduce.
//
// Usage: progd_twin_reference CONFIG_JSON synthetic|real SCENES OUT_PREFIX
//   synthetic: SCENES generated intersection + merge scenes (alternating); real: the first SCENES cases of the
//   INTERACTION recording in the data directory.
// Writes OUT_PREFIX.inputs.safetensors (progd/batch_tensors.hpp), OUT_PREFIX.weights.safetensors (the freshly
// initialised parameters, a checkpoint) and OUT_PREFIX.outputs.safetensors: joint, coarse (multiscale only),
// marginal, logits, loss.<term> (1 x 1), best_mode (B, int64) and grad.<parameter> for every parameter.
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/io/checkpoint.hpp"
#include "progd/batch_tensors.hpp"
#include "progd/progd_fixtures.hpp"
#include "test_support.hpp"

namespace {

namespace fc = dyngraph::forecast;
using dyngraph::io::Tensor;

std::vector<fc::Scenario> scenes(const progd::Config& c, const std::string& source, progd::Index count) {
  if (source == "real") {
    std::vector<fc::Scenario> all = fc::load_scenarios(dyngraph::testing::data_dir() / "interaction",
                                                       fc::DatasetFormat::interaction);
    all.resize(std::min<std::size_t>(all.size(), static_cast<std::size_t>(count)));
    return all;
  }
  if (source != "synthetic") throw dyngraph::Error("unknown scene source '" + source + "', expected synthetic or real");
  namespace syn = fc::synthetic;
  std::vector<fc::Scenario> out;
  for (progd::Index i = 0; i < count; ++i) {
    const auto kind = i % 2 == 0 ? syn::MapKind::Intersection : syn::MapKind::Merge;
    out.push_back(progd::testing::synthetic_cases(c, 1, kind, 11 + static_cast<std::uint64_t>(i)).front());
  }
  return out;
}

int run(const std::string& config_json, const std::string& source, progd::Index count, const std::string& prefix) {
  const progd::Config config = progd::config_from_json_text(config_json);
  const progd::SceneBatch<float> batch = progd::testing::batch_of(config, scenes(config, source, count));
  dyngraph::ad::ParameterStore<float> store;
  const progd::Model<float> model(store, config);
  dyngraph::ad::Tape<float> tape;
  const progd::DecoderOutputs<float> out = model.forward(tape, batch);
  const progd::LossTerms<float> loss = model.loss(batch, out);
  tape.backward(loss.total);

  dyngraph::io::save_safetensors(prefix + ".inputs.safetensors", progd::batch_tensors(batch, config));
  dyngraph::io::save_checkpoint<float>(prefix + ".weights.safetensors", store, nullptr, {.config = progd::to_json(config)});
  dyngraph::io::TensorFile f;
  f.tensors["joint"] = Tensor::from_matrix<float>(out.joint.value());
  if (out.coarse.valid()) f.tensors["coarse"] = Tensor::from_matrix<float>(out.coarse.value());
  f.tensors["marginal"] = Tensor::from_matrix<float>(out.marginal.value());
  f.tensors["logits"] = Tensor::from_matrix<float>(out.logits.value());
  f.tensors["loss.total"] = Tensor::from_matrix<float>(loss.total.value());
  f.tensors["loss.joint"] = Tensor::from_matrix<float>(loss.joint.value());
  f.tensors["loss.mid"] = Tensor::from_matrix<float>(loss.mid.value());
  f.tensors["loss.marginal"] = Tensor::from_matrix<float>(loss.marginal.value());
  f.tensors["loss.classification"] = Tensor::from_matrix<float>(loss.classification.value());
  std::vector<std::int64_t> best(loss.best_mode.begin(), loss.best_mode.end());
  f.tensors["best_mode"] = Tensor::from_values<std::int64_t>({static_cast<std::int64_t>(best.size())}, best);
  for (const auto& p : store) {
    const dyngraph::RowMatrix<float> g =
        p.has_grad() ? dyngraph::RowMatrix<float>(p.grad) : dyngraph::RowMatrix<float>::Zero(p.value.rows(), p.value.cols());
    f.tensors["grad." + p.name] = Tensor::from_matrix<float>(g);
  }
  dyngraph::io::save_safetensors(prefix + ".outputs.safetensors", f);
  std::cout << prefix << ": " << batch.num_scenarios() << " scenes, " << batch.num_agents() << " agents, "
            << batch.num_targets() << " targets, " << batch.num_lanes() << " lane nodes, loss "
            << loss.total.value()(0, 0) << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::cerr << "usage: progd_twin_reference CONFIG_JSON synthetic|real SCENES OUT_PREFIX\n";
    return 2;
  }
  try {
    return run(argv[1], argv[2], std::stoll(argv[3]), argv[4]);
  } catch (const std::exception& e) {
    std::cerr << "progd_twin_reference: " << e.what() << "\n";
    return 1;
  }
}
