// progd plot: draw one case (and optionally a prediction) as an SVG figure in the paper's style.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "cli/command.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/plot.hpp"
#include "dyngraph/forecast/submission.hpp"
#include "dyngraph/forecast/submission/interaction_evaluation.hpp"

namespace {

using namespace dyngraph::forecast;

/// The map of a challenge case: --map if given, else <data dir>/../maps/<location>.osm or <data dir>/maps/...
/// when such a file exists; otherwise none.
std::shared_ptr<const LaneMap> find_map(const std::string& map_option, const std::filesystem::path& data,
                                        const std::string& location) {
  namespace fs = std::filesystem;
  if (!map_option.empty()) return std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(map_option));
  const fs::path dir = fs::is_directory(data) ? data : data.parent_path();
  for (const fs::path& candidate : {dir / ".." / "maps" / (location + ".osm"), dir / "maps" / (location + ".osm")})
    if (fs::is_regular_file(candidate)) return std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(candidate));
  return nullptr;
}

int run(const std::vector<std::string>& argv) {
  progd::cli::Args args("progd plot --data PATH --case ID [--pred FILE] [--map FILE.osm] --out FIG.svg",
                        "Draws one INTERACTION case: lanes, boxes at t = 0 (grey), history (orange), ground truth\n"
                        "(navy) and, with --pred, the joint modes of a submission CSV (one colour per mode, 'x' at the\n"
                        "end). --graph-out also draws the prediction's mode 1 as dynamic-graph snapshots.");
  args.option("data", "challenge CSV file or directory")
      .option("case", "case_id to draw")
      .option("pred", "submission CSV with a prediction for the case", "")
      .option("map", "lanelet2 .osm map (default: ../maps/<Scenario>.osm next to the data, if present)", "")
      .option("modes", "draw at most this many modes", "6")
      .option("out", "output SVG file")
      .option("graph-out", "also write dynamic-graph snapshots of mode 1 (needs --pred) to this SVG", "")
      .option("interval", "steps per snapshot for --graph-out", "10");
  if (!args.parse(argv)) return 0;
  const std::filesystem::path data = args.get("data");
  const std::string case_id = canonical_id(args.get("case"));
  const Scenario* found = nullptr;
  CasesByLocation cases = read_challenge_cases(data);
  for (auto& [location, list] : cases)
    for (Scenario& s : list)
      if (!found && canonical_id(s.id) == case_id) {
        s.map = find_map(args.get("map"), data, location);
        found = &s;
      }
  if (!found) throw dyngraph::Error(data.string() + ": no case " + args.get("case"));

  std::unique_ptr<Prediction> prediction;
  if (const std::string pred = args.get("pred"); !pred.empty()) {
    for (const SubmissionCase& sub : read_interaction_submission(pred))
      if (canonical_id(sub.case_id) == case_id) prediction = std::make_unique<Prediction>(to_prediction(sub, *found));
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
