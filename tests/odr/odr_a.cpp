// Two translation units include every public header: an inline missing in a header breaks the link.
#include <doctest/doctest.h>

#include "dyngraph/dyngraph.hpp"
#include "dyngraph/forecast.hpp"

TEST_CASE("every header links into translation unit a") {
  dyngraph::NodeStore<float> nodes;
  CHECK(nodes.size() == 0);
}
