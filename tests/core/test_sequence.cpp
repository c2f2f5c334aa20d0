#include <doctest/doctest.h>

#include <range/v3/range/concepts.hpp>
#include <range/v3/view/enumerate.hpp>

#include "core_fixtures.hpp"

using namespace dyngraph;
using namespace core_test;

namespace {
// Snapshot p holds the agents with the given ids at x = id + p; agent-agent edges from each to the next.
Graph agents_graph(const std::vector<NodeId>& ids, double shift) {
  Coordinates c(static_cast<Index>(ids.size()), 2);
  for (std::size_t i = 0; i < ids.size(); ++i) c.row(static_cast<Index>(i)) << double(ids[i]) + shift, 0.0;
  Graph g;
  g.set_nodes<Agent>(NodeStore<double>(ids, c, RowMatrix<double>::Constant(c.rows(), 1, shift)));
  std::vector<Index> src, dst;
  for (Index i = 0; i + 1 < static_cast<Index>(ids.size()); ++i) {
    src.push_back(i);
    dst.push_back(i + 1);
  }
  g.set_edges<AgentNear>(RelationStore<double>::from_edges(c.rows(), c.rows(), src, dst));
  return g;
}

SnapshotSequence<Traffic, double> agents_coming_and_going() {
  SnapshotSequence<Traffic, double> seq;
  seq.push_back(agents_graph({1, 2, 3}, 0), {1, 10});
  seq.push_back(agents_graph({2, 3, 4, 5}, 1), {11, 20});  // 1 left, 4 and 5 entered
  seq.push_back(agents_graph({5, 3}, 2), {21, 30});         // 2 and 4 left, order changed
  seq.push_back(agents_graph({}, 3), {31, 40});             // everyone left
  return seq;
}
}  // namespace

static_assert(ranges::random_access_range<SnapshotSequence<Traffic, double>>);
static_assert(std::ranges::random_access_range<const SnapshotSequence<Traffic, double>>);

TEST_CASE("snapshots carry their index and interval") {
  const auto seq = agents_coming_and_going();
  REQUIRE(seq.size() == 4);
  CHECK(seq[2].index() == 2);
  CHECK(seq[1].interval() == TimeInterval{11, 20});
  CHECK(seq[1].interval().num_steps() == 10);
  CHECK(seq[3].num_nodes<Agent>() == 0);
  CHECK_THROWS_AS(seq.at(4), std::out_of_range);
}

TEST_CASE("iteration is stateless: nested loops over one sequence see every pair") {
  const auto seq = agents_coming_and_going();
  int pairs = 0;
  Index index_sum = 0;
  for (const auto& a : seq)
    for (const auto& b : seq) {
      ++pairs;
      index_sum += a.index() * 10 + b.index();
    }
  CHECK(pairs == 16);
  CHECK(index_sum == (0 + 1 + 2 + 3) * 10 * 4 + (0 + 1 + 2 + 3) * 4);
}

TEST_CASE("slices and sliding windows are views over the sequence") {
  const auto seq = agents_coming_and_going();
  const auto mid = seq.slice(1, 3);
  REQUIRE(mid.size() == 2);
  CHECK(mid[0].index() == 1);
  CHECK(&mid[1] == &seq[2]);
  CHECK_THROWS_AS(seq.slice(2, 5), std::out_of_range);
  std::vector<std::pair<Index, Index>> windows;
  for (auto w : seq.windows(3)) windows.emplace_back(w.front().index(), w.back().index());
  CHECK(windows == std::vector<std::pair<Index, Index>>{{0, 2}, {1, 3}});
  Index n = 0;
  for (auto w : seq.windows(5)) n += static_cast<Index>(ranges::distance(w));
  CHECK(n == 0);
  const auto [train, test] = seq.temporal_split(3);
  CHECK(train.size() == 3);
  CHECK(test.front().index() == 3);
}

TEST_CASE("alignment matches agents by id when they enter and leave") {
  const auto seq = agents_coming_and_going();
  const NodeAlignment a01 = seq.align<Agent>(0, 1);
  CHECK(a01.from_row == std::vector<Index>{1, 2, -1, -1});
  CHECK(a01.entered == std::vector<NodeId>{4, 5});
  CHECK(a01.left == std::vector<NodeId>{1});
  const NodeAlignment a12 = seq.align<Agent>(1, 2);
  CHECK(a12.from_row == std::vector<Index>{3, 1});
  CHECK(a12.left == std::vector<NodeId>{2, 4});
  // Carry a per-agent state (here: the agent id) from snapshot 1 to 2; rows follow ids, not positions.
  RowMatrix<double> state(4, 1);
  state << 2, 3, 4, 5;
  const RowMatrix<double> carried = a12.carry(state, -1.0);
  CHECK(carried(0, 0) == 5);
  CHECK(carried(1, 0) == 3);
  const RowMatrix<double> to_empty = seq.align<Agent>(2, 3).carry(state.topRows(2));
  CHECK(to_empty.rows() == 0);
  CHECK(seq.align<Agent>(3, 0).entered.size() == 3);
}
