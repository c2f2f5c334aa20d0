#pragma once
/// \file
/// Multimodal kinematic baseline: K joint modes, one per (acceleration, yaw rate) hypothesis. In mode k every
/// agent follows hypothesis k from its present motion (a unicycle: speed(tau) = max(0, v0 + a tau), heading(tau)
/// = heading0 + omega tau), so the modes are joint scenarios ("everyone brakes", "everyone bears left", ...).
/// Mode 0 is (0, 0): constant velocity along the present heading, the most probable. The spread gives minJFDE@6 a meaningful floor below
/// the constant-velocity error. predict() is const and thread safe; it assigns a fresh Prediction (K modes x N
/// agents x T steps, metres, yaw in radians wrapped to [-pi, pi]).

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dyngraph/forecast/baselines/predictor.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// One joint mode: longitudinal acceleration (m/s^2), yaw rate (rad/s) and the mode's probability weight.
struct KinematicHypothesis {
  double acceleration = 0;
  double yaw_rate = 0;
  double weight = 1;
};

struct KinematicOptions {
  /// Default 6 modes: keep going, bear left, bear right, brake, speed up, brake gently while bearing left.
  std::vector<KinematicHypothesis> hypotheses = {
      {0.0, 0.0, 0.3}, {0.0, 0.12, 0.15}, {0.0, -0.12, 0.15}, {-2.5, 0.0, 0.15}, {1.0, 0.0, 0.15}, {-1.0, 0.25, 0.1}};
  Index substeps = 10;  ///< integration substeps per time step
};

class KinematicPredictor final : public Predictor {
public:
  /// Throws dyngraph::Error if there is no hypothesis, a weight is not positive or substeps < 1.
  explicit KinematicPredictor(KinematicOptions options = {}) : options_(std::move(options)) {
    if (options_.hypotheses.empty()) throw Error("kinematic baseline: needs at least one hypothesis");
    if (options_.substeps < 1) throw Error("kinematic baseline: substeps must be >= 1");
    for (const KinematicHypothesis& h : options_.hypotheses)
      if (!(h.weight > 0)) throw Error("kinematic baseline: hypothesis weights must be > 0");
  }

  std::string name() const override { return "kinematic"; }
  const KinematicOptions& options() const { return options_; }

  Prediction predict(const Scenario& scenario) const override {
    const Index T = scenario.split.future_steps, present = scenario.split.present_step();
    const Index K = static_cast<Index>(options_.hypotheses.size());
    Prediction p = Prediction::zeros(scenario.id, default_prediction_targets(scenario), K, T);
    p.yaw.resize(p.positions.rows());
    double total = 0;
    for (const KinematicHypothesis& h : options_.hypotheses) total += h.weight;
    for (Index k = 0; k < K; ++k) p.probabilities[k] = options_.hypotheses[static_cast<std::size_t>(k)].weight / total;
    const double h = scenario.split.dt / static_cast<double>(options_.substeps);
    for (Index n = 0; n < p.num_agents(); ++n) {
      const PresentMotion m =
          present_motion(scenario.agents[static_cast<std::size_t>(p.agents[static_cast<std::size_t>(n)])], scenario.split);
      const double v0 = std::hypot(m.vx, m.vy);
      for (Index k = 0; k < K; ++k) {
        const KinematicHypothesis& hyp = options_.hypotheses[static_cast<std::size_t>(k)];
        double x = m.x, y = m.y, tau = 0;
        // Steps between the last observation and the present are integrated too but not emitted.
        const Index skip = present - m.step;
        for (Index step = 0; step < skip + T; ++step) {
          for (Index sub = 0; sub < options_.substeps; ++sub) {
            const double mid = tau + h / 2;  // midpoint rule
            const double speed = std::max(0.0, v0 + hyp.acceleration * mid);
            const double heading = m.heading + hyp.yaw_rate * mid;
            x += speed * std::cos(heading) * h;
            y += speed * std::sin(heading) * h;
            tau += h;
          }
          if (step < skip) continue;
          const Index r = p.row(k, n, step - skip);
          p.positions(r, 0) = x;
          p.positions(r, 1) = y;
          p.yaw[r] = std::remainder(m.heading + hyp.yaw_rate * tau, 2 * M_PI);  // wrapped to [-pi, pi]
        }
      }
    }
    return p;
  }

private:
  KinematicOptions options_;
};

}  // namespace dyngraph::forecast
