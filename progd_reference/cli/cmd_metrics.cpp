// progd metrics: score submission files against ground truth with the official metric suites.
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "dyngraph/forecast/metrics.hpp"
#include "dyngraph/forecast/metrics/report.hpp"
#include "dyngraph/forecast/submission.hpp"
#include "dyngraph/util/atomic_file.hpp"

namespace progd::cli::cmd_metrics {
namespace {

using namespace dyngraph::forecast;

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd metrics --format interaction|av2 --gt GT --pred PRED [--json FILE] [--variant official|fjmp]",
                        "Scores predictions against ground truth and prints the aggregate table.\n"
                        "interaction: GT is a challenge CSV with all 40 frames (or a directory of them), PRED a\n"
                        "submission CSV <Scenario>_sub.csv (or a directory of them).\n"
                        "av2: GT is a scenario parquet, a scenario directory or a directory of them, PRED an AV2\n"
                        "predictions JSON (or a directory of them). Metrics per docs/metrics.md.");
  args.choice("format", "data set format", {"interaction", "av2"})
      .option("gt", "ground-truth file or directory")
      .option("pred", "prediction file or directory")
      .option("json", "also write per-case and aggregate results as JSON to this file", "")
      .choice("variant", "interaction only: official (INTERPRET challenge) or fjmp (all cars, pooled ADE)",
              {"official", "fjmp"}, "official")
      .flag("ade-independent", "av2 only: minJADE as min over worlds instead of in the best-FDE world")
      .flag("strict-probabilities", "av2 only: reject probabilities that do not sum to 1 instead of normalising");
  if (!args.parse(argv)) return 0;
  const std::string format = args.get("format");
  const std::string json = args.get("json");
  if (format == "av2") {
    Av2Options options;
    options.ade_in_best_fde_world = !args.flag_set("ade-independent");
    options.normalise_probabilities = !args.flag_set("strict-probabilities");
    const std::vector<Av2CaseMetrics> cases = evaluate_av2_predictions(read_av2_scenarios(args.get("gt")), args.get("pred"), options);
    const Av2Summary summary = summarize_av2(cases);
    print_table(std::cout, summary);
    if (!json.empty()) {
      dyngraph::write_file_atomically(json, metrics_report_json("av2", summary, cases).dump(2) + "\n");
      std::cout << "wrote " << json << "\n";
    }
    return 0;
  }
  const InteractionVariant variant =
      args.get("variant") == "official" ? InteractionVariant::Official : InteractionVariant::Fjmp;
  const std::vector<InteractionCaseMetrics> cases =
      evaluate_interaction_submissions(read_challenge_cases(args.get("gt")), args.get("pred"), variant);
  const InteractionSummary summary = summarize_interaction(cases, variant);
  print_table(std::cout, summary);
  if (!json.empty()) {
    dyngraph::write_file_atomically(json, metrics_report_json("interaction", summary, cases).dump(2) + "\n");
    std::cout << "wrote " << json << "\n";
  }
  return 0;
}

const progd::cli::Registration reg{{"metrics", "score predictions with the INTERACTION / AV2 metric suites", run}};

}  // namespace
}  // namespace progd::cli::cmd_metrics
