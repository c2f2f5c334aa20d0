#pragma once
/// \file
/// The prediction interface shared by the baselines and ProgD: a Predictor takes a Scenario and returns a
/// Prediction of its future steps, using only the observed steps (0..present). Also the default choice of which
/// agents to predict and the present motion estimate the kinematic baselines start from.

#include <cmath>
#include <string>
#include <vector>

#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// A forecasting model. `predict` must not read ground truth after the present step. Implementations document
/// their own thread safety; the baselines here are stateless after construction (const predict, thread safe).
class Predictor {
public:
  virtual ~Predictor() = default;
  /// Short model name ("cv", "kinematic", "progd").
  virtual std::string name() const = 0;
  /// K joint modes for `default_prediction_targets(scenario)` over `scenario.split.future_steps` steps.
  virtual Prediction predict(const Scenario& scenario) const = 0;
};

/// The agents a predictor forecasts, in scenario order: the to_predict agents (ego included) if any agent has
/// that role; otherwise the AV2 scored tracks (category Scored or Focal) if any; otherwise every vehicle
/// observed at the present step; otherwise every agent observed at the present step.
DYNGRAPH_DECL std::vector<Index> default_prediction_targets(const Scenario& s)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index present = s.split.present_step();
  auto collect = [&](auto&& keep) {
    std::vector<Index> out;
    for (Index a = 0; a < s.num_agents(); ++a)
      if (keep(s.agents[static_cast<std::size_t>(a)])) out.push_back(a);
    return out;
  };
  std::vector<Index> out = collect([](const Agent& a) { return a.roles.to_predict; });
  if (out.empty()) out = collect([](const Agent& a) { return a.roles.category >= TrackCategory::Scored; });
  if (out.empty()) out = collect([&](const Agent& a) { return is_vehicle(a.type) && a.is_valid(present); });
  if (out.empty()) out = collect([&](const Agent& a) { return a.is_valid(present); });
  return out;
}
#else
;
#endif

/// Where an agent is and how it moves at its last observed step (metres, m/s, radians).
struct PresentMotion {
  Index step = 0;       ///< the last valid observed step (the present step for agents seen at t = 0)
  double x = 0, y = 0;  ///< position at `step`
  double vx = 0, vy = 0;
  double heading = 0;   ///< velocity direction; the box yaw (or 0) when slower than `still_speed`
};

/// Motion of `agent` at its last valid step <= present. Velocity is the state's (vx, vy) when finite, else the
/// difference to the previous step if valid, else 0. Throws dyngraph::Error if the agent is never observed.
DYNGRAPH_DECL PresentMotion present_motion(const Agent& agent, const TimeSplit& split, double still_speed = 0.5)
#if DYNGRAPH_FUNCTION_BODIES
{
  Index step = split.present_step();
  while (step >= 0 && !agent.is_valid(step)) --step;
  if (step < 0) throw Error("agent '" + agent.id + "' has no observed step to predict from");
  const AgentState& s = agent.at(step);
  PresentMotion m;
  m.step = step;
  m.x = s.x;
  m.y = s.y;
  if (std::isfinite(s.vx) && std::isfinite(s.vy)) {
    m.vx = s.vx;
    m.vy = s.vy;
  } else if (step > 0 && agent.is_valid(step - 1)) {
    m.vx = (s.x - agent.at(step - 1).x) / split.dt;
    m.vy = (s.y - agent.at(step - 1).y) / split.dt;
  }
  if (std::hypot(m.vx, m.vy) >= still_speed) m.heading = std::atan2(m.vy, m.vx);
  else if (std::isfinite(s.yaw)) m.heading = s.yaw;
  return m;
}
#else
;
#endif

}  // namespace dyngraph::forecast
