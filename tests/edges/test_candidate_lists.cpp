// Hand-computed cases of the candidate-list operations used for batching: select, tile, concat.
#include <doctest/doctest.h>

#include <vector>

#include "dyngraph/edges.hpp"

using namespace dyngraph;

namespace {

CandidateLists make_lists(const std::vector<std::vector<Index>>& lists) {
  CandidateLists c;
  c.offsets.push_back(0);
  for (const auto& l : lists) {
    c.indices.insert(c.indices.end(), l.begin(), l.end());
    c.offsets.push_back(static_cast<Index>(c.indices.size()));
  }
  return c;
}

// {0, 2} {} {1}
const CandidateLists kThree = make_lists({{0, 2}, {}, {1}});

}  // namespace

TEST_CASE("select_lists picks lists by row, repeats allowed") {
  const std::vector<Index> rows{2, 0, 0, 1};
  const CandidateLists s = select_lists(kThree, rows);
  CHECK(s.offsets == std::vector<Index>{0, 1, 3, 5, 5});
  CHECK(s.indices == std::vector<Index>{1, 0, 2, 0, 2});
  CHECK(select_lists(kThree, std::vector<Index>{}).num_lists() == 0);
  CHECK_THROWS_AS(select_lists(kThree, std::vector<Index>{3}), InputError);
  CHECK_THROWS_AS(select_lists(kThree, std::vector<Index>{-1}), InputError);
}

TEST_CASE("tile_lists repeats the lists without shifting entries") {
  const CandidateLists t = tile_lists(kThree, 2);
  CHECK(t.offsets == std::vector<Index>{0, 2, 2, 3, 5, 5, 6});
  CHECK(t.indices == std::vector<Index>{0, 2, 1, 0, 2, 1});
  const CandidateLists none = tile_lists(kThree, 0);
  CHECK(none.num_lists() == 0);
  CHECK(none.offsets == std::vector<Index>{0});
  CHECK_THROWS_AS(tile_lists(kThree, -1), InputError);
}

TEST_CASE("concat_lists appends parts and shifts each part's entries") {
  const std::vector<CandidateLists> parts{kThree, make_lists({{0}, {3, 4}})};
  const std::vector<Index> shift{0, 10};
  const CandidateLists c = concat_lists(parts, shift);
  CHECK(c.offsets == std::vector<Index>{0, 2, 2, 3, 4, 6});
  CHECK(c.indices == std::vector<Index>{0, 2, 1, 10, 13, 14});
  // A part with no lists (an empty CandidateLists) contributes nothing.
  const std::vector<CandidateLists> with_empty{CandidateLists{}, make_lists({{1}})};
  const CandidateLists e = concat_lists(with_empty, std::vector<Index>{5, 7});
  CHECK(e.offsets == std::vector<Index>{0, 1});
  CHECK(e.indices == std::vector<Index>{8});
  CHECK_THROWS_AS(concat_lists(parts, std::vector<Index>{0}), InputError);
}
