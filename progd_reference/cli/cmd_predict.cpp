// progd predict: run a predictor (a baseline, ProgD or a trained run) over a data set and write submission files.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/cases.hpp"
#include "cli/command.hpp"
#include "cli/models.hpp"
#include "dyngraph/forecast/baselines/predict_all.hpp"
#include "dyngraph/forecast/submission.hpp"

namespace progd::cli::cmd_predict {
namespace {

using namespace dyngraph::forecast;
// The library's Predictor: in progd::cli, progd::Predictor (progd/predictor.hpp) would hide it.
using dyngraph::forecast::Predictor;

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd predict --model cv|kinematic|progd|RUN_DIR --data GT --out DIR [--format interaction|av2]\n"
                        "                     [--modes K] [--config PRESET|FILE] [--weights FILE] [--threads N]",
                        "Predicts every case of the data; only the observed steps are used.\n"
                        "interaction: GT is a challenge CSV (train/val or test) or a directory of them; writes one\n"
                        "submission CSV per scenario, DIR/<Scenario>_sub.csv (the format has no mode probabilities).\n"
                        "av2: GT is a scenario parquet, a scenario directory or a directory of them; writes\n"
                        "DIR/av2_predictions.json with each scenario's world probabilities (format in docs/metrics.md).\n"
                        "ProgD models read the lanelet2 map maps/<Scenario>.osm beside the data or in an ancestor.");
  progd::cli::declare_model_options(args);
  args.option("data", "ground-truth file or directory").option("out", "output directory");
  progd::cli::declare_format_option(args);
  progd::cli::declare_threads_option(args);
  if (!args.parse(argv)) return 0;
  const std::unique_ptr<Predictor> model = progd::cli::make_predictor(args);
  const DatasetFormat format = progd::cli::format_of(args);
  const std::vector<progd::cli::CaseGroup> groups =
      progd::cli::read_case_groups(args.get("data"), format, progd::cli::model_uses_maps(args.get("model")));
  const std::filesystem::path out = args.get("out");
  std::size_t total = 0;
  for (const progd::cli::CaseGroup& g : groups) {
    const std::vector<Prediction> predictions = predict_all(*model, g.cases, progd::cli::thread_count(args));
    const std::filesystem::path file = progd::cli::submission_file(out, g, format);
    if (format == DatasetFormat::av2)
      write_av2_predictions(file, g.cases, predictions);
    else
      write_interaction_submission(file, g.cases, predictions);
    std::cout << file.string() << ": " << g.cases.size() << (format == DatasetFormat::av2 ? " scenarios (" : " cases (")
              << model->name() << ")\n";
    total += g.cases.size();
  }
  if (format == DatasetFormat::interaction)
    std::cout << "predicted " << total << " cases in " << groups.size() << " scenario(s)\n";
  return 0;
}

const progd::cli::Registration reg{
    {"predict", "run a predictor (cv, kinematic, progd or a trained run) and write submission files", run}};

}  // namespace
}  // namespace progd::cli::cmd_predict
