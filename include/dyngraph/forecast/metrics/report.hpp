#pragma once
/// \file
/// Metric results as JSON (nlohmann::json) and as a printed table. The JSON has `summary` (the aggregate) and
/// `cases` (one object per case with its per-mode arrays); docs/metrics.md lists the keys.

#include <nlohmann/json.hpp>

#include <cstdio>
#include <ostream>
#include <string>
#include <vector>

#include "dyngraph/forecast/metrics/av2_metrics.hpp"
#include "dyngraph/forecast/metrics/interaction_metrics.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast {

DYNGRAPH_DECL nlohmann::json to_json(const InteractionCaseMetrics& c)
#if DYNGRAPH_FUNCTION_BODIES
{
  nlohmann::json j;
  j["case_id"] = c.case_id;
  j["num_agents"] = c.num_agents;
  j["num_modes"] = c.num_modes;
  j["best_mode"] = c.best_mode;
  j["minJointADE"] = c.min_joint_ade;
  j["minJointFDE"] = c.min_joint_fde;
  j["minJointMR"] = c.min_joint_mr;
  j["CrossCollisionRate"] = c.cross_collision_rate;
  j["EgoCollisionRate"] = c.ego_collision ? nlohmann::json(*c.ego_collision) : nlohmann::json(nullptr);
  j["ConsistentMinJointMR"] = c.consistent_min_joint_mr;
  j["mode_ade"] = c.mode_ade;
  j["mode_fde"] = c.mode_fde;
  j["mode_miss_rate"] = c.mode_miss_rate;
  j["mode_cross_collision"] = c.mode_cross_collision;
  j["mode_ego_collision"] = c.mode_ego_collision;
  return j;
}
#else
;
#endif

DYNGRAPH_DECL nlohmann::json to_json(const InteractionSummary& s)
#if DYNGRAPH_FUNCTION_BODIES
{
  return {{"variant", std::string(to_string(s.variant))},
          {"num_cases", s.num_cases},
          {"num_cases_not_scored", s.num_cases_not_scored},
          {"num_agents", s.num_agents},
          {"num_cases_with_ego", s.num_cases_with_ego},
          {"minJointADE", s.min_joint_ade},
          {"minJointFDE", s.min_joint_fde},
          {"minJointMR", s.min_joint_mr},
          {"CrossCollisionRate", s.cross_collision_rate},
          {"EgoCollisionRate", s.ego_collision_rate},
          {"ConsistentMinJointMR", s.consistent_min_joint_mr}};
}
#else
;
#endif

DYNGRAPH_DECL nlohmann::json to_json(const Av2CaseMetrics& c)
#if DYNGRAPH_FUNCTION_BODIES
{
  nlohmann::json j;
  j["scenario_id"] = c.scenario_id;
  j["num_scored"] = c.num_scored;
  j["num_modes"] = c.num_modes;
  j["best_world"] = c.best_world;
  j["top_world"] = c.top_world;
  j["minJADE"] = c.min_jade;
  j["minJFDE"] = c.min_jfde;
  j["brier_minJFDE"] = c.brier_min_jfde;
  j["minJADE_k1"] = c.jade_top1;
  j["minJFDE_k1"] = c.jfde_top1;
  j["misses"] = c.misses;
  j["collisions"] = c.collisions;
  j["world_ade"] = c.world_ade;
  j["world_fde"] = c.world_fde;
  j["probabilities"] = std::vector<double>(c.probabilities.data(), c.probabilities.data() + c.probabilities.size());
  return j;
}
#else
;
#endif

inline nlohmann::json to_json(const Av2Summary& s) {
  return {{"num_cases", s.num_cases},         {"num_scored", s.num_scored},     {"minJADE", s.min_jade},
          {"minJFDE", s.min_jfde},            {"brier_minJFDE", s.brier_min_jfde}, {"minJADE_k1", s.jade_top1},
          {"minJFDE_k1", s.jfde_top1},        {"actorMR", s.actor_mr},          {"actorCR", s.actor_cr}};
}

/// `{"dataset": ..., "summary": ..., "cases": [...]}` for a list of case metrics.
template <class Case, class Summary>
nlohmann::json metrics_report_json(const std::string& dataset, const Summary& summary, const std::vector<Case>& cases) {
  nlohmann::json j;
  j["dataset"] = dataset;
  j["summary"] = to_json(summary);
  j["cases"] = nlohmann::json::array();
  for (const Case& c : cases) j["cases"].push_back(to_json(c));
  return j;
}

namespace detail {
inline void table_row(std::ostream& os, const std::string& name, double value) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", value);
  std::string left = "  " + name;
  if (left.size() < 26) left.resize(26, ' ');
  os << left << buf << "\n";
}
}  // namespace detail

/// Prints the aggregate as an aligned two-column table (6 decimals).
DYNGRAPH_DECL void print_table(std::ostream& os, const InteractionSummary& s)
#if DYNGRAPH_FUNCTION_BODIES
{
  os << "INTERACTION multi-agent (" << to_string(s.variant) << "): " << s.num_cases << " cases, " << s.num_agents
     << " evaluated agents";
  if (s.num_cases_not_scored > 0) os << " (" << s.num_cases_not_scored << " cases without evaluated agents, not scored)";
  os << "\n";
  detail::table_row(os, "minJointADE", s.min_joint_ade);
  detail::table_row(os, "minJointFDE", s.min_joint_fde);
  detail::table_row(os, "minJointMR", s.min_joint_mr);
  detail::table_row(os, "CrossCollisionRate", s.cross_collision_rate);
  if (s.num_cases_with_ego > 0) detail::table_row(os, "EgoCollisionRate", s.ego_collision_rate);
  detail::table_row(os, "Consistent-minJointMR", s.consistent_min_joint_mr);
}
#else
;
#endif

DYNGRAPH_DECL void print_table(std::ostream& os, const Av2Summary& s)
#if DYNGRAPH_FUNCTION_BODIES
{
  os << "Argoverse 2 multi-world: " << s.num_cases << " scenarios, " << s.num_scored << " scored actors\n";
  detail::table_row(os, "minJADE (K=1)", s.jade_top1);
  detail::table_row(os, "minJFDE (K=1)", s.jfde_top1);
  detail::table_row(os, "minJADE (K)", s.min_jade);
  detail::table_row(os, "minJFDE (K)", s.min_jfde);
  detail::table_row(os, "actorMR", s.actor_mr);
  detail::table_row(os, "actorCR", s.actor_cr);
  detail::table_row(os, "Brier-minJFDE", s.brier_min_jfde);
}
#else
;
#endif

}  // namespace dyngraph::forecast
