#pragma once
/// \file
/// Submission module umbrella: INTERACTION multi-agent submission CSVs and Argoverse 2 multi-world
/// predictions (JSON), both readable and writable, and scoring them against challenge CSVs / AV2 scenarios.
#include "dyngraph/forecast/submission/av2_evaluation.hpp"
#include "dyngraph/forecast/submission/av2_predictions.hpp"
#include "dyngraph/forecast/submission/case_ids.hpp"
#include "dyngraph/forecast/submission/interaction_evaluation.hpp"
#include "dyngraph/forecast/submission/interaction_submission.hpp"
#include "dyngraph/forecast/submission/prediction_scoring.hpp"
