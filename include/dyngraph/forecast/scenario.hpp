#pragma once
/// \file
/// A forecasting scenario: agents with per-step states and validity, roles, the observed/future split, and a
/// lane map. Coordinates are metres in the dataset's own frame unless a SceneFrame says otherwise.

#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast {

/// Agent types of INTERACTION ("car", "pedestrian/bicycle") and Argoverse 2 (object_type values).
enum class AgentType {
  Car,                 ///< INTERACTION car
  PedestrianOrBicycle, ///< INTERACTION pedestrian/bicycle
  Vehicle,             ///< AV2 vehicle
  Pedestrian,
  Motorcyclist,
  Cyclist,
  Bus,
  Static,
  Background,
  Construction,
  RiderlessBicycle,
  Unknown,
};

/// The dataset spelling of a type ("car", "pedestrian/bicycle", "vehicle", "riderless_bicycle", ...).
DYNGRAPH_DECL std::string_view to_string(AgentType t)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (t) {
    case AgentType::Car: return "car";
    case AgentType::PedestrianOrBicycle: return "pedestrian/bicycle";
    case AgentType::Vehicle: return "vehicle";
    case AgentType::Pedestrian: return "pedestrian";
    case AgentType::Motorcyclist: return "motorcyclist";
    case AgentType::Cyclist: return "cyclist";
    case AgentType::Bus: return "bus";
    case AgentType::Static: return "static";
    case AgentType::Background: return "background";
    case AgentType::Construction: return "construction";
    case AgentType::RiderlessBicycle: return "riderless_bicycle";
    case AgentType::Unknown: return "unknown";
  }
  return "unknown";
}
#else
;
#endif

/// Parses a dataset spelling; nullopt if the string is not a known type.
inline std::optional<AgentType> agent_type_from_string(std::string_view s) {
  for (int i = 0; i <= static_cast<int>(AgentType::Unknown); ++i) {
    const auto t = static_cast<AgentType>(i);
    if (to_string(t) == s) return t;
  }
  return std::nullopt;
}

/// Motor vehicles: the agents with a box (yaw, length, width) that the collision metrics model as circles.
inline bool is_vehicle(AgentType t) {
  return t == AgentType::Car || t == AgentType::Vehicle || t == AgentType::Bus || t == AgentType::Motorcyclist;
}

/// Argoverse 2 track category (object_category): which tracks are scored.
enum class TrackCategory : int { Fragment = 0, Unscored = 1, Scored = 2, Focal = 3 };

/// The state of an agent at one time step. Metres, metres per second, radians (yaw counter-clockwise from +x).
/// Agents without a box (INTERACTION pedestrians/bicycles) have yaw, length and width NaN.
struct AgentState {
  double x = 0, y = 0, vx = 0, vy = 0;
  double yaw = std::numeric_limits<double>::quiet_NaN();
  double length = std::numeric_limits<double>::quiet_NaN();
  double width = std::numeric_limits<double>::quiet_NaN();
};

/// What an agent is in its scenario.
struct AgentRoles {
  bool is_ego = false;          ///< INTERACTION interesting_agent / AV2 track "AV"
  bool to_predict = false;      ///< INTERACTION track_to_predict (the ego included, as in the test CSVs)
  TrackCategory category = TrackCategory::Unscored;  ///< AV2; INTERACTION readers leave Unscored
};

/// One agent: its id as in the file (a string: INTERACTION pedestrians are "P1", AV2 ids are strings), type,
/// roles, and one state per scenario step with a validity flag (invalid steps hold unspecified values).
struct Agent {
  std::string id;
  AgentType type = AgentType::Unknown;
  AgentRoles roles;
  std::vector<AgentState> states;  ///< size == Scenario::num_steps()
  std::vector<std::uint8_t> valid; ///< size == Scenario::num_steps(); 1 where the agent was observed

  bool is_valid(Index step) const { return valid[static_cast<std::size_t>(step)] != 0; }
  const AgentState& at(Index step) const { return states[static_cast<std::size_t>(step)]; }
};

/// The observed/future split at a fixed rate. INTERACTION: 10 + 30 steps; AV2: 50 + 60; both 10 Hz.
/// Step `observed_steps - 1` is the present (t = 0).
struct TimeSplit {
  Index observed_steps = 10;
  Index future_steps = 30;
  double dt = 0.1;  ///< seconds per step

  Index total_steps() const { return observed_steps + future_steps; }
  Index present_step() const { return observed_steps - 1; }
  static TimeSplit interaction() { return {10, 30, 0.1}; }
  static TimeSplit argoverse2() { return {50, 60, 0.1}; }
};

/// One case (INTERACTION case of a scenario CSV, AV2 scenario): agents over `split.total_steps()` steps.
/// The map is shared: many cases of one location point to one LaneMap.
struct Scenario {
  std::string id;        ///< INTERACTION case_id, AV2 scenario_id
  std::string location;  ///< INTERACTION scenario name (e.g. DR_USA_Intersection_EP0), AV2 city
  TimeSplit split;
  std::int64_t first_frame = 1;     ///< dataset frame number of step 0 (INTERACTION frame_id)
  double first_timestamp_s = 0.0;   ///< time of step 0 in seconds (INTERACTION timestamp_ms / 1000, AV2 ns / 1e9)
  std::vector<Agent> agents;
  std::shared_ptr<const LaneMap> map;  ///< may be null for track-only data

  Index num_steps() const { return split.total_steps(); }
  Index num_agents() const { return static_cast<Index>(agents.size()); }

  /// The agent with this id, or nullptr.
  const Agent* find_agent(std::string_view agent_id) const {
    for (const Agent& a : agents)
      if (a.id == agent_id) return &a;
    return nullptr;
  }
};

}  // namespace dyngraph::forecast
