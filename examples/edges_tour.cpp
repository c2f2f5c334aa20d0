// Edge builders and Boost.Graph interop, quoted by docs/graph.md. Every number printed is derived by hand in
// the comments, and tests/docs/extra.cmake checks the output.
#include <iostream>
#include <string_view>
#include <vector>

#include <boost/graph/breadth_first_search.hpp>

#include <dyngraph/dyngraph.hpp>

using dyngraph::Index;

struct Agent { static constexpr std::string_view name = "agent"; };
struct Lane { static constexpr std::string_view name = "lane"; };
struct Next { static constexpr std::string_view name = "next"; };
struct Candidate { static constexpr std::string_view name = "candidate"; };
using LaneNext = dyngraph::Relation<Lane, Next, Lane>;
using LaneToAgent = dyngraph::Relation<Lane, Candidate, Agent>;
using Road = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<LaneNext, LaneToAgent>>;

void print(const char* what, const dyngraph::EdgeList& e) {
  std::cout << what << ":";
  for (Index k = 0; k < e.num_edges(); ++k)
    std::cout << " " << e.src[static_cast<std::size_t>(k)] << "->" << e.dst[static_cast<std::size_t>(k)];
  std::cout << " (dropped " << e.dropped_edges << ")\n";
}

int main() {
  // [radius]
  // Four lane nodes 10 m apart along x, three agents. Radii are metres, never squared.
  dyngraph::Coordinates lanes(4, 2), agents(3, 2);
  lanes << 0, 0, 10, 0, 20, 0, 30, 0;
  agents << 5, 1, 25, 0, 100, 0;
  // Agent 0 is 5.10 m from lanes 0 and 1; agent 1 is 5 m from lanes 2 and 3; agent 2 is far from all.
  const auto all = dyngraph::radius_edges(lanes, agents, {.radius = 12.0});
  print("within 12 m", all);  // 0->0 1->0 2->1 3->1
  // A cap keeps the closest sources (ties: lower index) and reports what it removed: nothing is silent.
  const auto capped = dyngraph::radius_edges(lanes, agents, {.radius = 12.0, .max_neighbors = 1});
  print("closest one", capped);  // 0->0 2->1, dropped 2
  // [radius]

  // [candidates]
  // Each agent tests only its own candidate lane nodes (CSR lists): agent 0 may use lanes 1 and 2, agent 1 none.
  dyngraph::CandidateLists candidates{.offsets = {0, 2, 2, 2}, .indices = {1, 2}};
  const auto restricted = dyngraph::candidate_radius_edges(lanes, agents, candidates, {.radius = 12.0});
  print("candidates within 12 m", restricted);  // 1->0 (lane 2 is 15.03 m away)
  // [candidates]

  // [bgl]
  // The lane chain as a graph: lane i -> lane i+1. A relation of one node type is a Boost.Graph graph.
  dyngraph::HeteroGraph<Road> g;
  g.set_nodes<Lane>(dyngraph::NodeStore<float>::with_coordinates(lanes));
  g.set_nodes<Agent>(dyngraph::NodeStore<float>::with_coordinates(agents));
  const std::vector<Index> from{0, 1, 2}, to{1, 2, 3};
  g.set_edges<LaneNext>(dyngraph::RelationStore<float>::from_edges(4, 4, from, to));
  g.set_edges<LaneToAgent>(dyngraph::to_relation_store<float>(restricted, dyngraph::DistanceAttribute::metres));
  const auto view = dyngraph::bgl::relation_view<LaneNext>(g);
  std::vector<Index> order;
  struct Recorder : boost::default_bfs_visitor {
    std::vector<Index>* seen;
    void discover_vertex(Index v, const decltype(view)&) const { seen->push_back(v); }
  } recorder;
  recorder.seen = &order;
  boost::breadth_first_search(view, Index{1}, boost::visitor(recorder));
  std::cout << "BFS from lane 1:";
  for (Index v : order) std::cout << " " << v;  // 1 2 3
  std::cout << "\n";
  // [bgl]

  // [reach]
  // ProgD's DFS candidates: segments reachable along successors within a path-length budget. A start costs 0;
  // driving through a 10 m segment costs 10 m, so from segment 0 with 25 m: segments 0, 1 (10 m), 2 (20 m).
  const std::vector<dyngraph::bgl::LaneEdge> links{{0, 1, dyngraph::bgl::LaneLink::successor},
                                                   {1, 2, dyngraph::bgl::LaneLink::successor},
                                                   {2, 3, dyngraph::bgl::LaneLink::successor}};
  const dyngraph::bgl::RoadGraph road({10.0, 10.0, 10.0, 10.0}, links);
  const std::vector<Index> start{0};
  const auto reach = dyngraph::bgl::reachable_within(road, start, 25.0);
  std::cout << "reachable within 25 m:";
  for (std::size_t k = 0; k < reach.segments.size(); ++k)
    std::cout << " " << reach.segments[k] << " (" << reach.cost[k] << " m)";
  std::cout << "\n";
  // [reach]
}
