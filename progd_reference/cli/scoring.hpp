#pragma once
// The metrics reports of `progd eval`: each group's forecasts scored by the library's in-memory submission scoring
// (dyngraph/forecast/submission/prediction_scoring.hpp), so `progd eval` and `predict` + `metrics` agree to the
// bit. Also the side-by-side table of several models.
#include <cstdio>
#include <ostream>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli/cases.hpp"
#include "dyngraph/forecast/metrics.hpp"
#include "dyngraph/forecast/metrics/report.hpp"
#include "dyngraph/forecast/submission/prediction_scoring.hpp"

namespace progd::cli {

/// One model's scores: the metrics report JSON of `progd metrics --json` ({dataset, summary, cases}).
inline nlohmann::json score_interaction(const std::vector<CaseGroup>& groups,
                                        std::span<const std::vector<dyngraph::forecast::Prediction>> predictions,
                                        dyngraph::forecast::InteractionVariant variant) {
  using namespace dyngraph::forecast;
  std::vector<InteractionCaseMetrics> scored;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const std::vector<InteractionCaseMetrics> group_scores =
        score_interaction_predictions(groups[g].cases, predictions[g], groups[g].location, variant);
    scored.insert(scored.end(), group_scores.begin(), group_scores.end());
  }
  return metrics_report_json("interaction", summarize_interaction(scored, variant), scored);
}

/// As score_interaction for the single AV2 group.
inline nlohmann::json score_av2(const CaseGroup& group, std::span<const dyngraph::forecast::Prediction> predictions,
                                const dyngraph::forecast::Av2Options& options) {
  using namespace dyngraph::forecast;
  const std::vector<Av2CaseMetrics> scored = score_av2_predictions(group.cases, predictions, options);
  return metrics_report_json("av2", summarize_av2(scored), scored);
}

/// Prints the summaries of several models side by side: one row per metric, one column per model (6 decimals).
/// `reports` are score_* results, `names` their column titles.
inline void print_comparison(std::ostream& os, const std::vector<std::string>& names,
                             const std::vector<nlohmann::json>& reports) {
  const nlohmann::json& first = reports.front()["summary"];
  const bool av2 = reports.front()["dataset"] == "av2";
  std::vector<std::pair<std::string, std::string>> rows;  // label, summary key
  if (av2) {
    os << "Argoverse 2 multi-world: " << first["num_cases"] << " scenarios, " << first["num_scored"] << " scored actors\n";
    rows = {{"minJADE (K=1)", "minJADE_k1"}, {"minJFDE (K=1)", "minJFDE_k1"}, {"minJADE (K)", "minJADE"},
            {"minJFDE (K)", "minJFDE"},      {"actorMR", "actorMR"},         {"actorCR", "actorCR"},
            {"Brier-minJFDE", "brier_minJFDE"}};
  } else {
    os << "INTERACTION multi-agent (" << first["variant"].get<std::string>() << "): " << first["num_cases"]
       << " cases, " << first["num_agents"] << " evaluated agents\n";
    rows = {{"minJointADE", "minJointADE"}, {"minJointFDE", "minJointFDE"}, {"minJointMR", "minJointMR"},
            {"CrossCollisionRate", "CrossCollisionRate"}};
    if (first["num_cases_with_ego"].get<long long>() > 0) rows.emplace_back("EgoCollisionRate", "EgoCollisionRate");
    rows.emplace_back("Consistent-minJointMR", "ConsistentMinJointMR");
  }
  char cell[32];
  os << "  " << std::string(24, ' ');
  for (const std::string& n : names) {
    std::snprintf(cell, sizeof cell, "%12s", n.c_str());
    os << cell;
  }
  os << "\n";
  for (const auto& [label, key] : rows) {
    std::string left = "  " + label;
    left.resize(26, ' ');
    os << left;
    for (const nlohmann::json& r : reports) {
      const nlohmann::json& v = r["summary"][key];  // null when no case was scored
      if (v.is_null())
        std::snprintf(cell, sizeof cell, "%12s", "n/a");
      else
        std::snprintf(cell, sizeof cell, "%12.6f", v.get<double>());
      os << cell;
    }
    os << "\n";
  }
}

}  // namespace progd::cli
