// Hand-computed cases of the edge builders: boundary rule, order, caps, candidates, errors, degenerate sizes.
#include <doctest/doctest.h>

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "dyngraph/edges.hpp"

using namespace dyngraph;

namespace {

Coordinates points(std::initializer_list<std::pair<double, double>> xy) {
  Coordinates c(static_cast<Index>(xy.size()), 2);
  Index i = 0;
  for (const auto& [x, y] : xy) {
    c(i, 0) = x;
    c(i, 1) = y;
    ++i;
  }
  return c;
}

using Pairs = std::vector<std::pair<Index, Index>>;  // (src, dst)

Pairs pairs_of(const EdgeList& e) {
  Pairs p;
  for (Index k = 0; k < e.num_edges(); ++k) p.emplace_back(e.src[static_cast<std::size_t>(k)], e.dst[static_cast<std::size_t>(k)]);
  return p;
}

std::string message_of(const auto& call) {
  try {
    call();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError>";
}

}  // namespace

TEST_CASE("radius boundary: a source exactly on the radius is included, just beyond it is not") {
  // Distances from the origin: 0, 5 (3-4-5 triangle), 10, and L1 distances 0, 7, 14.
  const Coordinates src = points({{0, 0}, {3, 4}, {6, 8}, {5.000001, 0}});
  const Coordinates dst = points({{0, 0}});
  for (const bool grid : {false, true}) {
    CAPTURE(grid);
    const RadiusOptions l2{.radius = 5.0};
    const EdgeList e = grid ? radius_edges(src, dst, l2) : radius_edges_brute_force(src, dst, l2);
    CHECK(pairs_of(e) == Pairs{{0, 0}, {1, 0}});
    CHECK(e.distance == std::vector<double>{0.0, 5.0});
    CHECK(e.num_src == 4);
    CHECK(e.num_dst == 1);
    CHECK(e.dropped_edges == 0);

    const RadiusOptions l1{.radius = 7.0, .metric = Metric::l1};
    const EdgeList f = grid ? radius_edges(src, dst, l1) : radius_edges_brute_force(src, dst, l1);
    CHECK(pairs_of(f) == Pairs{{0, 0}, {1, 0}, {3, 0}});
    CHECK(f.distance == std::vector<double>{0.0, 7.0, 5.000001});
    CHECK(f.metric == Metric::l1);

    const RadiusOptions zero{.radius = 0.0};
    const EdgeList z = grid ? radius_edges(src, dst, zero) : radius_edges_brute_force(src, dst, zero);
    CHECK(pairs_of(z) == Pairs{{0, 0}});
  }
}

TEST_CASE("strict radius boundary: a source exactly on the radius is excluded, for every radius builder") {
  // Distances from the origin: 0, 5 (3-4-5 triangle), 10; L1 distances 0, 7, 14.
  const Coordinates src = points({{0, 0}, {3, 4}, {6, 8}, {4.999999, 0}});
  const Coordinates dst = points({{0, 0}});
  const RadiusOptions l2{.radius = 5.0, .boundary = Boundary::strict};
  const RadiusOptions l1{.radius = 7.0, .metric = Metric::l1, .boundary = Boundary::strict};
  const CandidateLists all{.offsets = {0, 4}, .indices = {3, 2, 1, 0}};
  for (const auto& [options, expected] : {std::pair{l2, Pairs{{0, 0}, {3, 0}}}, std::pair{l1, Pairs{{0, 0}, {3, 0}}}}) {
    CHECK(pairs_of(radius_edges_brute_force(src, dst, options)) == expected);
    CHECK(pairs_of(radius_edges(src, dst, options)) == expected);
    CHECK(pairs_of(candidate_radius_edges(src, dst, all, options)) == expected);
  }
  // d < 0 holds for no pair: a zero strict radius gives no edges, not even between coincident points.
  const RadiusOptions zero{.radius = 0.0, .boundary = Boundary::strict};
  CHECK(radius_edges_brute_force(src, dst, zero).num_edges() == 0);
  CHECK(radius_edges(src, zero, SelfLoops::included).num_edges() == 0);
  CHECK(candidate_radius_edges(src, dst, all, zero).num_edges() == 0);
}

TEST_CASE("radius edges between two sets are sorted by destination, then source") {
  // Sources on the x axis at 0, 1, ..., 5; destinations at x = 4.5, 0.2, 9 (y = 0), radius 1.
  const Coordinates src = points({{0, 0}, {1, 0}, {2, 0}, {3, 0}, {4, 0}, {5, 0}});
  const Coordinates dst = points({{4.5, 0}, {0.25, 0}, {9, 0}});
  for (const bool grid : {false, true}) {
    CAPTURE(grid);
    const RadiusOptions o{.radius = 1.0};
    const EdgeList e = grid ? radius_edges(src, dst, o) : radius_edges_brute_force(src, dst, o);
    CHECK(pairs_of(e) == Pairs{{4, 0}, {5, 0}, {0, 1}, {1, 1}});
    CHECK(e.distance == std::vector<double>{0.5, 0.5, 0.25, 0.75});
  }
}

TEST_CASE("one-set radius edges: self loops only on request, both directions present") {
  const Coordinates c = points({{0, 0}, {1, 0}, {10, 0}});
  for (const bool grid : {false, true}) {
    CAPTURE(grid);
    const RadiusOptions o{.radius = 1.0};
    const EdgeList e = grid ? radius_edges(c, o) : radius_edges_brute_force(c, o);
    CHECK(pairs_of(e) == Pairs{{1, 0}, {0, 1}});
    const EdgeList s =
        grid ? radius_edges(c, o, SelfLoops::included) : radius_edges_brute_force(c, o, SelfLoops::included);
    CHECK(pairs_of(s) == Pairs{{0, 0}, {1, 0}, {0, 1}, {1, 1}, {2, 2}});
    CHECK(s.distance == std::vector<double>{0, 1, 1, 0, 0});
  }
}

TEST_CASE("a neighbour cap keeps the closest sources, breaks ties by index, and reports what it dropped") {
  // Destination 0 at the origin; sources at distances 3, 1, 2, 2, 4 (indices 0..4). Destination 1 far away
  // with one source (index 5) in range: under the cap, untouched.
  const Coordinates src = points({{3, 0}, {0, 1}, {-2, 0}, {0, -2}, {4, 0}, {100, 0}});
  const Coordinates dst = points({{0, 0}, {100, 1}});
  for (const bool grid : {false, true}) {
    CAPTURE(grid);
    const RadiusOptions o{.radius = 5.0, .max_neighbors = 2};
    const EdgeList e = grid ? radius_edges(src, dst, o) : radius_edges_brute_force(src, dst, o);
    // Kept for dst 0: source 1 (d = 1) and source 2 (d = 2; beats source 3 at d = 2 by index). Sorted by source.
    CHECK(pairs_of(e) == Pairs{{1, 0}, {2, 0}, {5, 1}});
    CHECK(e.distance == std::vector<double>{1, 2, 1});
    CHECK(e.dropped_edges == 3);
    CHECK(e.capped_destinations == 1);

    const RadiusOptions none{.radius = 5.0};
    const EdgeList all = grid ? radius_edges(src, dst, none) : radius_edges_brute_force(src, dst, none);
    CHECK(all.num_edges() == 6);
    CHECK(all.dropped_edges == 0);
    CHECK(all.capped_destinations == 0);

    const RadiusOptions zero_cap{.radius = 5.0, .max_neighbors = 0};
    const EdgeList z = grid ? radius_edges(src, dst, zero_cap) : radius_edges_brute_force(src, dst, zero_cap);
    CHECK(z.num_edges() == 0);
    CHECK(z.dropped_edges == 6);
    CHECK(z.capped_destinations == 2);
  }
}

TEST_CASE("candidate-restricted radius: each destination tests only its own candidates") {
  const Coordinates src = points({{0, 0}, {1, 0}, {2, 0}, {3, 0}, {30, 0}});
  const Coordinates dst = points({{0, 0}, {2, 0}, {5, 5}});
  // dst 0: candidates {3, 1, 4} (unsorted; 3 at L1 3, 1 at L1 1, 4 at 30); dst 1: none; dst 2: {0, 3}.
  const std::vector<Index> offsets{0, 3, 3, 5};
  const std::vector<Index> indices{3, 1, 4, 0, 3};
  const EdgeList e = candidate_radius_edges(src, dst, offsets, indices, {.radius = 3.0, .metric = Metric::l1});
  // dst 0 keeps 1 and 3 (3 exactly on the radius); source 0, closer, is not a candidate. dst 2: (3, 0) is at
  // L1 distance 2 + 5 = 7 > 3.
  CHECK(pairs_of(e) == Pairs{{1, 0}, {3, 0}});
  CHECK(e.distance == std::vector<double>{1, 3});

  const EdgeList capped =
      candidate_radius_edges(src, dst, offsets, indices, {.radius = 100.0, .metric = Metric::l1, .max_neighbors = 1});
  CHECK(pairs_of(capped) == Pairs{{1, 0}, {3, 2}});
  CHECK(capped.dropped_edges == 3);
  CHECK(capped.capped_destinations == 2);

  const CandidateLists lists{offsets, indices};
  CHECK(lists.num_lists() == 3);
  CHECK(lists.list(1).empty());
  CHECK(pairs_of(candidate_radius_edges(src, dst, lists, {.radius = 3.0, .metric = Metric::l1})) == pairs_of(e));
  // No destinations: a default CandidateLists is zero lists.
  CHECK(candidate_radius_edges(src, Coordinates(0, 2), CandidateLists{}, {.radius = 1.0}).num_edges() == 0);
}

TEST_CASE("malformed candidate lists are reported with the offending entry") {
  const Coordinates src = points({{0, 0}, {1, 0}});
  const Coordinates dst = points({{0, 0}, {1, 0}});
  const RadiusOptions o{.radius = 1.0};
  auto run = [&](std::vector<Index> off, std::vector<Index> idx) {
    return message_of([&] { candidate_radius_edges(src, dst, off, idx, o); });
  };
  CHECK(run({0, 1}, {0}) ==
        "candidate_radius_edges: candidate_offsets: has 2 entries; expected 3 (one per destination, plus one)");
  CHECK(run({1, 1, 1}, {0}) == "candidate_radius_edges: candidate_offsets[0]: is 1; expected 0");
  CHECK(run({0, 2, 1}, {0, 1}) ==
        "candidate_radius_edges: candidate_offsets[2]: is 1, smaller than the previous offset; expected "
        "non-decreasing offsets");
  CHECK(run({0, 1, 1}, {0, 1}) ==
        "candidate_radius_edges: candidate_offsets[2]: is 1; expected the number of candidate indices, 2");
  CHECK(run({0, 1, 2}, {0, 2}) ==
        "candidate_radius_edges: candidate_indices[1]: is 2 (list 1); expected a source index in [0, 2)");
  CHECK(run({0, 0, 3}, {1, 0, 1}) ==
        "candidate_radius_edges: candidate_indices[2]: repeats source 1 in list 1; expected each candidate at most "
        "once per list");
  // The same source in two different lists is fine.
  CHECK(run({0, 1, 2}, {1, 1}) == "<no InputError>");
}

TEST_CASE("non-finite coordinates, bad radii and bad caps are clear errors") {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const Coordinates good = points({{0, 0}, {1, 1}});
  const Coordinates bad_y = points({{0, 0}, {1, nan}});
  const Coordinates bad_x = points({{inf, 0}});
  const RadiusOptions o{.radius = 1.0};
  CHECK(message_of([&] { radius_edges(bad_y, good, o); }) ==
        "radius_edges: src_coords row 1: y is nan; expected finite coordinates in metres");
  CHECK(message_of([&] { radius_edges_brute_force(good, bad_x, o); }) ==
        "radius_edges_brute_force: dst_coords row 0: x is inf; expected finite coordinates in metres");
  CHECK(message_of([&] { radius_edges(bad_y, o); }).starts_with("radius_edges: src_coords row 1: y is nan"));
  CHECK(message_of([&] { radius_edges(good, good, {.radius = -1.0}); }) ==
        "radius_edges: radius: is -1.000000; expected a finite length >= 0 in metres");
  CHECK(message_of([&] { radius_edges(good, good, {.radius = nan}); }).starts_with("radius_edges: radius: is nan"));
  CHECK(message_of([&] { radius_edges_brute_force(good, good, {.radius = inf}); })
            .starts_with("radius_edges_brute_force: radius: is inf"));
  CHECK(message_of([&] { radius_edges(good, good, {.radius = 1.0, .max_neighbors = -2}); }) ==
        "radius_edges: max_neighbors: is -2; expected >= 0 or none");
  CHECK(message_of([&] { UniformGrid(bad_y, 1.0); }) ==
        "UniformGrid: points row 1: y is nan; expected finite coordinates in metres");
  CHECK(message_of([&] { radius_edges(UniformGrid(good, 1.0), bad_x, o); }) ==
        "radius_edges: dst_coords row 0: x is inf; expected finite coordinates in metres");
  const std::vector<Index> off{0, 0, 0};
  CHECK(message_of([&] { candidate_radius_edges(good, bad_y, off, {}, o); }) ==
        "candidate_radius_edges: dst_coords row 1: y is nan; expected finite coordinates in metres");
  // Candidate sources are checked where they are used; a source no list references is never read.
  const std::vector<Index> uses1{0, 1, 1}, uses0{0, 1, 2}, idx1{1}, idx0{0, 0};
  CHECK(message_of([&] { candidate_radius_edges(bad_y, good, uses1, idx1, o); }) ==
        "candidate_radius_edges: src_coords row 1: y is nan; expected finite coordinates in metres");
  CHECK(message_of([&] { candidate_radius_edges(bad_y, good, uses0, idx0, o); }) == "<no InputError>");
  CHECK(message_of([&] { knn_edges(bad_y, {.k = 1}); }) ==
        "knn_edges: src_coords row 1: y is nan; expected finite coordinates in metres");
  CHECK(message_of([&] { knn_edges(good, {.k = -1}); }) == "knn_edges: k: is -1; expected k >= 0");
  const std::vector<Index> members{1};
  CHECK(message_of([&] { fully_connected_edges(bad_y, members); }) ==
        "fully_connected_edges: coords row 1: is (1.000000, nan); expected finite coordinates in metres");
}

TEST_CASE("zero and one node") {
  const Coordinates none(0, 2);
  const Coordinates one = points({{7, -3}});
  for (const bool grid : {false, true}) {
    CAPTURE(grid);
    auto run = [&](const Coordinates& s, const Coordinates& d) {
      return grid ? radius_edges(s, d, {.radius = 1.0}) : radius_edges_brute_force(s, d, {.radius = 1.0});
    };
    CHECK(run(none, none).num_edges() == 0);
    CHECK(run(none, one).num_edges() == 0);
    CHECK(run(one, none).num_edges() == 0);
    CHECK(pairs_of(run(one, one)) == Pairs{{0, 0}});
    CHECK(run(none, none).num_dst == 0);
  }
  CHECK(radius_edges(one, {.radius = 1.0}).num_edges() == 0);
  CHECK(pairs_of(radius_edges(one, {.radius = 1.0}, SelfLoops::included)) == Pairs{{0, 0}});
  CHECK(knn_edges(none, one, {.k = 3}).num_edges() == 0);
  CHECK(pairs_of(knn_edges(one, {.k = 3}, SelfLoops::included)) == Pairs{{0, 0}});
  CHECK(fully_connected_edges(none, {}).num_edges() == 0);
  const std::vector<Index> just0{0};
  CHECK(fully_connected_edges(one, just0).num_edges() == 0);
  CHECK(pairs_of(fully_connected_edges(one, just0, SelfLoops::included)) == Pairs{{0, 0}});
}

TEST_CASE("fully connected edges over a subset") {
  const Coordinates c = points({{0, 0}, {9, 9}, {3, 4}, {9, 9}, {0, 4}});
  const std::vector<Index> subset{4, 0, 2};
  const EdgeList e = fully_connected_edges(c, subset);
  CHECK(e.num_src == 5);
  CHECK(e.num_dst == 5);
  CHECK(pairs_of(e) == Pairs{{2, 0}, {4, 0}, {0, 2}, {4, 2}, {0, 4}, {2, 4}});
  CHECK(e.distance == std::vector<double>{5, 4, 5, 3, 4, 3});
  const EdgeList l1 = fully_connected_edges(c, subset, SelfLoops::included, Metric::l1);
  CHECK(l1.num_edges() == 9);
  CHECK(l1.distance == std::vector<double>{0, 7, 4, 7, 0, 3, 4, 3, 0});
  const std::vector<Index> repeated{1, 3, 1};
  CHECK(message_of([&] { fully_connected_edges(c, repeated); }) ==
        "fully_connected_edges: subset: lists node 1 twice; expected unique indices");
  const std::vector<Index> outside{0, 5};
  CHECK(message_of([&] { fully_connected_edges(c, outside); }) ==
        "fully_connected_edges: subset[1]: is 5; expected a node index in [0, 5)");
}

TEST_CASE("block fully connected edges: every pair inside a block, none across, optionally within a radius") {
  // Blocks {0, 1, 2}, {} and {3, 4}. Row 2 is 5 m from row 0 and 4 m from row 1; rows 3 and 4 are 3 m apart.
  const Coordinates c = points({{0, 0}, {3, 0}, {3, 4}, {0, 0}, {0, 3}});
  const RowBlocks blocks = RowBlocks::from_sizes(std::vector<Index>{3, 0, 2});
  CHECK(blocks.offsets == std::vector<Index>{0, 3, 3, 5});
  CHECK(blocks.num_blocks() == 3);
  const EdgeList e = block_fully_connected_edges(c, blocks);
  CHECK(pairs_of(e) == Pairs{{1, 0}, {2, 0}, {0, 1}, {2, 1}, {0, 2}, {1, 2}, {4, 3}, {3, 4}});
  CHECK(e.distance == std::vector<double>{3, 5, 3, 4, 5, 4, 3, 3});
  // Within 4 m (inclusive: the 4 m pair stays, the 5 m pair goes); L1 makes 0 <-> 2 7 m long.
  CHECK(pairs_of(block_fully_connected_edges(c, blocks, 4.0)) == Pairs{{1, 0}, {0, 1}, {2, 1}, {1, 2}, {4, 3}, {3, 4}});
  const EdgeList loops = block_fully_connected_edges(c, blocks, 3.0, SelfLoops::included, Metric::l1);
  CHECK(pairs_of(loops) == Pairs{{0, 0}, {1, 0}, {0, 1}, {1, 1}, {2, 2}, {3, 3}, {4, 3}, {3, 4}, {4, 4}});
  CHECK(loops.metric == Metric::l1);
  CHECK(block_fully_connected_edges(Coordinates(0, 2), RowBlocks{}).num_edges() == 0);

  CHECK(message_of([&] { block_fully_connected_edges(c, RowBlocks{.offsets = {0, 3, 4}}); }) ==
        "block_fully_connected_edges: blocks.offsets[2]: is 4; expected the number of rows, 5");
  CHECK(message_of([&] { block_fully_connected_edges(c, RowBlocks{.offsets = {0, 3, 2, 5}}); }) ==
        "block_fully_connected_edges: blocks.offsets[2]: is 2, smaller than the previous offset 3; expected "
        "non-decreasing offsets");
  CHECK(message_of([&] { block_fully_connected_edges(c, RowBlocks{.offsets = {1, 5}}); }) ==
        "block_fully_connected_edges: blocks.offsets[0]: is 1; expected 0");
  CHECK(message_of([&] { block_fully_connected_edges(c, RowBlocks{}); }) ==
        "block_fully_connected_edges: blocks.offsets: is empty; expected at least {0, 5}");
  CHECK(message_of([&] { block_fully_connected_edges(c, blocks, -1.0); }) ==
        "block_fully_connected_edges: radius_m: is -1.000000; expected a finite length >= 0 in metres");
  Coordinates bad = c;
  bad(4, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK(message_of([&] { block_fully_connected_edges(bad, blocks); }) ==
        "block_fully_connected_edges: coords row 4: y is nan; expected finite coordinates in metres");
}

TEST_CASE("k nearest: k per destination, ties broken by the lower index") {
  // Sources at distances 2, 1, 2, 1 from the destination at the origin (indices 0..3).
  const Coordinates src = points({{2, 0}, {0, 1}, {0, -2}, {-1, 0}});
  const Coordinates dst = points({{0, 0}, {10, 0}});
  const EdgeList e = knn_edges(src, dst, {.k = 3});
  // dst 0: 1 and 3 (d = 1), then 0 (d = 2, beats 2 by index). dst 1 at (10, 0): 0 (8), 1 (sqrt 101),
  // 2 (sqrt 104); 3 (11) is fourth.
  CHECK(pairs_of(e) == Pairs{{0, 0}, {1, 0}, {3, 0}, {0, 1}, {1, 1}, {2, 1}});
  CHECK(e.distance == std::vector<double>{2, 1, 1, 8, std::sqrt(101.0), std::sqrt(104.0)});
  CHECK(e.dropped_edges == 0);
  CHECK(knn_edges(src, dst, {.k = 10}).num_edges() == 8);
  CHECK(knn_edges(src, dst, {.k = 0}).num_edges() == 0);
  // One set, no self loops, k = 2: 0 -> {1 (sqrt 5), 2 (sqrt 8)}, 1 -> {3 (sqrt 2), 0 (sqrt 5)},
  // 2 -> {3 (sqrt 5), 0 (sqrt 8)}, 3 -> {1 (sqrt 2), 2 (sqrt 5)}.
  const EdgeList one = knn_edges(src, {.k = 2, .metric = Metric::l2});
  CHECK(pairs_of(one) == Pairs{{1, 0}, {2, 0}, {0, 1}, {3, 1}, {0, 2}, {3, 2}, {1, 3}, {2, 3}});
}

TEST_CASE("an edge list becomes a RelationStore, by default without attributes, on request with the distance") {
  const Coordinates src = points({{0, 0}, {3, 4}, {1, 0}});
  const Coordinates dst = points({{0, 0}, {50, 50}, {3, 3}});
  const EdgeList e = radius_edges(src, dst, {.radius = 5.0});
  // dst 0: sources 0 (0), 1 (5), 2 (1); dst 1: none; dst 2: 0 (sqrt 18), 1 (1), 2 (sqrt 13).
  const RelationStore<float> r = to_relation_store<float>(e, DistanceAttribute::metres);
  CHECK(r.num_src() == 3);
  CHECK(r.num_dst() == 3);
  CHECK(std::vector<Index>(r.offsets().begin(), r.offsets().end()) == std::vector<Index>{0, 3, 3, 6});
  CHECK(std::vector<Index>(r.src().begin(), r.src().end()) == std::vector<Index>{0, 1, 2, 0, 1, 2});
  REQUIRE(r.edge_attr().cols() == 1);
  CHECK(r.edge_attr()(1, 0) == 5.0f);
  CHECK(r.edge_attr()(3, 0) == static_cast<float>(std::sqrt(18.0)));
  const RelationStore<double> bare = to_relation_store<double>(e);  // the default: no attribute
  CHECK(bare.edge_attr().cols() == 0);
  CHECK(bare.num_edges() == 6);
  EdgeList shuffled = e;
  std::swap(shuffled.dst[0], shuffled.dst[5]);
  CHECK_THROWS_AS(to_relation_store<float>(shuffled), GraphError);
}
