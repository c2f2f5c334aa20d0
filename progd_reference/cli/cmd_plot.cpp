// progd plot: draw one case (and optionally a prediction) as an SVG figure in the paper's style.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/plot.hpp"
#include "dyngraph/forecast/submission.hpp"

namespace {

using namespace dyngraph::forecast;

/// The map of a challenge case: --map if given, else maps/<location>.osm found by find_lanelet2_map next to the
/// data or in an ancestor directory; otherwise none (the figure is drawn without lanes).
std::shared_ptr<const LaneMap> find_map(const std::string& map_option, const std::filesystem::path& data,
                                        const std::string& location) {
  if (!map_option.empty()) return std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(map_option));
  if (const auto found = find_lanelet2_map(data, location))
    return std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(*found));
  return nullptr;
}

/// True if the directory holds a .csv file (INTERACTION data) rather than AV2 scenario directories.
bool has_csv(const std::filesystem::path& dir) {
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".csv") return true;
  return false;
}

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd plot --data PATH --case ID [--pred FILE] [--map FILE.osm] --out FIG.svg",
                        "Draws one case: lanes, boxes at t = 0 (grey), history (orange), ground truth (navy) and, with\n"
                        "--pred, the joint modes of a prediction (one colour per mode, 'x' at the end). PATH is INTERACTION\n"
                        "(challenge CSV or directory of them; PRED a submission CSV) or AV2 (scenario parquet, scenario\n"
                        "directory or directory of them; PRED a predictions JSON). --graph-out also draws the\n"
                        "prediction's mode 1 as dynamic-graph snapshots.");
  args.option("data", "challenge CSV / AV2 scenario file or directory")
      .option("case", "case_id (INTERACTION) or scenario_id (AV2) to draw")
      .option("pred", "submission CSV or AV2 predictions JSON with a prediction for the case", "")
      .option("map", "lanelet2 .osm map (default: maps/<Scenario>.osm beside the data or in an ancestor, if present)", "")
      .option("modes", "draw at most this many modes", "6")
      .option("out", "output SVG file")
      .option("graph-out", "also write dynamic-graph snapshots of mode 1 (needs --pred) to this SVG", "")
      .option("interval", "steps per snapshot for --graph-out", "10");
  if (!args.parse(argv)) return 0;
  const std::filesystem::path data = args.get("data");
  const std::string case_id = canonical_id(args.get("case"));
  const bool av2 = data.extension() == ".parquet" || (std::filesystem::is_directory(data) && !has_csv(data));
  std::vector<Scenario> scenarios;
  if (av2) {
    scenarios = read_av2_scenarios(data);
  } else {
    for (auto& [location, list] : read_challenge_cases(data))
      for (Scenario& s : list)
        if (canonical_id(s.id) == case_id) {
          s.map = find_map(args.get("map"), data, location);
          scenarios.push_back(std::move(s));
        }
  }
  const Scenario* found = nullptr;
  for (const Scenario& s : scenarios)
    if (!found && canonical_id(s.id) == case_id) found = &s;
  if (!found) throw dyngraph::Error(data.string() + ": no case " + args.get("case"));

  std::unique_ptr<Prediction> prediction;
  if (const std::string pred = args.get("pred"); !pred.empty()) {
    if (av2) {
      for (const Av2PredictionScenario& p : read_av2_predictions(pred))
        if (p.scenario_id == found->id) prediction = std::make_unique<Prediction>(to_prediction(p, *found, pred));
    } else {
      for (const SubmissionCase& sub : read_interaction_submission(pred))
        if (canonical_id(sub.case_id) == case_id) prediction = std::make_unique<Prediction>(to_prediction(sub, *found));
    }
    if (!prediction) throw dyngraph::Error(pred + ": no prediction for case " + args.get("case"));
  }
  plot::ScenarioFigureOptions options;
  options.max_modes = args.get_int("modes");
  plot::scenario_figure(*found, prediction.get(), options).write(args.get("out"));
  std::cout << "wrote " << args.get("out") << "\n";
  if (const std::string graph = args.get("graph-out"); !graph.empty()) {
    if (!prediction) throw progd::cli::UsageError("--graph-out needs --pred");
    const auto snapshots = plot::snapshots_from_prediction(*found, *prediction, 0, args.get_int("interval"));
    plot::dynamic_graph_figure(snapshots, found->map.get()).write(graph);
    std::cout << "wrote " << graph << "\n";
  }
  return 0;
}

const progd::cli::Registration reg{{"plot", "draw a case and its predicted joint modes as SVG", run}};

}  // namespace
