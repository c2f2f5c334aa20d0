// The accelerated and candidate-restricted builders against brute force, and the brute-force caps and k-nearest
// against independent re-implementations in this file, on random inputs over many seeds.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "dyngraph/edges.hpp"

using namespace dyngraph;

namespace {

enum class Layout { uniform, clustered, duplicates, lattice };

// N points of a layout. The lattice puts points on integer coordinates, so integer radii (5 = |(3, 4)|) and L1
// radii are hit exactly by many pairs.
Coordinates random_points(std::mt19937_64& rng, Index n, Layout layout, double extent) {
  Coordinates c(n, 2);
  std::uniform_real_distribution<double> u(-extent, extent);
  std::normal_distribution<double> g(0.0, extent * 0.01);
  std::uniform_int_distribution<int> lattice(-12, 12);
  std::vector<std::pair<double, double>> centres(4), pool(5);
  for (auto& p : centres) p = {u(rng), u(rng)};
  for (auto& p : pool) p = {u(rng), u(rng)};
  for (Index i = 0; i < n; ++i) {
    switch (layout) {
      case Layout::uniform:
        c(i, 0) = u(rng);
        c(i, 1) = u(rng);
        break;
      case Layout::clustered: {
        const auto& ctr = centres[rng() % centres.size()];
        c(i, 0) = ctr.first + g(rng);
        c(i, 1) = ctr.second + g(rng);
        break;
      }
      case Layout::duplicates: {
        const auto& p = pool[rng() % pool.size()];
        c(i, 0) = p.first;
        c(i, 1) = p.second;
        break;
      }
      case Layout::lattice:
        c(i, 0) = lattice(rng);
        c(i, 1) = lattice(rng);
        break;
    }
  }
  return c;
}

struct Edge {
  Index src, dst;
  double distance;
  bool operator==(const Edge&) const = default;
};

std::vector<Edge> edges_of(const EdgeList& e) {
  REQUIRE(e.src.size() == e.dst.size());
  REQUIRE(e.src.size() == e.distance.size());
  std::vector<Edge> out;
  for (std::size_t k = 0; k < e.src.size(); ++k) out.push_back({e.src[k], e.dst[k], e.distance[k]});
  return out;
}

// Independent reference: every pair (s, d) passing `accept`, per destination the `cap` closest (ties by index),
// listed by (dst, src). Returns the number of dropped edges through `dropped`.
template <class Accept>
std::vector<Edge> reference(const Coordinates& src, const Coordinates& dst, Metric m, std::optional<Index> cap,
                            Accept accept, Index& dropped) {
  std::vector<Edge> out;
  dropped = 0;
  for (Index d = 0; d < dst.rows(); ++d) {
    std::vector<Edge> in;
    for (Index s = 0; s < src.rows(); ++s) {
      const double dx = dst(d, 0) - src(s, 0);
      const double dy = dst(d, 1) - src(s, 1);
      const double dist = m == Metric::l1 ? std::abs(dx) + std::abs(dy) : std::sqrt(dx * dx + dy * dy);
      if (accept(s, d, dist)) in.push_back({s, d, dist});
    }
    std::sort(in.begin(), in.end(), [](const Edge& a, const Edge& b) {
      return a.distance != b.distance ? a.distance < b.distance : a.src < b.src;
    });
    if (cap && static_cast<Index>(in.size()) > *cap) {
      dropped += static_cast<Index>(in.size()) - *cap;
      in.resize(static_cast<std::size_t>(*cap));
    }
    std::sort(in.begin(), in.end(), [](const Edge& a, const Edge& b) { return a.src < b.src; });
    out.insert(out.end(), in.begin(), in.end());
  }
  return out;
}

void check_same(const EdgeList& a, const EdgeList& b) {
  CHECK(a.num_src == b.num_src);
  CHECK(a.num_dst == b.num_dst);
  CHECK(a.dropped_edges == b.dropped_edges);
  CHECK(a.capped_destinations == b.capped_destinations);
  CHECK(edges_of(a) == edges_of(b));
}

struct Case {
  Index ns, nd;
  Layout layout;
  double extent, radius;
};

Case random_case(std::mt19937_64& rng, unsigned seed) {
  const Layout layout = static_cast<Layout>(seed % 4);
  const Index ns = static_cast<Index>(rng() % 120);  // includes 0 and 1 now and then
  const Index nd = static_cast<Index>(rng() % 60);
  const double extent = layout == Layout::lattice ? 12.0 : std::pow(10.0, static_cast<double>(rng() % 5));
  // Radii from 0 through tiny to far beyond the extent; integers on the lattice.
  static const double scales[] = {0.0, 1e-9, 0.01, 0.1, 0.3, 1.0, 3.0, 1e6};
  const double radius =
      layout == Layout::lattice ? static_cast<double>(rng() % 10) : extent * scales[rng() % std::size(scales)];
  return {ns, nd, layout, extent, radius};
}

}  // namespace

