// Argoverse 2 multi-world metrics: a hand-computed scenario (best world by mean FDE, Brier, K = 1, miss and
// collision counts), probability checks, and random cases against a brute-force re-implementation.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>

#include "dyngraph/forecast/metrics.hpp"
#include "metrics/scenario_builders.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;
using dyngraph::testing::all_agents;
using dyngraph::testing::ground_truth_prediction;
using dyngraph::testing::make_scenario;
using dyngraph::testing::straight_agent;

namespace {

// Two scored actors ("focal" and "s") and one unscored ("u"), 60 future steps.
Scenario av2_scene() {
  const TimeSplit split = TimeSplit::argoverse2();
  Scenario s = make_scenario("av2-a", {straight_agent("focal", 0, 0, 5, 0, split, 4, 2, AgentType::Vehicle),
                                       straight_agent("s", 0, 10, 5, 0, split, 4, 2, AgentType::Vehicle),
                                       straight_agent("u", 0, 30, 5, 0, split, 4, 2, AgentType::Vehicle)},
                            split);
  s.agents[0].roles.category = TrackCategory::Focal;
  s.agents[1].roles.category = TrackCategory::Scored;
  return s;
}

void shift_final(Prediction& p, Index k, Index slot, double dx) {
  // A ramp: 0 at the first step, dx at the last; ADE = dx * mean(t / 59) = dx / 2.
  for (Index t = 0; t < p.num_steps; ++t)
    p.positions(p.row(k, slot, t), 0) += dx * static_cast<double>(t) / static_cast<double>(p.num_steps - 1);
}

}  // namespace

TEST_CASE("AV2 hand-computed scenario") {
  const Scenario s = av2_scene();
  Prediction p = ground_truth_prediction(s, all_agents(s), 2);
  // World 0: FDE 1 and 3 (mean 2). World 1: FDE 2.5 and 0 (mean 1.25), so world 1 is best although world 0 is
  // more probable.
  shift_final(p, 0, 0, 1.0);
  shift_final(p, 0, 1, 3.0);
  shift_final(p, 1, 0, 2.5);
  p.probabilities << 0.7, 0.3;
  // In world 1 the unscored actor passes 0.9 m from actor "s" at the last step only.
  p.positions(p.row(1, 2, 59), 1) = p.y(1, 1, 59) + 0.9;
  p.positions(p.row(1, 2, 59), 0) = p.x(1, 1, 59);
  const Av2CaseMetrics m = evaluate_av2_case(s, p);
  CHECK(m.num_scored == 2);
  CHECK(m.best_world == 1);
  CHECK(m.top_world == 0);
  CHECK(m.world_fde[0] == doctest::Approx(2.0));
  CHECK(m.world_fde[1] == doctest::Approx(1.25));
  CHECK(m.min_jfde == doctest::Approx(1.25));
  CHECK(m.min_jade == doctest::Approx(0.625));
  CHECK(m.brier_min_jfde == doctest::Approx(1.25 + 0.49));
  CHECK(m.jfde_top1 == doctest::Approx(2.0));
  CHECK(m.jade_top1 == doctest::Approx(1.0));
  CHECK(m.misses == 1);      // 2.5 > 2 in the best world
  CHECK(m.collisions == 1);  // "s" (0.9 m from "u"); "focal" is 10 m away
  Av2Options independent;
  independent.ade_in_best_fde_world = false;
  // World 0 ADE = (0.5 + 1.5) / 2 = 1; world 1 = 1.25 / 2 = 0.625; the independent minimum is the same here.
  CHECK(evaluate_av2_case(s, p, independent).min_jade == doctest::Approx(0.625));

  const Av2Summary sum = summarize_av2({m, m});
  CHECK(sum.num_scored == 4);
  CHECK(sum.actor_mr == 0.5);
  CHECK(sum.actor_cr == 0.5);
  CHECK(sum.min_jfde == doctest::Approx(1.25));
  CHECK(sum.jfde_top1 == doctest::Approx(2.0));
}

TEST_CASE("AV2: a miss needs more than 2 m, a collision less than 1 m") {
  const Scenario s = av2_scene();
  Prediction p = ground_truth_prediction(s, all_agents(s), 1);
  shift_final(p, 0, 0, 2.0);
  p.positions(p.row(0, 2, 10), 0) = p.x(0, 1, 10);
  p.positions(p.row(0, 2, 10), 1) = p.y(0, 1, 10) + 1.0;
  const Av2CaseMetrics m = evaluate_av2_case(s, p);
  CHECK(m.misses == 0);
  CHECK(m.collisions == 0);
  CHECK(m.brier_min_jfde == doctest::Approx(m.min_jfde));  // p = 1
}

