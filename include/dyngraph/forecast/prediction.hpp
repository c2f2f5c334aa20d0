#pragma once
/// \file
/// A joint multi-agent prediction: K joint modes ("worlds") over N agents of one Scenario and T future steps,
/// with positions, optional yaw, and one probability per mode. Baselines, ProgD and the metrics all speak it.
///
/// Coordinates are metres in the dataset's own frame (the frame of Scenario::agents). Future step t (0-based)
/// is scenario step `split.present_step() + 1 + t`. Mode 0 is the most confident one by convention (submission
/// writers emit modes in stored order; they do not sort).
///
/// Value type; no references into a Scenario are kept (agents are indices), so a Prediction outlives its
/// scenario. Not synchronised: concurrent reads are safe, concurrent writes are not.

#include <Eigen/Core>

#include <cmath>
#include <initializer_list>
#include <string>
#include <vector>

#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast {

struct Prediction {
  std::string scenario_id;   ///< Scenario::id this prediction is for
  std::vector<Index> agents; ///< N indices into Scenario::agents, distinct
  Index num_modes = 0;       ///< K
  Index num_steps = 0;       ///< T future steps
  /// (K*N*T) x 2, metres. Row `row(k, n, t)`; each agent's trajectory in one mode is T contiguous rows.
  Coordinates positions;
  /// Empty (positions only) or K*N*T radians, counter-clockwise from +x, same row order as `positions`.
  Eigen::VectorXd yaw;
  /// K mode probabilities (non-negative; `validate()` requires a sum of 1 within 1e-6).
  Eigen::VectorXd probabilities;

  /// A prediction with all positions 0, no yaw and uniform probabilities 1/K.
  static Prediction zeros(std::string scenario_id, std::vector<Index> agents, Index num_modes, Index num_steps) {
    Prediction p;
    p.scenario_id = std::move(scenario_id);
    p.agents = std::move(agents);
    p.num_modes = num_modes;
    p.num_steps = num_steps;
    p.positions = Coordinates::Zero(num_modes * p.num_agents() * num_steps, 2);
    p.probabilities = Eigen::VectorXd::Constant(num_modes, num_modes > 0 ? 1.0 / static_cast<double>(num_modes) : 0.0);
    return p;
  }

  Index num_agents() const { return static_cast<Index>(agents.size()); }
  bool has_yaw() const { return yaw.size() > 0; }

  /// Row of (mode k, agent slot n, future step t) in `positions` and `yaw`.
  Index row(Index k, Index n, Index t) const { return (k * num_agents() + n) * num_steps + t; }

  /// The T x 2 trajectory of agent slot n in mode k (a writable view into `positions`).
  auto trajectory(Index k, Index n) { return positions.middleRows(row(k, n, 0), num_steps); }
  auto trajectory(Index k, Index n) const { return positions.middleRows(row(k, n, 0), num_steps); }

  double x(Index k, Index n, Index t) const { return positions(row(k, n, t), 0); }
  double y(Index k, Index n, Index t) const { return positions(row(k, n, t), 1); }

  /// Slot of the scenario agent `agent_index` in `agents`, or -1.
  Index slot_of(Index agent_index) const {
    for (std::size_t n = 0; n < agents.size(); ++n)
      if (agents[n] == agent_index) return static_cast<Index>(n);
    return -1;
  }

  /// Checks sizes, finiteness and probabilities, and (if given) that every agent index is in the scenario and
  /// the horizon matches its future steps. Throws dyngraph::Error naming the scenario and the problem.
  void validate(const Scenario* scenario = nullptr) const;
};

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL void Prediction::validate(const Scenario* scenario) const {
  auto fail = [&](std::initializer_list<dyngraph::detail::MessagePiece> what) {
    dyngraph::detail::throw_message<Error>({"prediction for scenario '", scenario_id, "': "}, what);
  };
  if (num_modes <= 0) fail({"needs at least one mode, has ", num_modes});
  if (num_steps <= 0) fail({"needs at least one future step, has ", num_steps});
  const Index rows = num_modes * num_agents() * num_steps;
  if (positions.rows() != rows) fail({"positions has ", positions.rows(), " rows, expected K*N*T = ", rows});
  if (has_yaw() && yaw.size() != rows) fail({"yaw has ", yaw.size(), " values, expected K*N*T = ", rows});
  if (!positions.allFinite()) fail({"positions are not all finite"});
  if (has_yaw() && !yaw.allFinite()) fail({"yaw values are not all finite"});
  if (probabilities.size() != num_modes)
    fail({"has ", probabilities.size(), " mode probabilities, expected ", num_modes});
  double sum = 0;
  for (Index k = 0; k < num_modes; ++k) {
    if (!(probabilities[k] >= 0.0) || !std::isfinite(probabilities[k]))
      fail({"mode ", k, " has probability ", probabilities[k], ", expected >= 0"});
    sum += probabilities[k];
  }
  if (std::abs(sum - 1.0) > 1e-6) fail({"mode probabilities sum to ", sum, ", expected 1"});
  for (std::size_t i = 0; i < agents.size(); ++i)
    for (std::size_t j = i + 1; j < agents.size(); ++j)
      if (agents[i] == agents[j]) fail({"agent index ", agents[i], " appears twice"});
  if (scenario) {
    if (scenario->id != scenario_id) fail({"is matched with scenario '", scenario->id, "'"});
    if (num_steps != scenario->split.future_steps)
      fail({"has ", num_steps, " steps, the scenario has ", scenario->split.future_steps, " future steps"});
    for (Index a : agents)
      if (a < 0 || a >= scenario->num_agents())
        fail({"agent index ", a, " is outside the scenario's ", scenario->num_agents(), " agents"});
  }
}
#endif

}  // namespace dyngraph::forecast
