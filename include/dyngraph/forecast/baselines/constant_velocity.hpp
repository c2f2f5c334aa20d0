#pragma once
/// \file
/// Constant-velocity baseline: one mode (probability 1), each agent continues its present velocity,
/// p(t) = p_present + v * dt * (t + 1 + present - last_seen_step). Yaw: the heading of present_motion().
/// Stateless; predict() is thread safe and assigns a fresh Prediction (N agents x 1 mode x T steps, metres).

#include <string>

#include "dyngraph/forecast/baselines/predictor.hpp"

namespace dyngraph::forecast {

class ConstantVelocityPredictor final : public Predictor {
public:
  std::string name() const override { return "cv"; }

  Prediction predict(const Scenario& scenario) const override {
    const Index T = scenario.split.future_steps, present = scenario.split.present_step();
    Prediction p = Prediction::zeros(scenario.id, default_prediction_targets(scenario), 1, T);
    p.yaw.resize(p.positions.rows());
    for (Index n = 0; n < p.num_agents(); ++n) {
      const PresentMotion m =
          present_motion(scenario.agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])], scenario.split);
      for (Index t = 0; t < T; ++t) {
        const double tau = scenario.split.dt * static_cast<double>(t + 1 + present - m.step);
        const Index r = p.row(0, n, t);
        p.positions(r, 0) = m.x + m.vx * tau;
        p.positions(r, 1) = m.y + m.vy * tau;
        p.yaw[r] = m.heading;
      }
    }
    return p;
  }
};

}  // namespace dyngraph::forecast
