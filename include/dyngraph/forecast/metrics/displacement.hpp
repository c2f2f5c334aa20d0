#pragma once
/// \file
/// Displacement errors of one predicted mode of one agent against its ground truth: the shared core of the
/// INTERACTION and Argoverse 2 metric suites.

#include <cmath>

#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast {

/// Errors in metres over the T predicted steps (scenario steps first .. first + T - 1).
struct Displacement {
  double sum = 0;         ///< sum of the per-step errors over the steps where the ground truth is valid
  Index valid_steps = 0;  ///< how many steps that sum covers
  double final = 0;       ///< error at the last predicted step (the caller checks its ground truth is valid)
};

/// Displacement of mode k of prediction slot `slot` against `agent`, whose ground truth at scenario step
/// first + t corresponds to predicted step t.
DYNGRAPH_DECL Displacement displacement(const Agent& agent, const Prediction& pred, Index k, Index slot, Index first)
#if DYNGRAPH_FUNCTION_BODIES
{
  Displacement d;
  const Index T = pred.num_steps;
  for (Index t = 0; t < T; ++t) {
    if (!agent.is_valid(first + t)) continue;
    const AgentState& s = agent.at(first + t);
    d.sum += std::hypot(pred.x(k, slot, t) - s.x, pred.y(k, slot, t) - s.y);
    ++d.valid_steps;
  }
  const AgentState& g = agent.at(first + T - 1);
  d.final = std::hypot(pred.x(k, slot, T - 1) - g.x, pred.y(k, slot, T - 1) - g.y);
  return d;
}
#else
;
#endif

}  // namespace dyngraph::forecast
