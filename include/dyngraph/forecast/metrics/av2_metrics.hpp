#pragma once
/// \file
/// Argoverse 2 multi-world metrics of one scenario (av2-api eval/metrics.py and the leaderboard rules of
/// av2-api issue #154): per world k, world_fde[k] / world_ade[k] = mean over scored actors of FDE / ADE; the best
/// world is argmin_k world_fde; minJFDE, minJADE, Brier-minJFDE, actorMR (final error > 2 m) and actorCR
/// (predicted centres of two actors closer than 1 m at one step, same world) are read in that world. K = 1
/// scores the most probable world only. Aggregation: minJ* and Brier means over scenarios, actorMR and actorCR
/// pooled over all scored actors. Errors in metres. Pure functions, thread safe.

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "dyngraph/forecast/metrics/displacement.hpp"
#include "dyngraph/forecast/metrics/miss.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// Argoverse 2 collision distance between predicted actor centres, metres.
inline constexpr double kAv2CollisionDistance = 1.0;

struct Av2Options {
  /// minJADE in the best-by-FDE world (leaderboard reading); false takes min_k world_ade independently.
  bool ade_in_best_fde_world = true;
  /// Normalise probabilities that do not sum to 1 (they must still be finite, >= 0, with a positive sum).
  bool normalise_probabilities = true;
};

/// Metrics of one scenario. Per-world arrays have K entries.
struct Av2CaseMetrics {
  std::string scenario_id;
  Index num_scored = 0;   ///< M scored actors (category Scored or Focal)
  Index num_modes = 0;    ///< K
  Index best_world = 0;   ///< argmin_k world_fde (first on ties)
  Index top_world = 0;    ///< argmax_k probability (first on ties): the K = 1 world
  std::vector<double> world_ade, world_fde;
  Eigen::VectorXd probabilities;  ///< after normalisation
  double min_jade = 0, min_jfde = 0, brier_min_jfde = 0;  ///< K worlds
  double jade_top1 = 0, jfde_top1 = 0;                      ///< K = 1
  Index misses = 0, collisions = 0;  ///< scored actors missing / colliding in the best world
};

/// Returns the probabilities normalised to sum 1. Throws dyngraph::Error if one is negative or not finite, or
/// if they do not sum to 1 within 1e-6 and normalisation is off, or if the sum is not positive.
DYNGRAPH_DECL Eigen::VectorXd checked_probabilities(const Eigen::VectorXd& p, const std::string& scenario_id,
                                             bool normalise)
#if DYNGRAPH_FUNCTION_BODIES
{
  // A coefficient loop and printf's "%f" (what std::to_string(double) prints) rather than an Eigen quotient
  // expression and std::to_string's formatting template, which nothing else in a typical including file uses.
  auto fixed = [](double v) {
    char buf[512];  // "%f" of the largest double is 317 characters
    std::snprintf(buf, sizeof buf, "%f", v);
    return std::string(buf);
  };
  double sum = 0;
  for (Index k = 0; k < p.size(); ++k) {
    if (!std::isfinite(p[k]) || p[k] < 0)
      throw Error("scenario '" + scenario_id + "': world " + std::to_string(k) + " has probability " + fixed(p[k]) +
                  ", expected a finite value >= 0");
    sum += p[k];
  }
  if (!(sum > 0)) throw Error("scenario '" + scenario_id + "': world probabilities sum to 0");
  if (std::abs(sum - 1.0) > 1e-6 && !normalise)
    throw Error("scenario '" + scenario_id + "': world probabilities sum to " + fixed(sum) + ", expected 1");
  Eigen::VectorXd normalised(p.size());
  for (Index k = 0; k < p.size(); ++k) normalised[k] = p[k] / sum;
  return normalised;
}
#else
;
#endif

/// The scenario agents scored by AV2 (category Scored or Focal), in scenario order.
inline std::vector<Index> av2_scored_agents(const Scenario& gt) {
  std::vector<Index> out;
  for (Index a = 0; a < gt.num_agents(); ++a)
    if (gt.agents[static_cast<std::size_t>(a)].roles.category >= TrackCategory::Scored) out.push_back(a);
  return out;
}

