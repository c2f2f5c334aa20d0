// A tour of the graph core, quoted by docs/graph.md: a schema, one snapshot per time interval, agents that
// come and go, alignment of per-agent state between snapshots, and batching.
#include <iostream>
#include <string_view>
#include <vector>

#include <dyngraph/core.hpp>

// [schema]
struct Agent { static constexpr std::string_view name = "agent"; };
struct Lane { static constexpr std::string_view name = "lane"; };
struct Near { static constexpr std::string_view name = "near"; };
struct Candidate { static constexpr std::string_view name = "candidate"; };
using AgentNear = dyngraph::Relation<Agent, Near, Agent>;
using LaneToAgent = dyngraph::Relation<Lane, Candidate, Agent>;
using Traffic = dyngraph::Schema<dyngraph::NodeTypes<Agent, Lane>, dyngraph::Relations<AgentNear, LaneToAgent>>;
// [schema]

using dyngraph::Index;

// [snapshot]
// One snapshot: agents (stable ids, positions in metres, one feature: speed) and two lane nodes.
dyngraph::HeteroGraph<Traffic> make_graph(const std::vector<dyngraph::NodeId>& ids, double t) {
  dyngraph::Coordinates xy(static_cast<Index>(ids.size()), 2);
  dyngraph::RowMatrix<float> speed(xy.rows(), 1);
  for (Index i = 0; i < xy.rows(); ++i) {
    xy.row(i) << 10.0 * t + 4.0 * static_cast<double>(i), 0.0;
    speed(i, 0) = 10.0f;
  }
  dyngraph::HeteroGraph<Traffic> g;
  g.set_nodes<Agent>(dyngraph::NodeStore<float>(ids, xy, speed));
  dyngraph::Coordinates lanes(2, 2);
  lanes << 0.0, 0.0, 20.0, 0.0;
  g.set_nodes<Lane>(dyngraph::NodeStore<float>::with_coordinates(lanes));
  // Each agent follows the one ahead of it; every agent may use lane node 0.
  std::vector<Index> src, dst, lane_src, lane_dst;
  for (Index i = 0; i < xy.rows(); ++i) {
    if (i + 1 < xy.rows()) {
      src.push_back(i + 1);
      dst.push_back(i);
    }
    lane_src.push_back(0);
    lane_dst.push_back(i);
  }
  g.set_edges<AgentNear>(dyngraph::RelationStore<float>::from_edges(xy.rows(), xy.rows(), src, dst));
  g.set_edges<LaneToAgent>(dyngraph::RelationStore<float>::from_edges(2, xy.rows(), lane_src, lane_dst));
  g.validate();
  return g;
}
// [snapshot]

int main() {
  // [sequence]
  dyngraph::SnapshotSequence<Traffic> seq;
  seq.push_back(make_graph({1, 2, 3}, 0.0), {1, 10});
  seq.push_back(make_graph({2, 3, 4}, 1.0), {11, 20});  // agent 1 left, agent 4 entered
  for (const auto& snap : seq)
    std::cout << "snapshot " << snap.index() << " steps " << snap.interval().first_step << ".."
              << snap.interval().last_step << ": " << snap.num_nodes<Agent>() << " agents, "
              << snap.num_edges<AgentNear>() << " " << AgentNear::name() << " edges\n";
  // [sequence]

  // [align]
  const dyngraph::NodeAlignment a = seq.align<Agent>(0, 1);
  dyngraph::RowMatrix<float> hidden(3, 2);  // a recurrent state, one row per agent of snapshot 0
  hidden << 1, 1, 2, 2, 3, 3;
  const dyngraph::RowMatrix<float> carried = a.carry(hidden);  // rows of snapshot 1; new agents get 0
  std::cout << "agent 4 entered: " << (a.entered == std::vector<dyngraph::NodeId>{4}) << ", carried state rows: ";
  for (Index i = 0; i < carried.rows(); ++i) std::cout << carried(i, 0) << (i + 1 < carried.rows() ? " " : "\n");
  // [align]

  // [batch]
  const auto batch = dyngraph::collate(seq.view());
  std::cout << "batch of " << batch.num_graphs() << " graphs: " << batch.graph.num_nodes<Agent>() << " agents, "
            << batch.graph.num_edges<LaneToAgent>() << " lane->agent edges; agent row 4 is from graph "
            << batch.graph_of_node<Agent>(4) << "\n";
  // [batch]
}
