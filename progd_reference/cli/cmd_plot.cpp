// progd plot: draw one case (and optionally a prediction) as an SVG figure in the paper's style.
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "cli/models.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/plot.hpp"
#include "dyngraph/forecast/submission.hpp"

namespace progd::cli::cmd_plot {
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
  progd::cli::Args args("progd plot --data PATH --case ID [--pred FILE | --model RUN_DIR] [--map FILE.osm] [--modes K]\n"
                        "                  --out FIG.svg [--graph-out GRAPH.svg] [--graph-mode M] [--interval STEPS]",
                        "Draws one case: lanes, boxes at t = 0 (grey), history (orange), ground truth (navy) and the\n"
                        "joint modes of a prediction (one colour per mode, 'x' at the end): read from --pred, or made\n"
                        "by the trained model of --model. PATH is INTERACTION (challenge CSV or directory of them;\n"
                        "PRED a submission CSV) or AV2 (scenario parquet, scenario directory or directory of them;\n"
                        "PRED a predictions JSON). --graph-out also draws one mode as dynamic-graph snapshots: with\n"
                        "--model the decoder's own graphs G_p and G'_p, with --pred graphs rebuilt from the positions.\n"
                        "Every option is checked before a file is written.");
  args.option("data", "challenge CSV / AV2 scenario file or directory")
      .option("case", "case_id (INTERACTION) or scenario_id (AV2) to draw")
      .option("pred", "submission CSV or AV2 predictions JSON with a prediction for the case", "")
      .option("model", "a training run folder (written by progd train): predict the case with its model", "")
      .option("map", "lanelet2 .osm map (default: maps/<Scenario>.osm beside the data or in an ancestor, if present)", "")
      .integer("modes", "draw at most this many modes", {1, 100}, 6)
      .option("out", "output SVG file")
      .option("graph-out", "also write dynamic-graph snapshots of one mode (needs --pred or --model) to this SVG", "")
      .integer("graph-mode", "the mode --graph-out draws, 1 = the most likely", {1, 100}, 1)
      .integer("interval", "--pred: steps per snapshot for --graph-out", {1, 1000}, 10);
  if (!args.parse(argv)) return 0;
  const std::string pred = args.get("pred"), model_dir = args.get("model"), graph = args.get("graph-out");
  if (!pred.empty() && !model_dir.empty()) throw progd::cli::UsageError("give --pred or --model, not both");
  if (!graph.empty() && pred.empty() && model_dir.empty())
    throw progd::cli::UsageError("--graph-out needs --pred or --model");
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
  std::vector<plot::GraphSnapshotView> views;
  const dyngraph::Index graph_mode = args.get_int("graph-mode") - 1;
  if (!pred.empty()) {
    if (av2) {
      for (const Av2PredictionScenario& p : read_av2_predictions(pred))
        if (p.scenario_id == found->id) prediction = std::make_unique<Prediction>(to_prediction(p, *found, pred));
    } else {
      for (const SubmissionCase& sub : read_interaction_submission(pred))
        if (canonical_id(sub.case_id) == case_id) prediction = std::make_unique<Prediction>(to_prediction(sub, *found));
    }
    if (!prediction) throw dyngraph::Error(pred + ": no prediction for case " + args.get("case"));
  } else if (!model_dir.empty()) {
    progd::cli::CaseForecast forecast = progd::cli::forecast_case(model_dir, *found, !graph.empty(), graph_mode);
    prediction = std::make_unique<Prediction>(std::move(forecast.prediction));
    views = std::move(forecast.snapshots);
  }
  if (!graph.empty() && graph_mode >= prediction->num_modes)
    throw progd::cli::UsageError("--graph-mode " + args.get("graph-mode") + ": the prediction has " +
                                 std::to_string(prediction->num_modes) + " mode(s)");
  if (!graph.empty() && views.empty())
    views = plot::snapshots_from_prediction(*found, *prediction, graph_mode, args.get_int("interval"));

  plot::ScenarioFigureOptions options;
  options.max_modes = args.get_int("modes");
  const plot::SvgFigure figure = plot::scenario_figure(*found, prediction.get(), options);
  std::optional<plot::SvgFigure> graph_figure;
  if (!graph.empty()) graph_figure = plot::dynamic_graph_figure(views, found->map.get());
  figure.write(args.get("out"));  // only now that both figures are drawn
  std::cout << "wrote " << args.get("out") << "\n";
  if (graph_figure) {
    graph_figure->write(graph);
    std::cout << "wrote " << graph << "\n";
  }
  return 0;
}

const progd::cli::Registration reg{{"plot", "draw a case and its predicted joint modes as SVG", run}};

}  // namespace
}  // namespace progd::cli::cmd_plot
