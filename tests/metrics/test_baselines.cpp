// Baselines: constant velocity reproduces constant-velocity ground truth exactly (metrics 0); the kinematic
// modes follow closed-form unicycle paths (arcs, braking to a stop) and give a lower minJFDE than CV on a turn.
#include <doctest/doctest.h>

#include <cmath>

#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/metrics.hpp"
#include "metrics/scenario_builders.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

namespace {

Scenario cv_scene() {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario("1", {straight_agent("1", 0, 0, 8, 1, split), straight_agent("2", 20, 5, -6, 0, split),
                                   straight_agent("3", -30, -4, 0, 7, split)});
  for (Agent& a : s.agents) a.roles.to_predict = true;
  s.agents[0].roles.is_ego = true;
  return s;
}

// An agent on a circular arc: speed v, yaw rate w, starting at the origin heading +x at the present step.
Agent arc_agent(std::string id, double v, double w, const TimeSplit& split) {
  Agent a = straight_agent(std::move(id), 0, 0, v, 0, split);
  for (Index s = 0; s < split.total_steps(); ++s) {
    const double tau = split.dt * static_cast<double>(s - split.present_step());
    AgentState& st = a.states[static_cast<std::size_t>(s)];
    st.x = v / w * std::sin(w * tau);
    st.y = v / w * (1 - std::cos(w * tau));
    st.vx = v * std::cos(w * tau);
    st.vy = v * std::sin(w * tau);
    st.yaw = w * tau;
  }
  return a;
}

}  // namespace

TEST_CASE("default prediction targets") {
  Scenario s = cv_scene();
  CHECK(default_prediction_targets(s) == std::vector<Index>{0, 1, 2});
  s.agents[1].roles.to_predict = false;
  CHECK(default_prediction_targets(s) == std::vector<Index>{0, 2});
  for (Agent& a : s.agents) a.roles = {};
  s.agents[2].roles.category = TrackCategory::Focal;
  CHECK(default_prediction_targets(s) == std::vector<Index>{2});
  s.agents[2].roles.category = TrackCategory::Unscored;
  s.agents[1].valid[9] = 0;
  s.agents[2].type = AgentType::PedestrianOrBicycle;
  CHECK(default_prediction_targets(s) == std::vector<Index>{0});
}

TEST_CASE("constant velocity on constant-velocity ground truth scores 0") {
  const Scenario s = cv_scene();
  const ConstantVelocityPredictor cv;
  const Prediction p = cv.predict(s);
  CHECK(p.num_modes == 1);
  CHECK(p.probabilities[0] == 1.0);
  const InteractionCaseMetrics m = evaluate_interaction_case(s, p, InteractionVariant::Official);
  CHECK(m.min_joint_ade == doctest::Approx(0.0).epsilon(1e-12).scale(1));
  CHECK(m.min_joint_fde < 1e-9);
  CHECK(m.min_joint_mr == 0.0);
  CHECK(m.cross_collision_rate == 0.0);
  CHECK(p.yaw[p.row(0, 1, 0)] == doctest::Approx(M_PI));
  CHECK(p.yaw[p.row(0, 2, 29)] == doctest::Approx(M_PI / 2));
}

TEST_CASE("constant velocity extrapolates from the last observed step") {
  Scenario s = cv_scene();
  s.agents[1].valid[9] = 0;  // last seen at step 8 (x = 20 - 4.8), moving -6 m/s
  s.agents[1].valid[8] = 1;
  const Prediction p = ConstantVelocityPredictor{}.predict(s);
  CHECK(p.x(0, 1, 0) == doctest::Approx(20 - 0.6 * 10));  // the state at step 10
  CHECK(p.x(0, 1, 29) == doctest::Approx(20 - 0.6 * 39));
  for (Index st = 0; st < 10; ++st) s.agents[2].valid[static_cast<std::size_t>(st)] = 0;
  CHECK_THROWS_WITH_AS(ConstantVelocityPredictor{}.predict(s), "agent '3' has no observed step to predict from", Error);
}

TEST_CASE("kinematic modes follow closed-form unicycle paths") {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario("2", {straight_agent("a", 0, 0, 5, 0, split), straight_agent("b", 0, 10, 0, -12, split)});
  KinematicOptions o;
  o.hypotheses = {{0, 0, 2}, {0, 0.2, 1}, {-2.5, 0, 1}};
  const KinematicPredictor kin(o);
  const Prediction p = kin.predict(s);
  const Prediction cv = ConstantVelocityPredictor{}.predict(s);
  REQUIRE(p.num_modes == 3);
  CHECK(p.probabilities[0] == doctest::Approx(0.5));
  CHECK(p.probabilities[2] == doctest::Approx(0.25));
  for (Index n = 0; n < 2; ++n)
    for (Index t = 0; t < 30; ++t) {
      CHECK(p.x(0, n, t) == doctest::Approx(cv.x(0, n, t)).epsilon(1e-12).scale(1));
      CHECK(p.y(0, n, t) == doctest::Approx(cv.y(0, n, t)).epsilon(1e-12).scale(1));
    }
  // Mode 1, agent a: arc of radius 25 m from (4.5, 0) heading +x: after 3 s the turned angle is 0.6 rad.
  // The midpoint rule over 0.01 s substeps is off by a relative (w h)^2 / 24 = 1.7e-7 per substep.
  const double x0 = 5 * 0.1 * 9;
  CHECK(p.x(1, 0, 29) == doctest::Approx(x0 + 25 * std::sin(0.6)).epsilon(1e-6));
  CHECK(p.y(1, 0, 29) == doctest::Approx(25 * (1 - std::cos(0.6))).epsilon(1e-6));
  CHECK(p.yaw[p.row(1, 0, 29)] == doctest::Approx(0.6));
  // Mode 2, agent b: brakes at 2.5 m/s^2 from 12 m/s, which takes 4.8 s > 3 s: 12 * 3 - 2.5 * 9 / 2 = 24.75 m.
  const double y0 = 10 - 12 * 0.9;
  CHECK(p.y(2, 1, 29) == doctest::Approx(y0 - 24.75).epsilon(1e-9));
  // Agent a (5 m/s) stops after 2 s, 5 m on, and stays.
  CHECK(p.x(2, 0, 19) == doctest::Approx(x0 + 5.0).epsilon(1e-9));
  CHECK(p.x(2, 0, 29) == doctest::Approx(x0 + 5.0).epsilon(1e-9));
  CHECK_THROWS_AS(KinematicPredictor(KinematicOptions{{}, 10}), Error);
}

TEST_CASE("on a turning scene the kinematic baseline beats constant velocity") {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario("3", {arc_agent("a", 10, 0.12, split)});
  s.agents[0].roles.to_predict = true;
  const InteractionCaseMetrics cv =
      evaluate_interaction_case(s, ConstantVelocityPredictor{}.predict(s), InteractionVariant::Official);
  const InteractionCaseMetrics kin =
      evaluate_interaction_case(s, KinematicPredictor{}.predict(s), InteractionVariant::Official);
  CHECK(cv.min_joint_fde > 5.0);   // the arc bends about 5.4 m away from the tangent in 3 s
  CHECK(kin.best_mode == 1);       // the "bear left" hypothesis is the true yaw rate
  CHECK(kin.min_joint_fde < 1e-4);
  CHECK(kin.num_modes == 6);
}
