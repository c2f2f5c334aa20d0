#pragma once
/// \file
/// Scoring INTERACTION submission files against challenge CSVs, as `progd metrics --format interaction` does:
/// ground truth from one challenge CSV or a directory of them (`<Scenario>_val.csv`, full 40 frames), predictions
/// from one submission CSV or a directory of them (`<Scenario>_sub.csv`), matched by scenario name and case id.
/// Pure functions over the files (thread safe if nobody writes the files meanwhile).

#include <algorithm>
#include <filesystem>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/metrics/interaction_metrics.hpp"
#include "dyngraph/forecast/submission/case_ids.hpp"
#include "dyngraph/forecast/submission/interaction_submission.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// `path` itself if it is a file; else the files directly in the directory whose names end in `suffix`,
/// sorted by name. Throws dyngraph::Error if the path does not exist or the directory has no such file.
inline std::vector<std::filesystem::path> input_files(const std::filesystem::path& path, std::string_view suffix) {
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

/// Scores the submission files of `pred_path` against `ground_truth`. A submission file is matched to the
/// scenario named by its file name, or to the only scenario of the ground truth if there is just one. Ground
/// truth without roles takes them from the submission (apply_submission_roles). Every case of a matched scenario
/// must be predicted, and every predicted case must exist. Throws InputError naming the submission file (and
/// line) or dyngraph::Error otherwise. Results in ground-truth order.
inline std::vector<InteractionCaseMetrics> evaluate_interaction_submissions(CasesByLocation ground_truth,
                                                                            const std::filesystem::path& pred_path,
                                                                            InteractionVariant variant) {
  std::vector<InteractionCaseMetrics> out;
  for (const auto& file : input_files(pred_path, "_sub.csv")) {
    std::string location = location_from_submission_file_name(file);
    if (!ground_truth.count(location)) {
      if (ground_truth.size() != 1)
        throw InputError(file.string(), InputError::Location::none(), "file name",
                         "no ground truth for scenario '" + location + "'");
      location = ground_truth.begin()->first;
    }
    std::vector<Scenario>& cases = ground_truth[location];
    std::map<std::string, std::size_t> by_id;
    for (std::size_t i = 0; i < cases.size(); ++i) by_id.emplace(canonical_id(cases[i].id), i);
    std::vector<const SubmissionCase*> matched(cases.size(), nullptr);
    const std::vector<SubmissionCase> subs = read_interaction_submission(file);
    for (const SubmissionCase& sub : subs) {
      auto it = by_id.find(canonical_id(sub.case_id));
      if (it == by_id.end())
        throw InputError(sub.file, InputError::Location::at_line(sub.first_line), "case_id",
                         "case " + sub.case_id + " is not in the ground truth of " + location);
      matched[it->second] = &sub;
    }
    for (std::size_t i = 0; i < cases.size(); ++i) {
      if (!matched[i])
        throw InputError(file.string(), InputError::Location::none(), "case_id",
                         "no prediction for ground-truth case " + cases[i].id + " of " + location);
      if (variant == InteractionVariant::Official) apply_submission_roles(cases[i], *matched[i]);
      out.push_back(evaluate_interaction_case(cases[i], to_prediction(*matched[i], cases[i]), variant));
    }
  }
  return out;
}

}  // namespace dyngraph::forecast