TEST_CASE("AV2 probabilities are checked and normalised") {
  const Scenario s = av2_scene();
  Prediction p = ground_truth_prediction(s, all_agents(s), 2);
  shift_final(p, 1, 0, 1.0);
  p.probabilities << 2.0, 6.0;
  const Av2CaseMetrics m = evaluate_av2_case(s, p);
  CHECK(m.probabilities[0] == doctest::Approx(0.25));
  CHECK(m.top_world == 1);
  CHECK(m.jfde_top1 == doctest::Approx(0.5));
  CHECK(m.brier_min_jfde == doctest::Approx(0.75 * 0.75));
  Av2Options strict;
  strict.normalise_probabilities = false;
  // The messages print the values as std::to_string does ("%f").
  CHECK_THROWS_WITH_AS(evaluate_av2_case(s, p, strict),
                       "scenario 'av2-a': world probabilities sum to 8.000000, expected 1", Error);
  const Eigen::VectorXd normalised = checked_probabilities(p.probabilities, s.id, true);
  CHECK((normalised.size() == 2 && normalised[0] == 0.25 && normalised[1] == 0.75));  // 2 / 8 and 6 / 8, exact
  p.probabilities << -0.1, 1.1;
  CHECK_THROWS_WITH_AS(evaluate_av2_case(s, p),
                       "scenario 'av2-a': world 0 has probability -0.100000, expected a finite value >= 0", Error);
  p.probabilities << 0.5, -1e22;  // exact in binary, so "%f" prints it digit for digit
  CHECK_THROWS_WITH_AS(evaluate_av2_case(s, p),
                       "scenario 'av2-a': world 1 has probability -10000000000000000000000.000000, expected a finite "
                       "value >= 0",
                       Error);
  p.probabilities << 0.0, 0.0;
  CHECK_THROWS_WITH_AS(evaluate_av2_case(s, p), "scenario 'av2-a': world probabilities sum to 0", Error);
}

TEST_CASE("AV2 rejects a scenario whose scored actor is not predicted") {
  const Scenario s = av2_scene();
  const Prediction p = ground_truth_prediction(s, {0, 2}, 1);
  CHECK_THROWS_WITH_AS(evaluate_av2_case(s, p), "scenario 'av2-a': no prediction for scored actor 's'", Error);
}

TEST_CASE("AV2 random cases agree with a brute-force re-implementation") {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> pos(-5, 5), vel(-6, 6), noise(-1, 1), prob(0.01, 1);
  Index collisions = 0, misses = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const TimeSplit split = TimeSplit::argoverse2();
    std::vector<Agent> agents;
    for (int i = 0; i < 4; ++i) {
      agents.push_back(straight_agent(std::to_string(i), pos(rng), pos(rng), vel(rng), vel(rng), split, 4, 2,
                                      AgentType::Vehicle));
      agents.back().roles.category = i < 3 ? TrackCategory::Scored : TrackCategory::Unscored;
    }
    const Scenario s = make_scenario("r" + std::to_string(trial), std::move(agents), split);
    Prediction p = ground_truth_prediction(s, all_agents(s), 6);
    for (Index r = 0; r < p.positions.rows(); ++r) p.positions.row(r) += Eigen::RowVector2d(noise(rng), noise(rng)) *
                                                                           (1.0 + static_cast<double>(r % 60) / 20.0);
    for (Index k = 0; k < 6; ++k) p.probabilities[k] = prob(rng);
    p.probabilities /= p.probabilities.sum();
    const Av2CaseMetrics m = evaluate_av2_case(s, p);

    // Oracle.
    std::vector<double> wf(6, 0), wa(6, 0);
    for (Index k = 0; k < 6; ++k)
      for (Index a = 0; a < 3; ++a) {
        for (Index t = 0; t < 60; ++t) {
          const double e = (p.positions.row(p.row(k, a, t)) -
                            Eigen::RowVector2d(s.agents[static_cast<std::size_t>(a)].at(50 + t).x,
                                               s.agents[static_cast<std::size_t>(a)].at(50 + t).y))
                               .norm();
          wa[static_cast<std::size_t>(k)] += e / 60 / 3;
          if (t == 59) wf[static_cast<std::size_t>(k)] += e / 3;
        }
      }
    const auto best = static_cast<Index>(std::min_element(wf.begin(), wf.end()) - wf.begin());
    Index top = 0;
    for (Index k = 0; k < 6; ++k)
      if (p.probabilities[k] > p.probabilities[top]) top = k;
    Index o_miss = 0, o_coll = 0;
    for (Index a = 0; a < 3; ++a) {
      const double e = (p.positions.row(p.row(best, a, 59)) -
                        Eigen::RowVector2d(s.agents[static_cast<std::size_t>(a)].at(109).x,
                                           s.agents[static_cast<std::size_t>(a)].at(109).y))
                           .norm();
      o_miss += e > 2.0;
      double closest = 1e9;
      for (Index b = 0; b < 4; ++b)
        for (Index t = 0; t < 60 && b != a; ++t)
          closest = std::min(closest, (p.positions.row(p.row(best, a, t)) - p.positions.row(p.row(best, b, t))).norm());
      o_coll += closest < 1.0;
    }
    CHECK(m.best_world == best);
    CHECK(m.min_jfde == doctest::Approx(wf[static_cast<std::size_t>(best)]).epsilon(1e-12));
    CHECK(m.min_jade == doctest::Approx(wa[static_cast<std::size_t>(best)]).epsilon(1e-12));
    CHECK(m.jfde_top1 == doctest::Approx(wf[static_cast<std::size_t>(top)]).epsilon(1e-12));
    CHECK(m.brier_min_jfde ==
          doctest::Approx(wf[static_cast<std::size_t>(best)] + (1 - p.probabilities[best]) * (1 - p.probabilities[best])));
    CHECK(m.misses == o_miss);
    CHECK(m.collisions == o_coll);
    collisions += o_coll;
    misses += o_miss;
  }
  CHECK(collisions > 0);
  CHECK(misses > 0);
}
