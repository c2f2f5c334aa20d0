// progd predict: run a predictor (a baseline or ProgD) over a data set and write submission files.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/model_config.hpp"
#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/submission.hpp"
#include "progd/config.hpp"
#include "progd/predictor.hpp"

namespace {

using namespace dyngraph::forecast;

std::unique_ptr<Predictor> make_predictor(const progd::cli::Args& args) {
  const std::string model = args.get("model");
  if (model == "cv") return std::make_unique<ConstantVelocityPredictor>();
  if (model == "kinematic") {
    KinematicOptions options;
    const long long modes = args.get_int("modes");
    if (modes < 1 || modes > static_cast<long long>(options.hypotheses.size()))
      throw progd::cli::UsageError("--modes must be 1.." + std::to_string(options.hypotheses.size()) + " for the kinematic model");
    options.hypotheses.resize(static_cast<std::size_t>(modes));
    return std::make_unique<KinematicPredictor>(options);
  }
  if (model == "progd") {
    const progd::Config config = progd::cli::config_argument(args.get("config"));
    const std::string weights = args.get("weights");
    if (weights.empty()) {
      std::cerr << "progd predict: no --weights given: ProgD runs with freshly initialised (untrained) weights\n";
      return std::make_unique<progd::Predictor>(config);
    }
    return std::make_unique<progd::Predictor>(config, weights);
  }
  throw progd::cli::UsageError("unknown --model '" + model + "', expected cv, kinematic or progd");
}

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd predict --model cv|kinematic|progd --data GT --out DIR [--format interaction|av2] [--modes K]\n"
                        "                     [--config PRESET|FILE] [--weights FILE]",
                        "Predicts every case of the data; only the observed steps are used.\n"
                        "interaction: GT is a challenge CSV (train/val or test) or a directory of them; writes one\n"
                        "submission CSV per scenario, DIR/<Scenario>_sub.csv.\n"
                        "av2: GT is a scenario parquet, a scenario directory or a directory of them; writes\n"
                        "DIR/av2_predictions.json (format in docs/metrics.md).");
  args.option("model", "cv (constant velocity, 1 mode), kinematic (joint speed/yaw-rate hypotheses) or progd")
      .option("data", "ground-truth file or directory")
      .option("out", "output directory")
      .option("format", "interaction or av2", "interaction")
      .option("modes", "number of kinematic modes, 1..6", "6")
      .option("config", "progd: a preset (interaction, av2, small) or a JSON config file (docs/progd.md)", "small")
      .option("weights", "progd: a safetensors checkpoint of the model's parameters", "");
  if (!args.parse(argv)) return 0;
  const std::unique_ptr<Predictor> model = make_predictor(args);
  const std::filesystem::path out = args.get("out");
  const std::string format = args.get("format");
  if (format == "av2") {
    const std::vector<Scenario> scenarios = read_av2_scenarios(args.get("data"));
    std::vector<Prediction> predictions;
    for (const Scenario& s : scenarios) predictions.push_back(model->predict(s));
    write_av2_predictions(out / "av2_predictions.json", scenarios, predictions);
    std::cout << (out / "av2_predictions.json").string() << ": " << scenarios.size() << " scenarios (" << model->name()
              << ")\n";
    return 0;
  }
  if (format != "interaction") throw progd::cli::UsageError("unknown --format '" + format + "', expected interaction or av2");
  const CasesByLocation data = read_challenge_cases(args.get("data"));
  std::size_t total = 0;
  for (const auto& [location, cases] : data) {
    std::vector<Prediction> predictions;
    predictions.reserve(cases.size());
    for (const Scenario& s : cases) predictions.push_back(model->predict(s));
    const std::filesystem::path file = out / interaction_submission_file_name(location);
    write_interaction_submission(file, cases, predictions);
    std::cout << file.string() << ": " << cases.size() << " cases (" << model->name() << ")\n";
    total += cases.size();
  }
  std::cout << "predicted " << total << " cases in " << data.size() << " scenario(s)\n";
  return 0;
}

const progd::cli::Registration reg{{"predict", "run a predictor (cv, kinematic, progd) and write submission files", run}};

}  // namespace
