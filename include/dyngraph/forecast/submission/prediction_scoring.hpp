#pragma once
/// \file
/// Scoring forecasts held in memory exactly as `progd metrics` scores the submission files written from them:
/// the forecasts are formatted as their submission (INTERACTION CSV, AV2 predictions JSON; numbers in shortest
/// round-trip form, so no value changes), read back with the submission reader and scored by the same
/// ground-truth-driven rules (interaction_evaluation.hpp, av2_evaluation.hpp). A model's training-time
/// validation and `progd eval` therefore give the numbers of `progd predict` followed by `progd metrics`.
/// Pure functions (thread safe).

#include <span>
#include <string>
#include <vector>

#include "dyngraph/forecast/metrics/av2_metrics.hpp"
#include "dyngraph/forecast/metrics/interaction_metrics.hpp"
#include "dyngraph/forecast/submission/av2_predictions.hpp"
#include "dyngraph/forecast/submission/interaction_evaluation.hpp"
#include "dyngraph/forecast/submission/interaction_submission.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// The metrics of `predictions[i]` for `cases[i]` (same length), all cases of one INTERACTION scenario
/// `location`, as evaluate_interaction_submission scores `<location>_sub.csv` written from them: the ground
/// truth decides who is evaluated under `variant`, and a forecast missing an evaluated agent is an error.
/// Throws dyngraph::Error (InputError naming the in-memory file `<location>_sub.csv`) where the file path would.
DYNGRAPH_DECL std::vector<InteractionCaseMetrics> score_interaction_predictions(std::span<const Scenario> cases,
                                                                               std::span<const Prediction> predictions,
                                                                               const std::string& location,
                                                                               InteractionVariant variant)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string file = interaction_submission_file_name(location);
  return evaluate_interaction_submission(
      cases, parse_interaction_submission(format_interaction_submission(cases, predictions), file), location, file,
      variant);
}
#else
;
#endif

/// The metrics of `predictions[i]` for the AV2 scenario `cases[i]` (same length), as `progd metrics --format av2`
/// scores the `av2_predictions.json` written from them. Throws dyngraph::Error where the file path would.
DYNGRAPH_DECL std::vector<Av2CaseMetrics> score_av2_predictions(std::span<const Scenario> cases,
                                                               std::span<const Prediction> predictions,
                                                               const Av2Options& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string file = "av2_predictions.json";
  const std::vector<Av2PredictionScenario> parsed = parse_av2_predictions(av2_predictions_json(cases, predictions).dump(), file);
  std::vector<Av2CaseMetrics> out;
  out.reserve(cases.size());
  for (std::size_t i = 0; i < cases.size(); ++i)
    out.push_back(evaluate_av2_case(cases[i], to_prediction(parsed[i], cases[i], file), options));
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast
