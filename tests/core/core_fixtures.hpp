#pragma once
// A small traffic-like schema shared by the core tests.
#include <string_view>

#include "dyngraph/core.hpp"

namespace core_test {
struct Agent { static constexpr std::string_view name = "agent"; };
struct Lane { static constexpr std::string_view name = "lane"; };
struct Near { static constexpr std::string_view name = "near"; };
struct Candidate { static constexpr std::string_view name = "candidate"; };
struct Next { static constexpr std::string_view name = "next"; };

using AgentNear = dyngraph::Relation<Agent, Near, Agent>;
using LaneToAgent = dyngraph::Relation<Lane, Candidate, Agent>;
using LaneNext = dyngraph::Relation<Lane, Next, Lane>;
using Traffic = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<AgentNear, LaneToAgent, LaneNext>>;
using Graph = dyngraph::HeteroGraph<Traffic, double>;

inline dyngraph::Coordinates coords(std::initializer_list<std::pair<double, double>> pts) {
  dyngraph::Coordinates c(static_cast<dyngraph::Index>(pts.size()), 2);
  dyngraph::Index i = 0;
  for (auto [x, y] : pts) c.row(i++) << x, y;
  return c;
}
}  // namespace core_test
