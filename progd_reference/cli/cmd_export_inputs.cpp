// progd export-inputs: the preprocessed model inputs of a batch of scenes as safetensors (progd/batch_tensors.hpp),
// so that another implementation of ProgD (bench/peer/progd_torch.py) runs on exactly the C++ model's inputs.
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/model_config.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "progd/batch_tensors.hpp"

namespace progd::cli::cmd_export_inputs {
namespace {

namespace fc = dyngraph::forecast;

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd export-inputs --data GT --out FILE [--format interaction|av2] [--config PRESET|FILE]\n"
                        "                           [--first I] [--cases N]",
                        "Writes the model inputs of scenes I .. I+N-1 of the data (one batch: scene frame, lane and\n"
                        "polyline graphs, DFS candidates, static fusion edges, targets, ground truth) as one\n"
                        "safetensors file; names and shapes in progd/batch_tensors.hpp.");
  args.option("data", "ground-truth file or directory (as progd predict reads it)")
      .option("out", "output safetensors file")
      .option("format", "interaction or av2", "interaction")
      .option("config", "a preset (interaction, av2, small) or a JSON config file (docs/progd.md)", "interaction")
      .option("first", "index of the first scene", "0")
      .option("cases", "number of scenes in the batch", "1");
  if (!args.parse(argv)) return 0;
  const std::string format = args.get("format");
  if (format != "interaction" && format != "av2")
    throw progd::cli::UsageError("unknown --format '" + format + "', expected interaction or av2");
  const progd::Config config = progd::cli::config_argument(args.get("config"));
  const long long first = args.get_int("first"), count = args.get_int("cases");
  if (first < 0 || count < 1) throw progd::cli::UsageError("--first must be >= 0 and --cases >= 1");
  const std::vector<fc::Scenario> scenarios =
      fc::load_scenarios(args.get("data"), format == "av2" ? fc::DatasetFormat::av2 : fc::DatasetFormat::interaction);
  if (static_cast<std::size_t>(first + count) > scenarios.size())
    throw progd::cli::UsageError("--first " + std::to_string(first) + " --cases " + std::to_string(count) + ": the data has " +
                                 std::to_string(scenarios.size()) + " scenes");
  fc::LaneGraphCache cache;
  std::vector<fc::SceneInputs> scenes;
  for (long long i = first; i < first + count; ++i)
    scenes.push_back(fc::make_scene_inputs(scenarios[static_cast<std::size_t>(i)], cache,
                                           {config.observed_steps, config.future_steps, config.candidates}));
  const progd::SceneBatch<float> batch = progd::make_scene_batch<float>(std::move(scenes), config);
  dyngraph::io::save_safetensors(args.get("out"), progd::batch_tensors(batch, config));
  std::cout << args.get("out") << ": " << batch.num_scenarios() << " scenes, " << batch.num_agents() << " agents ("
            << batch.num_targets() << " targets), " << batch.num_lanes() << " lane nodes\n";
  return 0;
}

const progd::cli::Registration reg{{"export-inputs", "write the preprocessed model inputs of a batch as safetensors", run}};

}  // namespace
}  // namespace progd::cli::cmd_export_inputs
