// Must not compile unless CONTROL is defined: a RelationView over a relation between two node types.
#include "dyngraph/bgl.hpp"
#include "dyngraph/core.hpp"

struct Agent { static constexpr std::string_view name = "agent"; };
struct Lane { static constexpr std::string_view name = "lane"; };
struct Next { static constexpr std::string_view name = "next"; };
struct Candidate { static constexpr std::string_view name = "candidate"; };
using LaneNext = dyngraph::Relation<Lane, Next, Lane>;
using LaneToAgent = dyngraph::Relation<Lane, Candidate, Agent>;
using S = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<LaneNext, LaneToAgent>>;

int main() {
  dyngraph::HeteroGraph<S> g;
#if defined(CONTROL)
  return static_cast<int>(num_vertices(dyngraph::bgl::relation_view<LaneNext>(g)));
#elif defined(MIXED_TYPES)
  return static_cast<int>(num_vertices(dyngraph::bgl::relation_view<LaneToAgent>(g)));
#endif
}
