#include <doctest/doctest.h>

#include <string>
#include <vector>

#include "dyngraph/core/mode_replication.hpp"

using dyngraph::Index;
using dyngraph::ModeReplication;

namespace {
using Indices = std::vector<Index>;
// Three scenarios with 2, 0 and 3 agents, two modes. By hand, row(b, k, i) = 2 * offsets[b] + k * n_b + i:
//   scenario 0 (offset 0, n 2): mode 0 rows 0 1, mode 1 rows 2 3
//   scenario 1 (offset 2, n 0): no rows
//   scenario 2 (offset 2, n 3): mode 0 rows 4 5 6, mode 1 rows 7 8 9
const Indices offsets{0, 2, 2, 5};
}  // namespace

TEST_CASE("mode replication: hand-computed layout of three scenarios (2, 0, 3 agents) and two modes") {
  const ModeReplication rep(2, offsets);
  CHECK(rep.num_modes() == 2);
  CHECK(rep.num_scenarios() == 3);
  CHECK(rep.num_source_rows() == 5);
  CHECK(rep.num_rows() == 10);
  CHECK(rep.num_agents(0) == 2);
  CHECK(rep.num_agents(1) == 0);
  CHECK(rep.num_agents(2) == 3);

  CHECK(rep.row(0, 0, 0) == 0);
  CHECK(rep.row(0, 0, 1) == 1);
  CHECK(rep.row(0, 1, 0) == 2);
  CHECK(rep.row(0, 1, 1) == 3);
  CHECK(rep.row(2, 0, 0) == 4);
  CHECK(rep.row(2, 0, 2) == 6);
  CHECK(rep.row(2, 1, 0) == 7);
  CHECK(rep.row(2, 1, 2) == 9);

  CHECK(rep.block(0, 0) == 0);
  CHECK(rep.block(0, 1) == 1);
  CHECK(rep.block(1, 1) == 3);
  CHECK(rep.block(2, 1) == 5);

  CHECK(rep.source_rows() == Indices{0, 1, 0, 1, 2, 3, 4, 2, 3, 4});
  CHECK(rep.block_offsets() == Indices{0, 2, 4, 4, 4, 7, 10});
  CHECK(rep.mode_of_rows() == Indices{0, 0, 1, 1, 0, 0, 0, 1, 1, 1});
  CHECK(rep.scenario_of_rows() == Indices{0, 0, 0, 0, 2, 2, 2, 2, 2, 2});
  CHECK(rep.block_of_rows() == Indices{0, 0, 1, 1, 4, 4, 4, 5, 5, 5});
}

TEST_CASE("mode replication: the index vectors agree with row() and block() on every row") {
  const Indices uneven{0, 3, 4, 4, 9};
  const ModeReplication rep(3, uneven);
  const Indices source = rep.source_rows(), mode = rep.mode_of_rows(), scenario = rep.scenario_of_rows();
  const Indices blocks = rep.block_of_rows(), block_offsets = rep.block_offsets();
  REQUIRE(static_cast<Index>(source.size()) == rep.num_rows());
  REQUIRE(static_cast<Index>(block_offsets.size()) == 3 * 4 + 1);
  Index visited = 0;
  for (Index b = 0; b < rep.num_scenarios(); ++b)
    for (Index k = 0; k < rep.num_modes(); ++k) {
      const Index blk = rep.block(b, k);
      CHECK(block_offsets[static_cast<std::size_t>(blk + 1)] - block_offsets[static_cast<std::size_t>(blk)] ==
            rep.num_agents(b));
      for (Index i = 0; i < rep.num_agents(b); ++i) {
        const auto r = static_cast<std::size_t>(rep.row(b, k, i));
        CHECK(static_cast<Index>(r) == visited);  // b-major, then k, then i: consecutive rows
        CHECK(static_cast<Index>(r) == block_offsets[static_cast<std::size_t>(blk)] + i);
        CHECK(source[r] == uneven[static_cast<std::size_t>(b)] + i);
        CHECK(mode[r] == k);
        CHECK(scenario[r] == b);
        CHECK(blocks[r] == blk);
        ++visited;
      }
    }
  CHECK(visited == rep.num_rows());
}

TEST_CASE("mode replication: zero scenarios and a single mode") {
  const Indices none{0};
  const ModeReplication empty(4, none);
  CHECK(empty.num_scenarios() == 0);
  CHECK(empty.num_rows() == 0);
  CHECK(empty.source_rows().empty());
  CHECK(empty.block_offsets() == Indices{0});

  const ModeReplication single(1, offsets);
  CHECK(single.num_rows() == 5);
  CHECK(single.source_rows() == Indices{0, 1, 2, 3, 4});
  CHECK(single.block_offsets() == Indices{0, 2, 2, 5});
}

TEST_CASE("mode replication: bad arguments throw errors naming what is wrong") {
  auto message = [](auto&& f) {
    try {
      f();
    } catch (const dyngraph::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  CHECK(message([] { ModeReplication(0, offsets); }).find("num_modes is 0") != std::string::npos);
  CHECK(message([] { ModeReplication(2, Indices{}); }).find("offsets is empty") != std::string::npos);
  CHECK(message([] { ModeReplication(2, Indices{1, 2}); }).find("offsets[0] is 1") != std::string::npos);
  CHECK(message([] { ModeReplication(2, Indices{0, 3, 2}); }).find("offsets[2] = 2 is smaller") !=
        std::string::npos);
  const ModeReplication rep(2, offsets);
  CHECK(message([&] { (void)rep.row(3, 0, 0); }).find("scenario 3 is outside [0, 3)") != std::string::npos);
  CHECK(message([&] { (void)rep.row(0, 2, 0); }).find("mode 2 is outside [0, 2)") != std::string::npos);
  CHECK(message([&] { (void)rep.row(1, 0, 0); }).find("agent slot 0 is outside [0, 0)") != std::string::npos);
  CHECK(message([&] { (void)rep.row(2, 1, -1); }).find("agent slot -1") != std::string::npos);
  CHECK(message([&] { (void)rep.block(-1, 0); }).find("scenario -1") != std::string::npos);
  CHECK(message([&] { (void)rep.num_agents(3); }).find("scenario 3") != std::string::npos);
}