/// Evaluates one scenario. Every scored actor must be in `pred` and have ground truth at the last step (ADE
/// averages its valid future steps); other predicted actors count only as collision partners. Throws
/// dyngraph::Error naming the scenario and the actor otherwise.
DYNGRAPH_DECL Av2CaseMetrics evaluate_av2_case(const Scenario& gt, const Prediction& input, const Av2Options& options = {})
#if DYNGRAPH_FUNCTION_BODIES
{
  Prediction pred = input;
  pred.probabilities = checked_probabilities(input.probabilities, gt.id, options.normalise_probabilities);
  pred.validate(&gt);
  const std::vector<Index> scored = av2_scored_agents(gt);
  const Index M = static_cast<Index>(scored.size()), K = pred.num_modes, T = pred.num_steps;
  const Index first = gt.split.present_step() + 1, last = gt.num_steps() - 1;
  if (M == 0) throw Error("scenario '" + gt.id + "' has no scored actor (object_category 2 or 3)");
  std::vector<Index> slots;
  for (Index a : scored) {
    const Agent& agent = gt.agents[static_cast<std::size_t>(a)];
    if (pred.slot_of(a) < 0) throw Error("scenario '" + gt.id + "': no prediction for scored actor '" + agent.id + "'");
    if (!agent.is_valid(last))
      throw Error("scenario '" + gt.id + "': scored actor '" + agent.id + "' has no ground truth at the last step");
    slots.push_back(pred.slot_of(a));
  }

  Av2CaseMetrics m;
  m.scenario_id = gt.id;
  m.num_scored = M;
  m.num_modes = K;
  m.probabilities = pred.probabilities;
  m.world_ade.assign(static_cast<std::size_t>(K), 0.0);
  m.world_fde.assign(static_cast<std::size_t>(K), 0.0);
  std::vector<double> fde(static_cast<std::size_t>(M * K));
  for (Index k = 0; k < K; ++k)
    for (Index i = 0; i < M; ++i) {
      const Agent& agent = gt.agents[static_cast<std::size_t>(scored[static_cast<std::size_t>(i)])];
      const Index slot = slots[static_cast<std::size_t>(i)];
      const Displacement d = displacement(agent, pred, k, slot, first);
      fde[static_cast<std::size_t>(k * M + i)] = d.final;
      m.world_ade[static_cast<std::size_t>(k)] += d.sum / static_cast<double>(d.valid_steps) / static_cast<double>(M);
      m.world_fde[static_cast<std::size_t>(k)] += d.final / static_cast<double>(M);
    }
  m.best_world = static_cast<Index>(std::min_element(m.world_fde.begin(), m.world_fde.end()) - m.world_fde.begin());
  Index top = 0;
  for (Index k = 1; k < K; ++k)
    if (pred.probabilities[k] > pred.probabilities[top]) top = k;
  m.top_world = top;
  const std::size_t best = static_cast<std::size_t>(m.best_world);
  m.min_jfde = m.world_fde[best];
  m.min_jade = options.ade_in_best_fde_world ? m.world_ade[best]
                                             : *std::min_element(m.world_ade.begin(), m.world_ade.end());
  const double miss_p = 1.0 - pred.probabilities[m.best_world];
  m.brier_min_jfde = m.min_jfde + miss_p * miss_p;
  m.jade_top1 = m.world_ade[static_cast<std::size_t>(top)];
  m.jfde_top1 = m.world_fde[static_cast<std::size_t>(top)];

  const double collision_squared = kAv2CollisionDistance * kAv2CollisionDistance;
  for (Index i = 0; i < M; ++i) {
    if (fde[static_cast<std::size_t>(m.best_world * M + i)] > kAv2MissThreshold) ++m.misses;
    const Index si = slots[static_cast<std::size_t>(i)];
    bool hit = false;
    for (Index j = 0; j < pred.num_agents() && !hit; ++j) {
      if (j == si) continue;
      for (Index t = 0; t < T && !hit; ++t) {
        const double dx = pred.x(m.best_world, si, t) - pred.x(m.best_world, j, t);
        const double dy = pred.y(m.best_world, si, t) - pred.y(m.best_world, j, t);
        hit = dx * dx + dy * dy < collision_squared;
      }
    }
    if (hit) ++m.collisions;
  }
  return m;
}
#else
;
#endif

/// Aggregate over scenarios: minJADE/minJFDE/Brier-minJFDE means over scenarios (K worlds and K = 1),
/// actorMR and actorCR = misses / collisions over all scored actors.
struct Av2Summary {
  Index num_cases = 0, num_scored = 0;
  double min_jade = 0, min_jfde = 0, brier_min_jfde = 0;
  double jade_top1 = 0, jfde_top1 = 0;
  double actor_mr = 0, actor_cr = 0;
};

DYNGRAPH_DECL Av2Summary summarize_av2(const std::vector<Av2CaseMetrics>& cases)
#if DYNGRAPH_FUNCTION_BODIES
{
  Av2Summary s;
  s.num_cases = static_cast<Index>(cases.size());
  Index misses = 0, collisions = 0;
  for (const Av2CaseMetrics& c : cases) {
    s.num_scored += c.num_scored;
    s.min_jade += c.min_jade;
    s.min_jfde += c.min_jfde;
    s.brier_min_jfde += c.brier_min_jfde;
    s.jade_top1 += c.jade_top1;
    s.jfde_top1 += c.jfde_top1;
    misses += c.misses;
    collisions += c.collisions;
  }
  if (s.num_cases > 0) {
    const double n = static_cast<double>(s.num_cases);
    s.min_jade /= n;
    s.min_jfde /= n;
    s.brier_min_jfde /= n;
    s.jade_top1 /= n;
    s.jfde_top1 /= n;
  }
  if (s.num_scored > 0) {
    s.actor_mr = static_cast<double>(misses) / static_cast<double>(s.num_scored);
    s.actor_cr = static_cast<double>(collisions) / static_cast<double>(s.num_scored);
  }
  return s;
}
#else
;
#endif

}  // namespace dyngraph::forecast
