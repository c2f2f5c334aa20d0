#pragma once
/// \file
/// INTERACTION multi-agent metrics of one case (minJointADE, minJointFDE, minJointMR, CrossCollisionRate,
/// EgoCollisionRate, Consistent-minJointMR) and their mean over cases, in two variants:
/// - Official (INTERPRET challenge): the track_to_predict agents minus the interesting agent (ego), all T steps
///   of ground truth required; the ego's ground truth is checked against the others' predictions.
/// - Fjmp (FJMP's calc_metrics): every vehicle valid at the present and at the last step, ADE pooled over the
///   valid (agent, step) pairs, collisions over all evaluated vehicles, no ego metric.
/// Definitions and constants: docs/metrics.md. Errors in metres, rates in [0, 1]. Pure functions, thread safe.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "dyngraph/forecast/metrics/collision.hpp"
#include "dyngraph/forecast/metrics/displacement.hpp"
#include "dyngraph/forecast/metrics/miss.hpp"
#include "dyngraph/forecast/metrics/yaw_from_positions.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"

namespace dyngraph::forecast {

enum class InteractionVariant { Official, Fjmp };

inline std::string_view to_string(InteractionVariant v) { return v == InteractionVariant::Official ? "official" : "fjmp"; }

/// The scenario agents a variant evaluates, in scenario order; the ground truth alone decides them (a submission
/// never does). Official: the to_predict agents minus the ego; for ground truth without roles (train/val CSVs)
/// every vehicle with ground truth at the present and every future step, as the challenge's targets are
/// guaranteed fully observed. Fjmp: the vehicles valid at the present and the last step (only the to_predict
/// ones when the case has roles). The result may be empty: such a case is not scored.
DYNGRAPH_DECL std::vector<Index> interaction_evaluated_agents(const Scenario& gt, InteractionVariant variant)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index present = gt.split.present_step(), last = gt.num_steps() - 1;
  bool has_roles = false;
  for (const Agent& a : gt.agents) has_roles = has_roles || a.roles.to_predict;
  auto valid_throughout = [&](const Agent& a, Index from, Index to) {
    for (Index s = from; s <= to; ++s)
      if (!a.is_valid(s)) return false;
    return true;
  };
  std::vector<Index> out;
  for (Index a = 0; a < gt.num_agents(); ++a) {
    const Agent& agent = gt.agents[static_cast<std::size_t>(a)];
    bool evaluated = false;
    if (variant == InteractionVariant::Official)
      evaluated = has_roles ? agent.roles.to_predict && !agent.roles.is_ego
                            : is_vehicle(agent.type) && valid_throughout(agent, present, last);
    else
      evaluated = (!has_roles || agent.roles.to_predict) && is_vehicle(agent.type) && agent.is_valid(present) &&
                  agent.is_valid(last);
    if (evaluated) out.push_back(a);
  }
  return out;
}
#else
;
#endif

/// Metrics of one case. Per-mode arrays have K entries; the case values are minima over modes (taken
/// independently per metric, as both anchors do).
struct InteractionCaseMetrics {
  std::string case_id;
  Index num_agents = 0;  ///< N evaluated agents; 0: the case is not scored (its values are NaN, arrays empty)
  Index num_modes = 0;   ///< K
  Index best_mode = 0;   ///< argmin_k of mode_fde (first on ties)
  double min_joint_ade = 0, min_joint_fde = 0, min_joint_mr = 0;
  double cross_collision_rate = 0;     ///< modes with a collision among the evaluated agents / K
  std::optional<double> ego_collision; ///< 1 if every mode collides with the ego's ground truth, else 0; empty
                                       ///< without an ego or in the Fjmp variant
  double consistent_min_joint_mr = 0;  ///< min MR over collision-free modes; 1 if every mode collides
  std::vector<double> mode_ade, mode_fde, mode_miss_rate;
  std::vector<std::uint8_t> mode_cross_collision, mode_ego_collision;
};

namespace detail {

/// Footprint of an agent for the collision model from its present-step box (length/width constant per track
/// in INTERACTION); nullopt for agents without a box.
inline std::optional<VehiclePose> footprint_at_present(const Scenario& gt, Index agent) {
  const Agent& a = gt.agents[static_cast<std::size_t>(agent)];
  const AgentState& s = a.at(gt.split.present_step());
  if (!a.is_valid(gt.split.present_step()) || !(s.length > 0) || !(s.width > 0)) return std::nullopt;
  VehiclePose p;
  p.length = s.length;
  p.width = s.width;
  return p;
}

/// Yaw of a ground-truth state: the box yaw, or the velocity direction for agents without a yaw.
inline double state_yaw(const AgentState& s) { return std::isnan(s.yaw) ? std::atan2(s.vy, s.vx) : s.yaw; }

}  // namespace detail

/// The result for a case without evaluated agents: every value NaN, so it cannot pass for a perfect score.
DYNGRAPH_DECL InteractionCaseMetrics unscored_interaction_case(std::string case_id, Index num_modes)
#if DYNGRAPH_FUNCTION_BODIES
{
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  InteractionCaseMetrics m;
  m.case_id = std::move(case_id);
  m.num_modes = num_modes;
  m.min_joint_ade = m.min_joint_fde = m.min_joint_mr = nan;
  m.cross_collision_rate = m.consistent_min_joint_mr = nan;
  return m;
}
#else
;
#endif

/// Evaluates one case. `pred` must be valid for `gt` (Prediction::validate) and contain every evaluated agent;
/// extra agents (the ego, non-targets) are ignored. A case without evaluated agents gives
/// unscored_interaction_case (num_agents 0). Predicted yaw comes from `pred.yaw`, or from the heuristic of
/// yaw_from_positions.hpp when the prediction has none. Throws dyngraph::Error naming the case and agent when
/// an agent is missing or, in the official variant, lacks ground truth at some future step.
DYNGRAPH_DECL InteractionCaseMetrics evaluate_interaction_case(const Scenario& gt, const Prediction& pred,
                                                        InteractionVariant variant)
#if DYNGRAPH_FUNCTION_BODIES
{
  pred.validate(&gt);
  const std::vector<Index> agents = interaction_evaluated_agents(gt, variant);
  const Index N = static_cast<Index>(agents.size()), K = pred.num_modes, T = pred.num_steps;
  const Index first = gt.split.present_step() + 1;
  if (N == 0) return unscored_interaction_case(gt.id, K);
  InteractionCaseMetrics m;
  m.case_id = gt.id;
  m.num_agents = N;
  m.num_modes = K;

  std::vector<Index> slots(static_cast<std::size_t>(N));
  for (Index n = 0; n < N; ++n) {
    const Agent& agent = gt.agents[static_cast<std::size_t>(agents[static_cast<std::size_t>(n)])];
    slots[static_cast<std::size_t>(n)] = pred.slot_of(agents[static_cast<std::size_t>(n)]);
    if (slots[static_cast<std::size_t>(n)] < 0)
      dyngraph::detail::throw_message<Error>(
          {"case '", gt.id, "': the prediction has no trajectory for agent '", agent.id, "'"});
    if (variant == InteractionVariant::Official)
      for (Index t = 0; t < T; ++t)
        if (!agent.is_valid(first + t))
          dyngraph::detail::throw_message<Error>({"case '", gt.id, "': target agent '", agent.id,
                                                  "' has no ground truth at step ", first + t,
                                                  "; the official metrics need all ", T, " future steps"});
  }

  m.mode_ade.assign(static_cast<std::size_t>(K), 0.0);
  m.mode_fde.assign(static_cast<std::size_t>(K), 0.0);
  m.mode_miss_rate.assign(static_cast<std::size_t>(K), 0.0);
  m.mode_cross_collision.assign(static_cast<std::size_t>(K), 0);
  m.mode_ego_collision.assign(static_cast<std::size_t>(K), 0);
  const Index last = gt.num_steps() - 1;
  for (Index k = 0; k < K; ++k) {
    double ade_sum = 0, fde_sum = 0;
    Index ade_count = 0, misses = 0;
    for (Index n = 0; n < N; ++n) {
      const Agent& agent = gt.agents[static_cast<std::size_t>(agents[static_cast<std::size_t>(n)])];
      const Index slot = slots[static_cast<std::size_t>(n)];
      const Displacement d = displacement(agent, pred, k, slot, first);
      ade_sum += d.sum;
      ade_count += d.valid_steps;
      fde_sum += d.final;
      const AgentState& g = agent.at(last);
      if (interaction_miss(pred.x(k, slot, T - 1), pred.y(k, slot, T - 1), g.x, g.y, detail::state_yaw(g),
                           std::hypot(g.vx, g.vy)))
        ++misses;
    }
    m.mode_ade[static_cast<std::size_t>(k)] = ade_count > 0 ? ade_sum / static_cast<double>(ade_count) : 0.0;
    m.mode_fde[static_cast<std::size_t>(k)] = N > 0 ? fde_sum / static_cast<double>(N) : 0.0;
    m.mode_miss_rate[static_cast<std::size_t>(k)] = N > 0 ? static_cast<double>(misses) / static_cast<double>(N) : 0.0;
  }

  // Collisions: predicted boxes of the evaluated vehicles, yaw given or derived from the positions.
  Prediction with_yaw;
  const Prediction* yawed = &pred;
  if (!pred.has_yaw()) {
    with_yaw = pred;
    fill_yaw_from_positions(with_yaw, gt);
    yawed = &with_yaw;
  }
  std::vector<Index> boxed;  // indices into `agents` of the evaluated agents with a box
  std::vector<VehiclePose> shapes;
  for (Index n = 0; n < N; ++n)
    if (auto f = detail::footprint_at_present(gt, agents[static_cast<std::size_t>(n)])) {
      boxed.push_back(n);
      shapes.push_back(*f);
    }
  const Agent* ego = nullptr;
  std::optional<VehiclePose> ego_shape;
  if (variant == InteractionVariant::Official)
    for (Index a = 0; a < gt.num_agents(); ++a)
      if (gt.agents[static_cast<std::size_t>(a)].roles.is_ego) {
        ego = &gt.agents[static_cast<std::size_t>(a)];
        ego_shape = detail::footprint_at_present(gt, a);
        break;
      }
  auto pose_of = [&](std::size_t b, Index k, Index t) {
    VehiclePose p = shapes[b];
    const Index slot = slots[static_cast<std::size_t>(boxed[b])];
    const Index r = yawed->row(k, slot, t);
    p.x = yawed->positions(r, 0);
    p.y = yawed->positions(r, 1);
    p.yaw = yawed->yaw[r];
    return p;
  };
  for (Index k = 0; k < K; ++k) {
    bool cross = false, with_ego = false;
    for (Index t = 0; t < T && !(cross && (with_ego || !ego_shape)); ++t) {
      for (std::size_t i = 0; i < boxed.size() && !cross; ++i)
        for (std::size_t j = i + 1; j < boxed.size() && !cross; ++j)
          cross = vehicles_collide(pose_of(i, k, t), pose_of(j, k, t));
      if (ego_shape && !with_ego && ego->is_valid(first + t)) {
        const AgentState& s = ego->at(first + t);
        VehiclePose e = *ego_shape;
        e.x = s.x;
        e.y = s.y;
        e.yaw = detail::state_yaw(s);
        for (std::size_t i = 0; i < boxed.size() && !with_ego; ++i) with_ego = vehicles_collide(e, pose_of(i, k, t));
      }
    }
    m.mode_cross_collision[static_cast<std::size_t>(k)] = cross ? 1 : 0;
    m.mode_ego_collision[static_cast<std::size_t>(k)] = with_ego ? 1 : 0;
  }

  m.best_mode = static_cast<Index>(std::min_element(m.mode_fde.begin(), m.mode_fde.end()) - m.mode_fde.begin());
  m.min_joint_ade = *std::min_element(m.mode_ade.begin(), m.mode_ade.end());
  m.min_joint_fde = m.mode_fde[static_cast<std::size_t>(m.best_mode)];
  m.min_joint_mr = *std::min_element(m.mode_miss_rate.begin(), m.mode_miss_rate.end());
  Index colliding = 0, ego_colliding = 0;
  m.consistent_min_joint_mr = 1.0;
  for (Index k = 0; k < K; ++k) {
    colliding += m.mode_cross_collision[static_cast<std::size_t>(k)];
    ego_colliding += m.mode_ego_collision[static_cast<std::size_t>(k)];
    if (!m.mode_cross_collision[static_cast<std::size_t>(k)])
      m.consistent_min_joint_mr = std::min(m.consistent_min_joint_mr, m.mode_miss_rate[static_cast<std::size_t>(k)]);
  }
  m.cross_collision_rate = static_cast<double>(colliding) / static_cast<double>(K);
  if (ego_shape) m.ego_collision = ego_colliding == K ? 1.0 : 0.0;
  return m;
}
#else
;
#endif

