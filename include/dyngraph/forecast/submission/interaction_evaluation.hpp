#pragma once
/// \file
/// Scoring INTERACTION submission files against challenge CSVs, as `progd metrics --format interaction` does:
/// ground truth from one challenge CSV or a directory of them (`<Scenario>_val.csv`, full 40 frames), predictions
/// from one submission CSV or a directory of them (`<Scenario>_sub.csv`), matched by scenario name and case id.
/// Pure functions over the files (thread safe if nobody writes the files meanwhile).

#include <algorithm>
#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/metrics/interaction_metrics.hpp"
#include "dyngraph/forecast/submission/case_ids.hpp"
#include "dyngraph/forecast/submission/interaction_submission.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// `path` itself if it is a file; else the files directly in the directory whose names end in `suffix`,
/// sorted by name. Throws dyngraph::Error if the path does not exist or the directory has no such file.
DYNGRAPH_DECL std::vector<std::filesystem::path> input_files(const std::filesystem::path& path, std::string_view suffix)
#if DYNGRAPH_FUNCTION_BODIES
{
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_regular_file(path, ec)) return {path};
  if (!fs::is_directory(path, ec)) throw Error(path.string() + ": no such file or directory");
  std::vector<fs::path> out;
  for (const fs::directory_entry& e : fs::directory_iterator(path)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  if (out.empty()) throw Error(path.string() + ": no *" + std::string(suffix) + " file in this directory");
  return out;
}
#else
;
#endif

/// The scenario name of a submission file name: `DR_CHN_Merging_ZS0_sub.csv` -> `DR_CHN_Merging_ZS0`;
/// other names give their stem.
inline std::string location_from_submission_file_name(const std::filesystem::path& path) {
  const std::string name = path.filename().string();
  const std::string suffix = "_sub.csv";
  if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
    return name.substr(0, name.size() - suffix.size());
  return path.stem().string();
}

/// Challenge cases by scenario name (location), in file order.
using CasesByLocation = std::map<std::string, std::vector<Scenario>>;

/// Reads every challenge CSV of `path` (a file or a directory of *.csv).
inline CasesByLocation read_challenge_cases(const std::filesystem::path& path) {
  CasesByLocation out;
  for (const auto& file : input_files(path, ".csv")) {
    interaction::ChallengeCsv csv = interaction::read_challenge_csv(file);
    for (Scenario& s : csv.cases) out[s.location].push_back(std::move(s));
  }
  return out;
}

/// The submission files of `pred_path` by the ground-truth scenario they predict. A file must be named
/// `<Scenario>_sub.csv` for a scenario of `ground_truth` (a directory's other files are ignored), and every
/// scenario must have one. Throws InputError naming the file that matches no scenario, or the missing file.
DYNGRAPH_DECL std::map<std::string, std::filesystem::path> match_submission_files(const CasesByLocation& ground_truth,
                                                                           const std::filesystem::path& pred_path)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::map<std::string, std::filesystem::path> out;
  for (const auto& file : input_files(pred_path, "_sub.csv")) {
    const std::string location = location_from_submission_file_name(file);
    if (!ground_truth.count(location) || file.filename() != interaction_submission_file_name(location))
      throw InputError(file.string(), InputError::Location::none(), "file name",
                       "matches no ground-truth scenario (expected <Scenario>_sub.csv for one of the " +
                           std::to_string(ground_truth.size()) + " scenarios of the ground truth, e.g. " +
                           interaction_submission_file_name(ground_truth.empty() ? "X" : ground_truth.begin()->first) +
                           ")");
    out.emplace(location, file);
  }
  for (const auto& [location, cases] : ground_truth)
    if (!out.count(location))
      throw InputError((pred_path / interaction_submission_file_name(location)).string(), InputError::Location::none(),
                       "file name", "no submission for ground-truth scenario '" + location + "' (" +
                                        std::to_string(cases.size()) + " cases)");
  return out;
}
#else
;
#endif

/// Scores one scenario's parsed submission (`subs`, read from `file`) against its ground-truth `cases`, driven by
/// the ground truth: every case with an evaluated agent (interaction_evaluated_agents: the ground truth alone
/// decides who is evaluated) must be in it with a trajectory for each of those agents, and every case of the
/// submission must exist in the ground truth (extra tracks are ignored). A case without evaluated agents need not
/// be predicted; it is returned unscored (num_agents 0). Throws InputError naming `file` (and the case's first
/// line) or dyngraph::Error otherwise. Results in ground-truth order.
DYNGRAPH_DECL std::vector<InteractionCaseMetrics> evaluate_interaction_submission(std::span<const Scenario> cases,
                                                                           const std::vector<SubmissionCase>& subs,
                                                                           const std::string& location,
                                                                           const std::string& file,
                                                                           InteractionVariant variant)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::map<std::string, std::size_t> by_id;
  for (std::size_t i = 0; i < cases.size(); ++i)
    if (!by_id.emplace(canonical_id(cases[i].id), i).second)
      throw Error("ground truth of " + location + ": case ids '" + cases[by_id.at(canonical_id(cases[i].id))].id +
                  "' and '" + cases[i].id + "' name the same case");
  std::vector<const SubmissionCase*> matched(cases.size(), nullptr);
  for (const SubmissionCase& sub : subs) {
    auto it = by_id.find(canonical_id(sub.case_id));
    if (it == by_id.end())
      throw InputError(sub.file, InputError::Location::at_line(sub.first_line), "case_id",
                       "case " + sub.case_id + " is not in the ground truth of " + location);
    matched[it->second] = &sub;
  }
  std::vector<InteractionCaseMetrics> out;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Scenario& gt = cases[i];
    const std::vector<Index> evaluated = interaction_evaluated_agents(gt, variant);
    if (!matched[i]) {
      if (!evaluated.empty())
        throw InputError(file, InputError::Location::none(), "case_id",
                         "no prediction for ground-truth case " + gt.id + " of " + location + " (" +
                             std::to_string(evaluated.size()) + " evaluated agents)");
      out.push_back(unscored_interaction_case(gt.id, 0));
      continue;
    }
    const SubmissionCase& sub = *matched[i];
    const Prediction pred = to_prediction(sub, gt);
    for (Index a : evaluated)
      if (pred.slot_of(a) < 0)
        throw InputError(sub.file, InputError::Location::at_line(sub.first_line), "track_id",
                         "case " + sub.case_id + ": no prediction for agent '" +
                             gt.agents[static_cast<std::size_t>(a)].id + "', which the ground truth evaluates");
    out.push_back(evaluate_interaction_case(gt, pred, variant));
  }
  return out;
}
#else
;
#endif

/// Scores the submission files of `pred_path` against `ground_truth`: every scenario needs its
/// `<Scenario>_sub.csv` (match_submission_files), each scored by evaluate_interaction_submission. Results in
/// ground-truth order.
DYNGRAPH_DECL std::vector<InteractionCaseMetrics> evaluate_interaction_submissions(const CasesByLocation& ground_truth,
                                                                            const std::filesystem::path& pred_path,
                                                                            InteractionVariant variant)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::vector<InteractionCaseMetrics> out;
  for (const auto& [location, file] : match_submission_files(ground_truth, pred_path)) {
    const std::vector<InteractionCaseMetrics> scored = evaluate_interaction_submission(
        ground_truth.at(location), read_interaction_submission(file), location, file.string(), variant);
    out.insert(out.end(), scored.begin(), scored.end());
  }
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast
