// INTERACTION multi-agent metrics: hand-computed cases for the miss rule, the circle collision model and the yaw
// heuristic; properties (perfect, shifted, reordered predictions); and random cases against a brute-force
// re-implementation written here from the definitions in docs/metrics.md.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "dyngraph/forecast/metrics.hpp"
#include "metrics/scenario_builders.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using dyngraph::testing::all_agents;
using dyngraph::testing::ground_truth_prediction;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

TEST_CASE("longitudinal miss threshold by speed") {
  CHECK(longitudinal_miss_threshold(5.0) == doctest::Approx(1.375).epsilon(1e-12));
  CHECK(longitudinal_miss_threshold(0.0) == 1.0);
  CHECK(longitudinal_miss_threshold(1.39) == 1.0);
  CHECK(longitudinal_miss_threshold(1.4) == doctest::Approx(1.0));
  CHECK(longitudinal_miss_threshold(11.0) == doctest::Approx(2.0));
  CHECK(longitudinal_miss_threshold(11.5) == 2.0);
  CHECK(longitudinal_miss_threshold(6.2) == doctest::Approx(1.5));
}

TEST_CASE("the miss rule works in the ground-truth heading frame") {
  // Ground truth heading +y (yaw pi/2): an x error is lateral, a y error longitudinal.
  const double yaw = M_PI / 2;
  CHECK_FALSE(interaction_miss(10.99, 20.0, 10.0, 20.0, yaw, 5.0));  // lateral 0.99
  CHECK(interaction_miss(11.01, 20.0, 10.0, 20.0, yaw, 5.0));        // lateral 1.01
  CHECK_FALSE(interaction_miss(10.0, 21.37, 10.0, 20.0, yaw, 5.0));  // longitudinal 1.37 < 1.375
  CHECK(interaction_miss(10.0, 21.38, 10.0, 20.0, yaw, 5.0));        // longitudinal 1.38 > 1.375
  CHECK(interaction_miss(10.0, 18.6, 10.0, 20.0, yaw, 5.0));         // behind by 1.4
  CHECK_FALSE(interaction_miss(10.0, 21.9, 10.0, 20.0, yaw, 12.0));  // fast: 2 m allowed
  const HeadingFrameError e = heading_frame_error(1.0, 1.0, 0.0, 0.0, M_PI / 4);
  CHECK(e.longitudinal == doctest::Approx(std::sqrt(2.0)));
  CHECK(e.lateral == doctest::Approx(0.0));
}

TEST_CASE("collision threshold and circle centres") {
  CHECK(collision_threshold(1.8, 1.8) == doctest::Approx(1.846760).epsilon(1e-6));
  CHECK(std::abs(collision_threshold(1.8, 1.8) - 3.6 / 1.949359) < 1e-6);
  CHECK(circle_centres({0, 0, 0, 3.9, 1.8}).count == 2);
  CHECK(circle_centres({0, 0, 0, 4.0, 1.8}).count == 3);
  CHECK(circle_centres({0, 0, 0, 7.99, 2.0}).count == 3);
  CHECK(circle_centres({0, 0, 0, 8.0, 2.5}).count == 5);
  // Bus of 12 x 2.5 heading +y at (1, 2): d = 4.75, centres on the y axis at 0, +-4.75, +-2.375.
  const CircleCentres bus = circle_centres({1, 2, M_PI / 2, 12.0, 2.5});
  std::vector<double> ys;
  for (int i = 0; i < bus.count; ++i) {
    CHECK(bus.centres[static_cast<std::size_t>(i)][0] == doctest::Approx(1.0));
    ys.push_back(bus.centres[static_cast<std::size_t>(i)][1]);
  }
  std::sort(ys.begin(), ys.end());
  const std::vector<double> expected = {2 - 4.75, 2 - 2.375, 2, 2 + 2.375, 2 + 4.75};
  for (std::size_t i = 0; i < 5; ++i) CHECK(ys[i] == doctest::Approx(expected[i]));
}

TEST_CASE("two 1.8 m wide cars side by side collide just below 1.846760 m and not just above") {
  // 3.6 / sqrt(3.8) = 1.8467610...: 1.846760 is just below, 1.846762 just above.
  const VehiclePose a{0, 0, 0, 4.5, 1.8};
  VehiclePose b{0, 1.846760, 0, 4.5, 1.8};
  CHECK(vehicles_collide(a, b));
  b.y = 1.846762;
  CHECK_FALSE(vehicles_collide(a, b));
  // Nose to tail along x: the nearest centres are the front one of a (+1.35) and the rear one of b (x - 1.35).
  b = {2.7 + 1.846760, 0, 0, 4.5, 1.8};
  CHECK(vehicles_collide(a, b));
  b.x = 2.7 + 1.846762;
  CHECK_FALSE(vehicles_collide(a, b));
  // Short cars (2 circles at +-0.8 m) heading +y, one behind the other: nearest centres 1.6 m closer than
  // the box centres.
  const VehiclePose c{0, 0, M_PI / 2, 3.4, 1.8};
  CHECK(vehicles_collide(c, {0, 1.6 + 1.846760, M_PI / 2, 3.4, 1.8}));
  CHECK_FALSE(vehicles_collide(c, {0, 1.6 + 1.846762, M_PI / 2, 3.4, 1.8}));
}

TEST_CASE("yaw from predicted positions") {
  const double dt = 0.1;
  Eigen::VectorXd yaw;
  SUBCASE("a long straight path heads along it") {
    Coordinates path(30, 2);
    for (Index t = 0; t < 30; ++t) path.row(t) << 5.0, 1.0 * static_cast<double>(t + 1);  // 10 m/s along +y
    yaw_from_positions(path, 5.0, 0.0, 0.3, dt, yaw);
    for (Index t = 0; t < 30; ++t) CHECK(yaw[t] == doctest::Approx(M_PI / 2));
  }
  SUBCASE("blocks of 6 steps: a path turning from +x to +y") {
    Coordinates path(12, 2);
    for (Index t = 0; t < 6; ++t) path.row(t) << 1.0 * static_cast<double>(t + 1), 0.0;  // 6 m along +x
    for (Index t = 6; t < 12; ++t) path.row(t) << 6.0, 1.0 * static_cast<double>(t - 5);  // then 6 m along +y
    yaw_from_positions(path, 0.0, 0.0, 1.0, dt, yaw);
    for (Index t = 0; t < 6; ++t) CHECK(yaw[t] == doctest::Approx(0.0));
    for (Index t = 6; t < 12; ++t) CHECK(yaw[t] == doctest::Approx(M_PI / 2));
  }
  SUBCASE("a path of 2..5 m uses one velocity from the present to the end") {
    Coordinates path(4, 2);
    path << 0.5, 0.5, 1, 0, 1.5, 0.5, 2, 0;  // a zig-zag of length 4 * sqrt(0.5) = 2.83 m ending on +x
    yaw_from_positions(path, 0.0, 0.0, 1.0, dt, yaw);
    for (Index t = 0; t < 4; ++t) CHECK(yaw[t] == doctest::Approx(0.0));
  }
  SUBCASE("a path of at most 2 m holds the present yaw") {
    Coordinates path(3, 2);
    path << 0, 0.5, 0, 1.0, 0, 1.5;
    yaw_from_positions(path, 0.0, 0.0, 0.7, dt, yaw);
    for (Index t = 0; t < 3; ++t) CHECK(yaw[t] == 0.7);
  }
}

namespace {

// Three cars heading +x at 10 m/s in parallel lanes 4 m apart; agent "ego" is the interesting agent.
Scenario three_cars() {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario("7", {straight_agent("ego", 0, 0, 10, 0, split), straight_agent("1", 0, 4, 10, 0, split),
                                   straight_agent("2", 0, 8, 10, 0, split)});
  for (Agent& a : s.agents) a.roles.to_predict = true;
  s.agents[0].roles.is_ego = true;
  return s;
}

void shift_mode(Prediction& p, Index k, Index slot, double dx, double dy) {
  for (Index t = 0; t < p.num_steps; ++t) {
    p.positions(p.row(k, slot, t), 0) += dx;
    p.positions(p.row(k, slot, t), 1) += dy;
  }
}

}  // namespace

TEST_CASE("a perfect prediction scores zero") {
  const Scenario s = three_cars();
  const Prediction p = ground_truth_prediction(s, all_agents(s), 6);
  for (InteractionVariant v : {InteractionVariant::Official, InteractionVariant::Fjmp}) {
    const InteractionCaseMetrics m = evaluate_interaction_case(s, p, v);
    CHECK(m.num_agents == (v == InteractionVariant::Official ? 2 : 3));
    CHECK(m.min_joint_ade == 0.0);
    CHECK(m.min_joint_fde == 0.0);
    CHECK(m.min_joint_mr == 0.0);
    CHECK(m.cross_collision_rate == 0.0);
    CHECK(m.consistent_min_joint_mr == 0.0);
    CHECK(m.ego_collision.has_value() == (v == InteractionVariant::Official));
    if (m.ego_collision) CHECK(*m.ego_collision == 0.0);
  }
}

TEST_CASE("a shifted prediction scores the shift") {
  const Scenario s = three_cars();
  Prediction p = ground_truth_prediction(s, all_agents(s), 1);
  for (Index n = 0; n < 3; ++n) shift_mode(p, 0, n, 0.3, -0.4);
  const InteractionCaseMetrics m = evaluate_interaction_case(s, p, InteractionVariant::Official);
  CHECK(m.min_joint_ade == doctest::Approx(0.5));
  CHECK(m.min_joint_fde == doctest::Approx(0.5));
  CHECK(m.min_joint_mr == 0.0);  // 0.3 longitudinal, 0.4 lateral
  // Lateral shift of 1.2 m for agent "1" only: one miss out of two targets; ADE = FDE = (1.2 + 0) / 2.
  Prediction q = ground_truth_prediction(s, all_agents(s), 1);
  shift_mode(q, 0, 1, 0.0, 1.2);
  const InteractionCaseMetrics mq = evaluate_interaction_case(s, q, InteractionVariant::Official);
  CHECK(mq.min_joint_ade == doctest::Approx(0.6));
  CHECK(mq.min_joint_fde == doctest::Approx(0.6));
  CHECK(mq.min_joint_mr == doctest::Approx(0.5));
  // Longitudinal 1.9 m at 10 m/s (threshold 1 + 8.6 / 9.6 = 1.8958): a miss; 1.89 m is not.
  Prediction r = ground_truth_prediction(s, all_agents(s), 2);
  shift_mode(r, 0, 2, 1.9, 0.0);
  shift_mode(r, 1, 2, 1.89, 0.0);
  const InteractionCaseMetrics mr = evaluate_interaction_case(s, r, InteractionVariant::Official);
  CHECK(mr.mode_miss_rate[0] == doctest::Approx(0.5));
  CHECK(mr.mode_miss_rate[1] == 0.0);
}

TEST_CASE("reordering the modes changes only the mode indices") {
  const Scenario s = three_cars();
  Prediction p = ground_truth_prediction(s, all_agents(s), 4);
  shift_mode(p, 0, 1, 0.0, 1.5);
  shift_mode(p, 1, 2, 2.0, 0.0);
  shift_mode(p, 2, 1, 0.0, 2.5);  // into agent 2's lane: cross collision
  shift_mode(p, 3, 1, 0.2, 0.1);
  shift_mode(p, 3, 2, -0.1, 0.1);
  const InteractionCaseMetrics m = evaluate_interaction_case(s, p, InteractionVariant::Official);
  CHECK(m.best_mode == 3);
  const std::vector<Index> perm = {2, 3, 0, 1};  // new mode j = old mode perm[j]
  Prediction q = p;
  for (Index j = 0; j < 4; ++j) q.positions.middleRows(q.row(j, 0, 0), 3 * q.num_steps) =
      p.positions.middleRows(p.row(perm[static_cast<std::size_t>(j)], 0, 0), 3 * p.num_steps);
  const InteractionCaseMetrics mq = evaluate_interaction_case(s, q, InteractionVariant::Official);
  CHECK(mq.best_mode == 1);
  CHECK(mq.min_joint_ade == m.min_joint_ade);
  CHECK(mq.min_joint_fde == m.min_joint_fde);
  CHECK(mq.min_joint_mr == m.min_joint_mr);
  CHECK(mq.cross_collision_rate == m.cross_collision_rate);
  CHECK(mq.consistent_min_joint_mr == m.consistent_min_joint_mr);
  for (Index j = 0; j < 4; ++j) {
    CHECK(mq.mode_fde[static_cast<std::size_t>(j)] == m.mode_fde[static_cast<std::size_t>(perm[static_cast<std::size_t>(j)])]);
    CHECK(mq.mode_cross_collision[static_cast<std::size_t>(j)] ==
          m.mode_cross_collision[static_cast<std::size_t>(perm[static_cast<std::size_t>(j)])]);
  }
}

TEST_CASE("cross collisions, consistent miss rate and ego collisions") {
  const Scenario s = three_cars();
  // Mode 0: agent 1 drifts laterally by 1.5 m (a miss, no collision: 2.5 m from agent 2).
  // Mode 1: agent 1 is put into agent 2's lane (collision, no miss for agent 2, miss for agent 1).
  // Mode 2: perfect except agent 2 placed 3 m ahead (miss, no collision).
  Prediction p = ground_truth_prediction(s, all_agents(s), 3);
  shift_mode(p, 0, 1, 0.0, 1.5);
  shift_mode(p, 1, 1, 0.0, 3.0);
  shift_mode(p, 2, 2, 3.0, 0.0);
  InteractionCaseMetrics m = evaluate_interaction_case(s, p, InteractionVariant::Official);
  CHECK(m.mode_cross_collision == std::vector<std::uint8_t>{0, 1, 0});
  CHECK(m.cross_collision_rate == doctest::Approx(1.0 / 3.0));
  CHECK(m.mode_miss_rate == std::vector<double>{0.5, 0.5, 0.5});
  CHECK(m.consistent_min_joint_mr == doctest::Approx(0.5));
  CHECK(m.mode_ego_collision == std::vector<std::uint8_t>{0, 0, 0});
  CHECK(*m.ego_collision == 0.0);

  // Agent 1 driven onto the ego's ground truth in every mode: EgoCollisionRate 1; in two of three modes: 0.
  Prediction q = ground_truth_prediction(s, all_agents(s), 3);
  for (Index k = 0; k < 3; ++k) shift_mode(q, k, 1, 0.0, -4.0 + 0.5 * static_cast<double>(k));
  m = evaluate_interaction_case(s, q, InteractionVariant::Official);
  CHECK(m.mode_ego_collision == std::vector<std::uint8_t>{1, 1, 1});
  CHECK(*m.ego_collision == 1.0);
  CHECK(m.cross_collision_rate == 0.0);  // the ego's own prediction is never used
  shift_mode(q, 2, 1, 0.0, 3.0);
  m = evaluate_interaction_case(s, q, InteractionVariant::Official);
  CHECK(m.mode_ego_collision == std::vector<std::uint8_t>{1, 1, 0});
  CHECK(*m.ego_collision == 0.0);

  // The ego's own prediction overlapping agent 1 counts in the Fjmp variant (all vehicles), not in the official.
  Prediction r = ground_truth_prediction(s, all_agents(s), 2);
  shift_mode(r, 1, 0, 0.0, 3.5);
  CHECK(evaluate_interaction_case(s, r, InteractionVariant::Official).cross_collision_rate == 0.0);
  CHECK(evaluate_interaction_case(s, r, InteractionVariant::Fjmp).cross_collision_rate == doctest::Approx(0.5));

  // Every mode colliding: Consistent-minJointMR is 1.
  Prediction all = ground_truth_prediction(s, all_agents(s), 2);
  shift_mode(all, 0, 1, 0.0, 3.0);
  shift_mode(all, 1, 1, 0.0, 3.0);
  CHECK(evaluate_interaction_case(s, all, InteractionVariant::Official).consistent_min_joint_mr == 1.0);
}

TEST_CASE("the Fjmp variant pools ADE over valid steps and evaluates vehicles seen at the present and the end") {
  const TimeSplit split = TimeSplit::interaction();
  Scenario s = make_scenario("3", {straight_agent("1", 0, 0, 10, 0, split), straight_agent("2", 0, 10, 5, 0, split),
                                   straight_agent("P1", 0, 20, 1, 0, split, 0, 0, AgentType::PedestrianOrBicycle),
                                   straight_agent("4", 0, 30, 5, 0, split)});
  for (Index step = 10; step < 30; ++step) s.agents[1].valid[static_cast<std::size_t>(step)] = 0;  // 10 of 30 kept
  s.agents[3].valid[39] = 0;                                                  // not seen at the end
  CHECK(interaction_evaluated_agents(s, InteractionVariant::Fjmp) == std::vector<Index>{0, 1});
  Prediction p = ground_truth_prediction(s, all_agents(s), 1);
  shift_mode(p, 0, 0, 1.0, 0.0);  // 30 errors of 1
  shift_mode(p, 0, 1, 0.0, 2.0);  // 10 valid errors of 2
  const InteractionCaseMetrics m = evaluate_interaction_case(s, p, InteractionVariant::Fjmp);
  CHECK(m.min_joint_ade == doctest::Approx((30 * 1.0 + 10 * 2.0) / 40.0));
  CHECK(m.min_joint_fde == doctest::Approx(1.5));
  CHECK(m.min_joint_mr == doctest::Approx(0.5));  // agent 2: lateral 2 m
  CHECK_FALSE(m.ego_collision.has_value());
}

TEST_CASE("official metrics reject missing targets and incomplete ground truth") {
  Scenario s = three_cars();
  Prediction p = ground_truth_prediction(s, {0, 1}, 1);
  CHECK_THROWS_WITH_AS(evaluate_interaction_case(s, p, InteractionVariant::Official),
                       "case '7': the prediction has no trajectory for agent '2'", Error);
  s.agents[2].valid[20] = 0;
  p = ground_truth_prediction(s, all_agents(s), 1);
  CHECK_THROWS_WITH_AS(evaluate_interaction_case(s, p, InteractionVariant::Official),
                       doctest::Contains("target agent '2' has no ground truth at step 20"), Error);
  // Without roles the ground truth decides: the cars with ground truth at the present and every future step.
  for (Agent& a : s.agents) a.roles = {};
  CHECK(interaction_evaluated_agents(s, InteractionVariant::Official) == std::vector<Index>{0, 1});
  // Only the ego is a target: nothing to evaluate, and the case cannot pass for a perfect score.
  for (Agent& a : s.agents) a.roles.to_predict = a.roles.is_ego = &a == &s.agents[0];
  const InteractionCaseMetrics none = evaluate_interaction_case(s, p, InteractionVariant::Official);
  CHECK(none.num_agents == 0);
  CHECK(std::isnan(none.min_joint_fde));
  const InteractionSummary sum = summarize_interaction({none}, InteractionVariant::Official);
  CHECK(sum.num_cases == 0);
  CHECK(sum.num_cases_not_scored == 1);
  Prediction wrong = ground_truth_prediction(s, all_agents(s), 1);
  wrong.probabilities[0] = 0.5;
  CHECK_THROWS_WITH_AS(evaluate_interaction_case(s, wrong, InteractionVariant::Fjmp),
                       doctest::Contains("probabilities sum to 0.5"), Error);
}

namespace {

// Brute-force oracle, written from the definitions: explicit circle lists and rotation matrices.
struct Oracle {
  double ade, fde, mr, ccr, cmr;
  std::optional<double> ego;
};

std::vector<Eigen::Vector2d> oracle_circles(double x, double y, double yaw, double l, double w) {
  const Eigen::Vector2d c(x, y), h(std::cos(yaw), std::sin(yaw));
  const double d = (l - w) / 2;
  std::vector<Eigen::Vector2d> out;
  if (l < 4) return {c - d * h, c + d * h};
  if (l < 8) return {c, c - d * h, c + d * h};
  return {c, c - d * h, c + d * h, c - d / 2 * h, c + d / 2 * h};
}

bool oracle_collide(const std::vector<Eigen::Vector2d>& a, double wa, const std::vector<Eigen::Vector2d>& b, double wb) {
  for (const auto& p : a)
    for (const auto& q : b)
      if ((p - q).norm() < (wa + wb) / std::sqrt(3.8)) return true;
  return false;
}

Oracle oracle(const Scenario& s, const Prediction& p) {
  std::vector<Index> targets;
  Index ego = -1;
  for (Index a = 0; a < s.num_agents(); ++a) {
    if (s.agents[static_cast<std::size_t>(a)].roles.is_ego) ego = a;
    else if (s.agents[static_cast<std::size_t>(a)].roles.to_predict) targets.push_back(a);
  }
  const auto N = static_cast<double>(targets.size());
  std::vector<double> ade, fde, mr;
  std::vector<bool> cross, egoc;
  for (Index k = 0; k < p.num_modes; ++k) {
    double se = 0, fe = 0, miss = 0;
    bool cc = false, ec = false;
    for (Index a : targets) {
      const Agent& g = s.agents[static_cast<std::size_t>(a)];
      for (Index t = 0; t < 30; ++t) {
        const Eigen::Vector2d e(p.x(k, p.slot_of(a), t) - g.at(10 + t).x, p.y(k, p.slot_of(a), t) - g.at(10 + t).y);
        se += e.norm();
        if (t == 29) {
          fe += e.norm();
          const double psi = g.at(39).yaw;
          Eigen::Matrix2d R;
          R << std::cos(psi), -std::sin(psi), std::sin(psi), std::cos(psi);
          const Eigen::RowVector2d rot = e.transpose() * R;
          const double v = std::hypot(g.at(39).vx, g.at(39).vy);
          const double thr = v < 1.4 ? 1.0 : (v > 11 ? 2.0 : 1 + (v - 1.4) / 9.6);
          if (std::abs(rot[1]) > 1.0 || std::abs(rot[0]) > thr) miss += 1;
        }
      }
    }
    for (Index t = 0; t < 30; ++t) {
      for (std::size_t i = 0; i < targets.size(); ++i) {
        const Index ai = targets[i], si = p.slot_of(ai);
        const AgentState& bi = s.agents[static_cast<std::size_t>(ai)].at(9);
        const auto ci = oracle_circles(p.x(k, si, t), p.y(k, si, t), p.yaw[p.row(k, si, t)], bi.length, bi.width);
        for (std::size_t j = 0; j < i; ++j) {
          const Index aj = targets[j], sj = p.slot_of(aj);
          const AgentState& bj = s.agents[static_cast<std::size_t>(aj)].at(9);
          if (oracle_collide(ci, bi.width,
                             oracle_circles(p.x(k, sj, t), p.y(k, sj, t), p.yaw[p.row(k, sj, t)], bj.length, bj.width),
                             bj.width))
            cc = true;
        }
        const AgentState& ge = s.agents[static_cast<std::size_t>(ego)].at(10 + t);
        if (oracle_collide(ci, bi.width, oracle_circles(ge.x, ge.y, ge.yaw, ge.length, ge.width), ge.width)) ec = true;
      }
    }
    ade.push_back(se / (30 * N));
    fde.push_back(fe / N);
    mr.push_back(miss / N);
    cross.push_back(cc);
    egoc.push_back(ec);
  }
  Oracle o;
  o.ade = *std::min_element(ade.begin(), ade.end());
  o.fde = *std::min_element(fde.begin(), fde.end());
  o.mr = *std::min_element(mr.begin(), mr.end());
  o.ccr = static_cast<double>(std::count(cross.begin(), cross.end(), true)) / static_cast<double>(p.num_modes);
  o.cmr = 1.0;
  for (std::size_t k = 0; k < cross.size(); ++k)
    if (!cross[k]) o.cmr = std::min(o.cmr, mr[k]);
  o.ego = std::all_of(egoc.begin(), egoc.end(), [](bool b) { return b; }) ? 1.0 : 0.0;
  return o;
}

}  // namespace

