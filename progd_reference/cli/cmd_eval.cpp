// progd eval: a trained run's metrics on a data set, beside the constant-velocity and kinematic baselines.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/args.hpp"
#include "cli/cases.hpp"
#include "cli/command.hpp"
#include "cli/models.hpp"
#include "cli/scoring.hpp"
#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/baselines/predict_all.hpp"
#include "dyngraph/util/atomic_file.hpp"

namespace progd::cli::cmd_eval {
namespace {

using namespace dyngraph::forecast;
// The library's Predictor: in progd::cli, progd::Predictor (progd/predictor.hpp) would hide it.
using dyngraph::forecast::Predictor;

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd eval --data GT --model RUN_DIR [--json FILE] [--format interaction|av2]\n"
                        "                  [--variant official|fjmp] [--threads N]",
                        "Predicts every case of GT with the trained model of RUN_DIR (written by progd train: its\n"
                        "config and best, else last, checkpoint) and with the constant-velocity and kinematic\n"
                        "baselines, scores the three with the metrics of `progd metrics` (the numbers equal those of\n"
                        "`progd predict` + `progd metrics` on the same data) and prints them side by side.\n"
                        "GT as for progd predict --data; it needs ground truth over the whole horizon (train/val).");
  args.option("data", "ground-truth file or directory")
      .option("model", "a training run folder (written by progd train --out)")
      .option("json", "also write the three metrics reports to this JSON file (atomically)", "")
      .choice("variant", "interaction only: official (INTERPRET challenge) or fjmp (all cars, pooled ADE)",
              {"official", "fjmp"}, "official");
  progd::cli::declare_format_option(args);
  progd::cli::declare_threads_option(args);
  if (!args.parse(argv)) return 0;
  const DatasetFormat format = progd::cli::format_of(args);
  const std::string json_file = args.get("json");
  const InteractionVariant variant = args.get("variant") == "fjmp" ? InteractionVariant::Fjmp : InteractionVariant::Official;

  const std::unique_ptr<Predictor> progd_model = progd::cli::load_run_model(args.get("model"));
  const std::vector<progd::cli::CaseGroup> groups = progd::cli::read_case_groups(args.get("data"), format, true);
  const ConstantVelocityPredictor cv;
  const KinematicPredictor kinematic;
  const std::vector<std::string> names = {"progd", "cv", "kinematic"};
  const std::vector<const Predictor*> models = {progd_model.get(), &cv, &kinematic};
  std::vector<nlohmann::json> reports;
  for (const Predictor* model : models) {
    std::vector<std::vector<Prediction>> predictions;
    for (const progd::cli::CaseGroup& g : groups)
      predictions.push_back(predict_all(*model, g.cases, progd::cli::thread_count(args)));
    reports.push_back(format == DatasetFormat::av2 ? progd::cli::score_av2(groups.front(), predictions.front(), {})
                                                   : progd::cli::score_interaction(groups, predictions, variant));
  }
  progd::cli::print_comparison(std::cout, names, reports);
  const std::string headline = format == DatasetFormat::av2 ? "minJFDE" : "minJointFDE";
  const double ours = reports[0]["summary"][headline].get<double>(), cv_value = reports[1]["summary"][headline].get<double>();
  if (cv_value > 0) {
    char line[160];
    std::snprintf(line, sizeof line, "progd's %s is %.1f%% %s the constant-velocity baseline's\n", headline.c_str(),
                  std::abs(1 - ours / cv_value) * 100, ours <= cv_value ? "below" : "above");
    std::cout << line;
  }
  if (!json_file.empty()) {
    nlohmann::json j = {{"dataset", reports.front()["dataset"]}, {"model", args.get("model")}, {"data", args.get("data")}};
    for (std::size_t m = 0; m < names.size(); ++m) j["models"][names[m]] = reports[m];
    dyngraph::write_file_atomically(json_file, j.dump(2) + "\n");
    std::cout << "wrote " << json_file << "\n";
  }
  return 0;
}

const progd::cli::Registration reg{{"eval", "score a trained run beside the constant-velocity and kinematic baselines", run}};

}  // namespace
}  // namespace progd::cli::cmd_eval