TEST_CASE("grid radius edges equal brute force: two sets, one set, both metrics and boundaries, with and without a cap") {
  for (unsigned seed = 0; seed < 400; ++seed) {
    std::mt19937_64 rng(seed);
    const Case c = random_case(rng, seed);
    const Coordinates src = random_points(rng, c.ns, c.layout, c.extent);
    const Coordinates dst = random_points(rng, c.nd, c.layout, c.extent);
    for (const Metric m : {Metric::l2, Metric::l1}) {
      for (const Boundary boundary : {Boundary::inclusive, Boundary::strict}) {
        for (const std::optional<Index> cap : {std::optional<Index>{}, std::optional<Index>{3}}) {
          CAPTURE(seed);
          CAPTURE(c.radius);
          CAPTURE(metric_name(m));
          CAPTURE(boundary == Boundary::strict);
          const RadiusOptions o{.radius = c.radius, .metric = m, .max_neighbors = cap, .boundary = boundary};
          const EdgeList brute = radius_edges_brute_force(src, dst, o);
          check_same(radius_edges(src, dst, o), brute);
          // A prebuilt grid of any cell size gives the same edges.
          for (const double cell : {0.0, 0.1 * c.extent, 3.0 * c.radius})
            check_same(radius_edges(UniformGrid(src, cell), dst, o), brute);
          for (const SelfLoops loops : {SelfLoops::excluded, SelfLoops::included}) {
            check_same(radius_edges(src, o, loops), radius_edges_brute_force(src, o, loops));
          }
          // The brute force itself against the independent reference.
          const auto inside = [&](double d) { return boundary == Boundary::strict ? d < c.radius : d <= c.radius; };
          Index dropped = 0;
          const auto ref = reference(src, dst, m, cap, [&](Index, Index, double d) { return inside(d); }, dropped);
          CHECK(edges_of(brute) == ref);
          CHECK(brute.dropped_edges == dropped);
          Index dropped_one = 0;
          const auto ref_one = reference(
              src, src, m, cap, [&](Index s, Index d, double dist) { return s != d && inside(dist); }, dropped_one);
          CHECK(edges_of(radius_edges_brute_force(src, o)) == ref_one);
        }
      }
    }
  }
}

