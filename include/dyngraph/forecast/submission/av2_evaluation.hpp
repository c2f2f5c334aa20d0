#pragma once
/// \file
/// Scoring Argoverse 2 predictions (JSON, av2_predictions.hpp) against scenario files, as
/// `progd metrics --format av2` does. Ground truth: a `scenario_<id>.parquet` file, a scenario directory
/// (`<id>/scenario_<id>.parquet` + `log_map_archive_<id>.json`), or a directory of scenario directories.
/// Pure functions over the files (thread safe if nobody writes the files meanwhile).

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "dyngraph/forecast/av2/scenario_directory.hpp"
#include "dyngraph/forecast/metrics/av2_metrics.hpp"
#include "dyngraph/forecast/submission/av2_predictions.hpp"
#include "dyngraph/forecast/submission/interaction_evaluation.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// True if `dir` holds `scenario_<dir name>.parquet`.
inline bool is_av2_scenario_directory(const std::filesystem::path& dir) {
  const std::filesystem::path base = dir.has_filename() ? dir : dir.parent_path();
  std::error_code ec;
  return std::filesystem::is_regular_file(base / ("scenario_" + base.filename().string() + ".parquet"), ec);
}

/// Reads AV2 ground truth from `path` (see the file comment), scenarios sorted by directory name. A bare parquet
/// file gives a scenario without a map. Throws dyngraph::Error if nothing is found, InputError for bad files.
DYNGRAPH_DECL std::vector<Scenario> read_av2_scenarios(const std::filesystem::path& path)
#if DYNGRAPH_FUNCTION_BODIES
{
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return {av2::read_scenario(path)};
  if (is_av2_scenario_directory(path)) return {av2::read_scenario_directory(path)};
  if (!fs::is_directory(path, ec)) throw Error(path.string() + ": no such file or directory");
  std::vector<fs::path> dirs;
  for (const fs::directory_entry& e : fs::directory_iterator(path))
    if (e.is_directory() && is_av2_scenario_directory(e.path())) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  if (dirs.empty()) throw Error(path.string() + ": no AV2 scenario directory (<id>/scenario_<id>.parquet) found");
  std::vector<Scenario> out;
  for (const fs::path& d : dirs) out.push_back(av2::read_scenario_directory(d));
  return out;
}
#else
;
#endif

/// Scores the predictions of `pred_path` (a JSON file or a directory of *.json) against `ground_truth`. Every
/// ground-truth scenario must be predicted exactly once and every predicted scenario must exist. Results in
/// ground-truth order. Throws InputError naming the predictions file otherwise.
DYNGRAPH_DECL std::vector<Av2CaseMetrics> evaluate_av2_predictions(const std::vector<Scenario>& ground_truth,
                                                            const std::filesystem::path& pred_path,
                                                            const Av2Options& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  std::map<std::string, std::size_t> by_id;
  for (std::size_t i = 0; i < ground_truth.size(); ++i) by_id.emplace(ground_truth[i].id, i);
  std::vector<Prediction> preds(ground_truth.size());
  std::vector<std::string> source(ground_truth.size());
  for (const auto& file : input_files(pred_path, ".json")) {
    for (const Av2PredictionScenario& s : read_av2_predictions(file)) {
      auto it = by_id.find(s.scenario_id);
      if (it == by_id.end())
        throw InputError(file.string(), InputError::Location::none(), "scenario_id",
                         "scenario '" + s.scenario_id + "' is not in the ground truth");
      if (!source[it->second].empty())
        throw InputError(file.string(), InputError::Location::none(), "scenario_id",
                         "scenario '" + s.scenario_id + "' was already predicted in " + source[it->second]);
      preds[it->second] = to_prediction(s, ground_truth[it->second], file.string());
      source[it->second] = file.string();
    }
  }
  std::vector<Av2CaseMetrics> out;
  for (std::size_t i = 0; i < ground_truth.size(); ++i) {
    if (source[i].empty())
      throw InputError(pred_path.string(), InputError::Location::none(), "scenario_id",
                       "no prediction for ground-truth scenario '" + ground_truth[i].id + "'");
    out.push_back(evaluate_av2_case(ground_truth[i], preds[i], options));
  }
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast
