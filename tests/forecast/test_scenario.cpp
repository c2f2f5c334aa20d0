#include <doctest/doctest.h>

#include "dyngraph/forecast/scenario.hpp"

using namespace dyngraph;
using namespace dyngraph::forecast;

TEST_CASE("agent types round-trip through their dataset spelling") {
  CHECK(agent_type_from_string("pedestrian/bicycle") == AgentType::PedestrianOrBicycle);
  CHECK(agent_type_from_string("riderless_bicycle") == AgentType::RiderlessBicycle);
  CHECK_FALSE(agent_type_from_string("truck").has_value());
  for (int i = 0; i <= static_cast<int>(AgentType::Unknown); ++i)
    CHECK(agent_type_from_string(to_string(static_cast<AgentType>(i))) == static_cast<AgentType>(i));
  CHECK(is_vehicle(AgentType::Car));
  CHECK_FALSE(is_vehicle(AgentType::PedestrianOrBicycle));
}

TEST_CASE("time splits of the two datasets") {
  CHECK(TimeSplit::interaction().total_steps() == 40);
  CHECK(TimeSplit::interaction().present_step() == 9);
  CHECK(TimeSplit::argoverse2().total_steps() == 110);
}

namespace {
Lane straight_lane(std::int64_t id, double y) {
  Lane l;
  l.id = id;
  l.centerline.resize(2, 2);
  l.centerline << 0, y, 10, y;
  return l;
}
}  // namespace

TEST_CASE("lane map validation names a dangling reference") {
  LaneMap map;
  map.name = "test";
  map.lanes = {straight_lane(7, 0), straight_lane(9, 3.5)};
  map.lanes[0].left_neighbor = 9;
  map.lanes[1].successors = {7};
  map.validate();
  CHECK(map.index_of(9) == Index{1});
  CHECK(map.find(8) == nullptr);
  map.lanes[1].predecessors = {42};
  CHECK_THROWS_WITH_AS(map.validate(), "lane map 'test': lane 9 has predecessor 42, which is not a lane of the map",
                       GraphError);
  map.lanes[1].predecessors.clear();
  map.lanes.push_back(straight_lane(7, 7));
  CHECK_THROWS_AS(map.validate(), GraphError);
}

TEST_CASE("lane map validation rejects a degenerate centreline") {
  LaneMap map;
  map.lanes = {straight_lane(1, 0)};
  map.lanes[0].centerline.resize(1, 2);
  map.lanes[0].centerline << 0, 0;
  CHECK_THROWS_AS(map.validate(), GraphError);
}