TEST_CASE("lattice points exactly on the radius are found by the grid as by brute force") {
  // Every lattice point at L2 distance exactly 5 or L1 distance exactly 7 from the centre must be an edge.
  Coordinates src(0, 2);
  std::vector<std::pair<double, double>> pts;
  for (int x = -8; x <= 8; ++x)
    for (int y = -8; y <= 8; ++y) pts.emplace_back(1000.0 + x, -2000.0 + y);
  src.resize(static_cast<Index>(pts.size()), 2);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    src(static_cast<Index>(i), 0) = pts[i].first;
    src(static_cast<Index>(i), 1) = pts[i].second;
  }
  Coordinates dst(1, 2);
  dst << 1000.0, -2000.0;
  const EdgeList l2 = radius_edges(src, dst, {.radius = 5.0});
  // Lattice points with x^2 + y^2 <= 25: 81 (Gauss circle count N(5)).
  CHECK(l2.num_edges() == 81);
  CHECK(std::count(l2.distance.begin(), l2.distance.end(), 5.0) == 12);
  const EdgeList l1 = radius_edges(src, dst, {.radius = 7.0, .metric = Metric::l1});
  // |x| + |y| <= 7: 2 * 7 * 8 + 1 = 113 points, 28 of them exactly on the diamond.
  CHECK(l1.num_edges() == 113);
  CHECK(std::count(l1.distance.begin(), l1.distance.end(), 7.0) == 28);
  // The strict rule drops exactly the points on the circle and on the diamond.
  CHECK(radius_edges(src, dst, {.radius = 5.0, .boundary = Boundary::strict}).num_edges() == 81 - 12);
  CHECK(radius_edges(src, dst, {.radius = 7.0, .metric = Metric::l1, .boundary = Boundary::strict}).num_edges() ==
        113 - 28);
}

TEST_CASE("candidate-restricted radius equals brute force filtered to the candidates") {
  for (unsigned seed = 0; seed < 300; ++seed) {
    std::mt19937_64 rng(seed * 7919u + 1u);
    const Case c = random_case(rng, seed);
    const Coordinates src = random_points(rng, c.ns, c.layout, c.extent);
    const Coordinates dst = random_points(rng, c.nd, c.layout, c.extent);
    // Random candidate lists (some empty, some all sources), shuffled, as a membership table for the oracle.
    std::vector<Index> offsets{0}, indices;
    std::vector<std::vector<char>> member(static_cast<std::size_t>(c.nd), std::vector<char>(static_cast<std::size_t>(c.ns), 0));
    for (Index d = 0; d < c.nd; ++d) {
      const unsigned kind = static_cast<unsigned>(rng() % 4);
      std::vector<Index> list;
      for (Index s = 0; s < c.ns; ++s) {
        const bool take = kind == 0 ? false : kind == 1 ? true : (rng() % 3 == 0);
        if (take) list.push_back(s);
      }
      std::shuffle(list.begin(), list.end(), rng);
      for (const Index s : list) member[static_cast<std::size_t>(d)][static_cast<std::size_t>(s)] = 1;
      indices.insert(indices.end(), list.begin(), list.end());
      offsets.push_back(static_cast<Index>(indices.size()));
    }
    for (const Metric m : {Metric::l1, Metric::l2}) {
      for (const Boundary boundary : {Boundary::inclusive, Boundary::strict}) {
        for (const std::optional<Index> cap : {std::optional<Index>{}, std::optional<Index>{2}}) {
          CAPTURE(seed);
          CAPTURE(boundary == Boundary::strict);
          const RadiusOptions o{.radius = c.radius, .metric = m, .max_neighbors = cap, .boundary = boundary};
          Index dropped = 0;
          const auto ref = reference(src, dst, m, cap, [&](Index s, Index d, double dist) {
            const bool inside = boundary == Boundary::strict ? dist < c.radius : dist <= c.radius;
            return member[static_cast<std::size_t>(d)][static_cast<std::size_t>(s)] && inside;
          }, dropped);
          const EdgeList e = candidate_radius_edges(src, dst, offsets, indices, o);
          CHECK(edges_of(e) == ref);
          CHECK(e.dropped_edges == dropped);
          CHECK(e.num_src == c.ns);
          CHECK(e.num_dst == c.nd);
        }
      }
    }
  }
}