/// Means over the scored cases (each weighs 1, as on the leaderboard); cases without evaluated agents are counted
/// in num_cases_not_scored. EgoCollisionRate is the mean over the cases that have an ego (num_cases_with_ego of
/// them; 0 if none).
struct InteractionSummary {
  InteractionVariant variant = InteractionVariant::Official;
  Index num_cases = 0;            ///< scored cases (the means are over these)
  Index num_cases_not_scored = 0; ///< cases without an evaluated agent, left out of every mean
  Index num_agents = 0, num_cases_with_ego = 0;
  double min_joint_ade = 0, min_joint_fde = 0, min_joint_mr = 0;
  double cross_collision_rate = 0, ego_collision_rate = 0, consistent_min_joint_mr = 0;
};

DYNGRAPH_DECL InteractionSummary summarize_interaction(const std::vector<InteractionCaseMetrics>& cases,
                                                InteractionVariant variant)
#if DYNGRAPH_FUNCTION_BODIES
{
  InteractionSummary s;
  s.variant = variant;
  for (const InteractionCaseMetrics& c : cases) {
    if (c.num_agents == 0) {
      ++s.num_cases_not_scored;
      continue;
    }
    ++s.num_cases;
    s.num_agents += c.num_agents;
    s.min_joint_ade += c.min_joint_ade;
    s.min_joint_fde += c.min_joint_fde;
    s.min_joint_mr += c.min_joint_mr;
    s.cross_collision_rate += c.cross_collision_rate;
    s.consistent_min_joint_mr += c.consistent_min_joint_mr;
    if (c.ego_collision) {
      ++s.num_cases_with_ego;
      s.ego_collision_rate += *c.ego_collision;
    }
  }
  if (s.num_cases > 0) {
    const double n = static_cast<double>(s.num_cases);
    s.min_joint_ade /= n;
    s.min_joint_fde /= n;
    s.min_joint_mr /= n;
    s.cross_collision_rate /= n;
    s.consistent_min_joint_mr /= n;
  }
  if (s.num_cases_with_ego > 0) s.ego_collision_rate /= static_cast<double>(s.num_cases_with_ego);
  return s;
}
#else
;
#endif

}  // namespace dyngraph::forecast
