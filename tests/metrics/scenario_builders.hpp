#pragma once
// Hand-made scenarios for the metric, baseline, submission and plot tests: agents moving at constant velocity,
// and predictions copied from the ground truth.
#include <cmath>
#include <string>
#include <vector>

#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"

namespace dyngraph::testing {

/// An agent valid at every step, at (x0 + vx * dt * s, y0 + vy * dt * s) at step s, yaw along the velocity.
inline forecast::Agent straight_agent(std::string id, double x0, double y0, double vx, double vy,
                                      const forecast::TimeSplit& split, double length = 4.0, double width = 1.8,
                                      forecast::AgentType type = forecast::AgentType::Car) {
  forecast::Agent a;
  a.id = std::move(id);
  a.type = type;
  const auto steps = static_cast<std::size_t>(split.total_steps());
  a.states.resize(steps);
  a.valid.assign(steps, 1);
  for (std::size_t s = 0; s < steps; ++s) {
    forecast::AgentState& st = a.states[s];
    st.x = x0 + vx * split.dt * static_cast<double>(s);
    st.y = y0 + vy * split.dt * static_cast<double>(s);
    st.vx = vx;
    st.vy = vy;
    if (forecast::is_vehicle(type)) {
      st.yaw = std::atan2(vy, vx);
      st.length = length;
      st.width = width;
    }
  }
  return a;
}

inline forecast::Scenario make_scenario(std::string id, std::vector<forecast::Agent> agents,
                                        forecast::TimeSplit split = forecast::TimeSplit::interaction()) {
  forecast::Scenario s;
  s.id = std::move(id);
  s.location = "Test_Location";
  s.split = split;
  s.agents = std::move(agents);
  return s;
}

/// K modes, each equal to the ground-truth future of `agents` (invalid steps copy whatever the state holds).
inline forecast::Prediction ground_truth_prediction(const forecast::Scenario& s, const std::vector<Index>& agents,
                                                    Index modes) {
  auto p = forecast::Prediction::zeros(s.id, agents, modes, s.split.future_steps);
  const Index first = s.split.present_step() + 1;
  for (Index k = 0; k < modes; ++k)
    for (Index n = 0; n < p.num_agents(); ++n)
      for (Index t = 0; t < p.num_steps; ++t) {
        const auto& st = s.agents[static_cast<std::size_t>(agents[static_cast<std::size_t>(n)])].at(first + t);
        p.positions(p.row(k, n, t), 0) = st.x;
        p.positions(p.row(k, n, t), 1) = st.y;
      }
  return p;
}

inline std::vector<Index> all_agents(const forecast::Scenario& s) {
  std::vector<Index> v;
  for (Index a = 0; a < s.num_agents(); ++a) v.push_back(a);
  return v;
}

}  // namespace dyngraph::testing