TEST_CASE("k nearest equals the independent reference and the capped radius builder with a huge radius") {
  for (unsigned seed = 0; seed < 200; ++seed) {
    std::mt19937_64 rng(seed + 12345u);
    const Case c = random_case(rng, seed);
    const Coordinates src = random_points(rng, c.ns, c.layout, c.extent);
    const Coordinates dst = random_points(rng, c.nd, c.layout, c.extent);
    const Index k = static_cast<Index>(rng() % 6);
    for (const Metric m : {Metric::l2, Metric::l1}) {
      CAPTURE(seed);
      Index dropped = 0;
      const auto ref = reference(src, dst, m, k, [](Index, Index, double) { return true; }, dropped);
      CHECK(edges_of(knn_edges(src, dst, {.k = k, .metric = m})) == ref);
      const EdgeList capped = radius_edges(src, dst, {.radius = 1e12, .metric = m, .max_neighbors = k});
      CHECK(edges_of(capped) == ref);
      Index dropped_one = 0;
      const auto ref_one = reference(src, src, m, k, [](Index s, Index d, double) { return s != d; }, dropped_one);
      CHECK(edges_of(knn_edges(src, {.k = k, .metric = m})) == ref_one);
    }
  }
}

TEST_CASE("UniformGrid bounds its cell count for tiny radii and visits every point for a covering box") {
  std::mt19937_64 rng(99);
  const Coordinates pts = random_points(rng, 1000, Layout::uniform, 5000.0);
  const UniformGrid grid(pts, 1e-9);
  CHECK(grid.size() == 1000);
  CHECK(grid.cells_x() * grid.cells_y() <= 6 * 1000 + 4);
  std::vector<int> seen(1000, 0);
  grid.for_each_in_box(-1e4, -1e4, 1e4, 1e4, [&](Index i, double x, double y) {
    ++seen[static_cast<std::size_t>(i)];
    CHECK(x == pts(i, 0));
    CHECK(y == pts(i, 1));
  });
  CHECK(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
  int outside = 0;
  grid.for_each_in_box(6000, 6000, 7000, 7000, [&](Index, double, double) { ++outside; });
  CHECK(outside == 0);
  const UniformGrid empty(Coordinates(0, 2), 1.0);
  CHECK(empty.size() == 0);
  const UniformGrid same(Coordinates::Constant(5, 2, 3.0), 0.0);
  CHECK(same.cells_x() * same.cells_y() == 1);
}

TEST_CASE("block fully connected edges equal all pairs filtered to the same block") {
  for (unsigned seed = 0; seed < 200; ++seed) {
    std::mt19937_64 rng(seed + 4242u);
    const Case c = random_case(rng, seed);
    // Random block sizes (empty blocks included) covering the c.ns rows; block_of is the oracle's membership.
    std::vector<Index> sizes, block_of;
    while (static_cast<Index>(block_of.size()) < c.ns) {
      const Index size = std::min<Index>(static_cast<Index>(rng() % 9), c.ns - static_cast<Index>(block_of.size()));
      block_of.insert(block_of.end(), static_cast<std::size_t>(size), static_cast<Index>(sizes.size()));
      sizes.push_back(size);
    }
    const Coordinates pts = random_points(rng, c.ns, c.layout, c.extent);
    const RowBlocks blocks = RowBlocks::from_sizes(sizes);
    for (const Metric m : {Metric::l2, Metric::l1}) {
      for (const std::optional<double> radius : {std::optional<double>{}, std::optional<double>{c.radius}}) {
        for (const SelfLoops loops : {SelfLoops::excluded, SelfLoops::included}) {
          CAPTURE(seed);
          CAPTURE(radius.has_value());
          Index dropped = 0;
          const auto ref = reference(pts, pts, m, std::nullopt, [&](Index s, Index d, double dist) {
            const bool same_block = block_of[static_cast<std::size_t>(s)] == block_of[static_cast<std::size_t>(d)];
            return same_block && (s != d || loops == SelfLoops::included) && (!radius || dist <= *radius);
          }, dropped);
          const EdgeList e = block_fully_connected_edges(pts, blocks, radius, loops, m);
          CHECK(edges_of(e) == ref);
          CHECK(e.num_src == c.ns);
          CHECK(e.num_dst == c.ns);
          CHECK(e.metric == m);
        }
      }
    }
  }
}
