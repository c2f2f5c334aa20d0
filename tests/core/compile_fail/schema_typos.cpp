// Must not compile unless CONTROL is defined: asking a graph for a node type or relation outside its schema.
// tests/core/extra.cmake compiles it three ways and checks the readable static_assert messages.
#include "dyngraph/core.hpp"

struct Agent { static constexpr std::string_view name = "agent"; };
struct Lane { static constexpr std::string_view name = "lane"; };
struct Agnet { static constexpr std::string_view name = "agnet"; };  // the typo
struct Near { static constexpr std::string_view name = "near"; };
using AgentNear = dyngraph::Relation<Agent, Near, Agent>;
using LaneNear = dyngraph::Relation<Lane, Near, Lane>;
using S = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<AgentNear>>;

int main() {
  dyngraph::HeteroGraph<S> g;
#if defined(CONTROL)
  return static_cast<int>(g.nodes<Agent>().size() + g.edges<AgentNear>().num_edges());
#elif defined(WRONG_NODE_TYPE)
  return static_cast<int>(g.nodes<Agnet>().size());
#elif defined(WRONG_RELATION)
  return static_cast<int>(g.edges<LaneNear>().num_edges());
#endif
}