TEST_CASE("random cases agree with a brute-force re-implementation") {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> pos(-6, 6), vel(-8, 8), len(3, 12), wid(1.5, 2.6), noise(-0.5, 0.5), yaw(-3.2, 3.2);
  std::uniform_int_distribution<int> count(2, 5);
  Index collisions_seen = 0, ego_hits_seen = 0;
  double mr_sum = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const TimeSplit split = TimeSplit::interaction();
    std::vector<Agent> agents;
    const int n = count(rng) + 1;
    for (int i = 0; i < n; ++i) {
      const double l = len(rng);
      agents.push_back(straight_agent(std::to_string(i), pos(rng), pos(rng), vel(rng), vel(rng), split, l,
                                      std::min(wid(rng), l - 0.1)));
      agents.back().roles.to_predict = true;
    }
    agents[0].roles.is_ego = true;
    const Scenario s = make_scenario(std::to_string(trial), std::move(agents));
    Prediction p = ground_truth_prediction(s, all_agents(s), 6);
    p.yaw.resize(p.positions.rows());
    for (Index k = 0; k < 6; ++k)
      for (Index a = 0; a < s.num_agents(); ++a) {
        const double drift_x = noise(rng) * 0.2, drift_y = noise(rng) * 0.2;
        for (Index t = 0; t < 30; ++t) {
          p.positions(p.row(k, a, t), 0) += drift_x * static_cast<double>(t) + noise(rng);
          p.positions(p.row(k, a, t), 1) += drift_y * static_cast<double>(t) + noise(rng);
          p.yaw[p.row(k, a, t)] = yaw(rng);
        }
      }
    std::vector<double> w(6);
    for (double& x : w) x = 0.1 + std::abs(noise(rng));
    const double total = std::accumulate(w.begin(), w.end(), 0.0);
    for (Index k = 0; k < 6; ++k) p.probabilities[k] = w[static_cast<std::size_t>(k)] / total;

    const InteractionCaseMetrics m = evaluate_interaction_case(s, p, InteractionVariant::Official);
    const Oracle o = oracle(s, p);
    CHECK(m.min_joint_ade == doctest::Approx(o.ade).epsilon(1e-12));
    CHECK(m.min_joint_fde == doctest::Approx(o.fde).epsilon(1e-12));
    CHECK(m.min_joint_mr == o.mr);
    CHECK(m.cross_collision_rate == o.ccr);
    CHECK(m.consistent_min_joint_mr == o.cmr);
    CHECK(*m.ego_collision == *o.ego);
    collisions_seen += m.cross_collision_rate > 0;
    ego_hits_seen += *m.ego_collision > 0;
    mr_sum += m.min_joint_mr;
  }
  // The generator must exercise both outcomes of every rule.
  CHECK(collisions_seen > 10);
  CHECK(collisions_seen < 190);
  CHECK(ego_hits_seen > 0);
  CHECK(mr_sum > 0);
}

TEST_CASE("summaries average over cases; the ego rate only over cases with an ego") {
  InteractionCaseMetrics a, b;
  a.min_joint_ade = 1.0;
  a.min_joint_fde = 2.0;
  a.ego_collision = 1.0;
  a.num_agents = 3;
  b.min_joint_ade = 3.0;
  b.min_joint_fde = 4.0;
  b.min_joint_mr = 0.5;
  b.num_agents = 2;
  const InteractionSummary s = summarize_interaction({a, b}, InteractionVariant::Official);
  CHECK(s.num_cases == 2);
  CHECK(s.num_agents == 5);
  CHECK(s.min_joint_ade == 2.0);
  CHECK(s.min_joint_fde == 3.0);
  CHECK(s.min_joint_mr == 0.25);
  CHECK(s.num_cases_with_ego == 1);
  CHECK(s.ego_collision_rate == 1.0);
}
