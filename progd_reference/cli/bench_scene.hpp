#pragma once
// A synthetic scene of a chosen size for timing ProgD (progd bench): a straight road of four parallel lanes along
// +x, cut into lanelets of 20 lane nodes of 2 m, and cars driving along the lanes at about 8 m/s for the
// INTERACTION split (10 observed + 30 future steps at 10 Hz, ground truth included). The first `interesting`
// cars are the ones to predict.
#include <algorithm>
#include <memory>
#include <string>

#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/error.hpp"

namespace progd::cli {

inline dyngraph::forecast::Scenario bench_scenario(dyngraph::Index agents, dyngraph::Index interesting,
                                                   dyngraph::Index lane_nodes) {
  namespace fc = dyngraph::forecast;
  using dyngraph::Index;
  if (agents < 1 || interesting < 1 || interesting > agents || lane_nodes < 1)
    throw dyngraph::Error("bench scene: expected agents >= interesting >= 1 and lane nodes >= 1");
  constexpr Index rows = 4, nodes_per_lanelet = 20;
  constexpr double segment_m = 2.0, lane_width_m = 3.5;
  auto map = std::make_shared<fc::LaneMap>();
  map->name = "bench";
  const Index lanelets = (lane_nodes + nodes_per_lanelet - 1) / nodes_per_lanelet;
  const Index per_row = (lanelets + rows - 1) / rows;
  auto id_of = [&](Index row, Index j) { return static_cast<std::int64_t>(1 + row * per_row + j); };
  Index remaining = lane_nodes;
  double road_m = 0.0;
  for (Index k = 0; k < lanelets; ++k) {
    const Index row = k % rows, j = k / rows, n = std::min(nodes_per_lanelet, remaining);
    remaining -= n;
    fc::Lane lane;
    lane.id = id_of(row, j);
    const double x0 = static_cast<double>(j * nodes_per_lanelet) * segment_m, y = static_cast<double>(row) * lane_width_m;
    lane.centerline.resize(n + 1, 2);
    for (Index i = 0; i <= n; ++i) lane.centerline.row(i) << x0 + static_cast<double>(i) * segment_m, y;
    if (j > 0) lane.predecessors.push_back(id_of(row, j - 1));
    if (k + rows < lanelets) lane.successors.push_back(id_of(row, j + 1));
    if (row + 1 < rows && k + 1 < lanelets) lane.left_neighbor = id_of(row + 1, j);
    if (row > 0) lane.right_neighbor = id_of(row - 1, j);
    lane.can_change_left = lane.left_neighbor.has_value();
    lane.can_change_right = lane.right_neighbor.has_value();
    road_m = std::max(road_m, x0 + static_cast<double>(n) * segment_m);
    map->lanes.push_back(std::move(lane));
  }
  map->reindex();
  fc::Scenario s;
  s.id = "bench";
  s.location = "bench";
  s.split = fc::TimeSplit::interaction();
  s.map = map;
  const Index steps = s.split.total_steps();
  for (Index a = 0; a < agents; ++a) {
    fc::Agent agent;
    agent.id = std::to_string(a + 1);
    agent.type = fc::AgentType::Car;
    agent.roles.to_predict = a < interesting;
    const double speed = 7.0 + 0.25 * static_cast<double>(a % 9);
    // Spread along the road (staggered over the lanes), ending inside it.
    const double x0 = (road_m * 0.6) * static_cast<double>(a) / static_cast<double>(agents) + 5.0;
    const double y = static_cast<double>(a % rows) * lane_width_m;
    for (Index t = 0; t < steps; ++t) {
      fc::AgentState st;
      st.x = x0 + speed * s.split.dt * static_cast<double>(t);
      st.y = y;
      st.vx = speed;
      st.yaw = 0.0;
      st.length = 4.5;
      st.width = 1.8;
      agent.states.push_back(st);
      agent.valid.push_back(1);
    }
    s.agents.push_back(std::move(agent));
  }
  return s;
}

}  // namespace progd::cli
