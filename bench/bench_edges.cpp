// Edge-builder benchmarks on a synthetic road scene at realistic density: lane nodes every 2 m along the lanes
// of a street grid (80 m blocks, 4 lanes of 3.5 m per street), the map growing with the lane-node count
// (about 20 m^2 of map per lane node), agents on lanes, candidate lists from the road-graph DFS (40 m budget,
// lane changes allowed). Compares the grid-accelerated radius builder with brute
// force (and with a nanoflann KD-tree, the alternative index), and the candidate-restricted builder with the
// brute-force radius test it replaces. Arguments: agents, lane nodes.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <utility>
#include <vector>

#include <nanoflann.hpp>

#include "dyngraph/bgl/road_graph.hpp"
#include "dyngraph/edges.hpp"
#include "dyngraph/parallel/allocator.hpp"

using namespace dyngraph;

namespace {

// Keep freed blocks in the heap between iterations (glibc would otherwise hand blocks above its adaptive mmap
// threshold back to the kernel, and every iteration would pay first-touch page faults for its output: up to 7x
// on this VM, depending on which benchmark ran before). Timings then measure the builders, not the allocator.
[[maybe_unused]] const bool allocator_tuned = dyngraph::parallel::keep_freed_memory_in_process();

constexpr double kRadius = 20.0;       // metres, agent <- lane context radius (L2)
constexpr double kLaneAgentL1 = 15.0;  // metres, ProgD's lane->agent L1 threshold
constexpr double kDfsBudget = 40.0;    // metres: ~3 s at 10 m/s plus a 10 m margin
constexpr double kLaneChange = 5.0;    // metres charged per lane change in the DFS

struct Scene {
  Coordinates lanes;
  bgl::RoadGraph roads;
  Coordinates agents;
  CandidateLists starts;      // per agent: its nearest lane node
  CandidateLists candidates;  // per agent: the DFS candidates (reachable within kDfsBudget)
};

// Lane nodes every 2 m on straight lanes; lanes with a negative offset drive towards +x (or +y), the others
// towards -x (-y). Successors follow the driving direction, neighbours in the same direction are left/right
// lane changes, and at each crossing the nodes nearest to it link to each other (turns).
void street_grid(Index n, Coordinates& nodes, bgl::RoadGraph& roads) {
  constexpr double block = 80.0, spacing = 2.0;
  constexpr double offsets[] = {-5.25, -1.75, 1.75, 5.25};
  const double side = std::sqrt(20.0 * static_cast<double>(n));
  // ceil: 4 lanes x 2 directions x streets x side / spacing >= side^2 / 20 = n nodes fit on the map.
  const Index streets = std::max<Index>(1, static_cast<Index>(std::ceil(side / block)));
  nodes.resize(n, 2);
  std::vector<bgl::LaneEdge> links;
  std::vector<Index> axis(static_cast<std::size_t>(n));
  Index k = 0;
  for (Index s = 0; s < streets && k < n; ++s) {
    const double centre = block * (static_cast<double>(s) + 0.5);
    for (int dir = 0; dir < 2 && k < n; ++dir) {
      Index previous_lane_first = -1;
      for (int lane = 0; lane < 4 && k < n; ++lane) {
        const Index first = k;
        for (double t = 0.0; t < side && k < n; t += spacing, ++k) {
          nodes(k, dir) = t;
          nodes(k, 1 - dir) = centre + offsets[lane];
          axis[static_cast<std::size_t>(k)] = dir;
          if (k > first) {
            const bool forward = offsets[lane] < 0.0;
            links.push_back({forward ? k - 1 : k, forward ? k : k - 1, bgl::LaneLink::successor});
          }
        }
        // Lane changes between the two lanes of one direction (lanes 0-1 and 2-3), node by node.
        if (lane % 2 == 1) {
          for (Index a = previous_lane_first, b = first; a < first && b < k; ++a, ++b) {
            links.push_back({a, b, bgl::LaneLink::left});
            links.push_back({b, a, bgl::LaneLink::right});
          }
        }
        previous_lane_first = first;
      }
    }
  }
  // Turns: node pairs of crossing lanes within 1.5 m of each other.
  const EdgeList near = radius_edges(nodes, {.radius = 1.5});
  for (Index e = 0; e < near.num_edges(); ++e) {
    const Index a = near.src[static_cast<std::size_t>(e)], b = near.dst[static_cast<std::size_t>(e)];
    if (axis[static_cast<std::size_t>(a)] != axis[static_cast<std::size_t>(b)])
      links.push_back({a, b, bgl::LaneLink::successor});
  }
  roads = bgl::RoadGraph(std::vector<double>(static_cast<std::size_t>(n), spacing), links);
}

CandidateLists as_lists(const EdgeList& e) {
  CandidateLists out;
  out.offsets.assign(static_cast<std::size_t>(e.num_dst) + 1, 0);
  for (const Index d : e.dst) ++out.offsets[static_cast<std::size_t>(d) + 1];
  for (std::size_t i = 1; i < out.offsets.size(); ++i) out.offsets[i] += out.offsets[i - 1];
  out.indices = e.src;
  return out;
}

const Scene& scene(Index num_agents, Index num_lanes) {
  static std::map<std::pair<Index, Index>, std::unique_ptr<Scene>> cache;
  auto& slot = cache[{num_agents, num_lanes}];
  if (slot) return *slot;
  slot = std::make_unique<Scene>();
  street_grid(num_lanes, slot->lanes, slot->roads);
  std::mt19937_64 rng(static_cast<std::uint64_t>(num_agents * 1000003 + num_lanes));
  std::uniform_int_distribution<Index> pick(0, num_lanes - 1);
  std::uniform_real_distribution<double> jitter(-0.5, 0.5);
  slot->agents.resize(num_agents, 2);
  for (Index i = 0; i < num_agents; ++i) {
    const Index l = pick(rng);
    slot->agents(i, 0) = slot->lanes(l, 0) + jitter(rng);
    slot->agents(i, 1) = slot->lanes(l, 1) + jitter(rng);
  }
  slot->starts = as_lists(radius_edges(slot->lanes, slot->agents, {.radius = 3.0, .max_neighbors = 1}));
  const std::vector<double> budgets(static_cast<std::size_t>(num_agents), kDfsBudget);
  slot->candidates = bgl::reachable_lists(slot->roads, slot->starts, budgets, {.lane_change_cost = kLaneChange});
  return *slot;
}

void report(benchmark::State& state, const Scene& s, Index edges) {
  state.counters["edges"] = static_cast<double>(edges);
  state.counters["edges_per_agent"] = static_cast<double>(edges) / static_cast<double>(s.agents.rows());
  state.counters["candidates_per_agent"] =
      static_cast<double>(s.candidates.indices.size()) / static_cast<double>(s.agents.rows());
}

void BM_radius_grid(benchmark::State& state) {
  const Scene& s = scene(state.range(0), state.range(1));
  Index edges = 0;
  for (auto _ : state) {
    EdgeList e = radius_edges(s.lanes, s.agents, {.radius = kRadius});
    edges = e.num_edges();
    benchmark::DoNotOptimize(e.src.data());
  }
  report(state, s, edges);
}

void BM_radius_prebuilt_grid(benchmark::State& state) {  // the lane grid built once per scenario, reused
  const Scene& s = scene(state.range(0), state.range(1));
  const UniformGrid grid(s.lanes, kRadius);
  Index edges = 0;
  for (auto _ : state) {
    EdgeList e = radius_edges(grid, s.agents, {.radius = kRadius});
    edges = e.num_edges();
    benchmark::DoNotOptimize(e.src.data());
  }
  report(state, s, edges);
}

void BM_radius_brute_force(benchmark::State& state) {
  const Scene& s = scene(state.range(0), state.range(1));
  Index edges = 0;
  for (auto _ : state) {
    EdgeList e = radius_edges_brute_force(s.lanes, s.agents, {.radius = kRadius});
    edges = e.num_edges();
    benchmark::DoNotOptimize(e.src.data());
  }
  report(state, s, edges);
}

// The alternative index: a nanoflann KD-tree (built per call, like the grid), radius search with the squared
// radius nanoflann's L2 adaptor expects, unsorted results sorted by index afterwards for the same output order.
struct LaneCloud {
  const Coordinates* points;
  std::size_t kdtree_get_point_count() const { return static_cast<std::size_t>(points->rows()); }
  double kdtree_get_pt(std::size_t i, std::size_t dim) const {
    return (*points)(static_cast<Index>(i), static_cast<Index>(dim));
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};

void BM_radius_kdtree(benchmark::State& state) {
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, LaneCloud>, LaneCloud, 2,
                                                   std::uint32_t>;
  const Scene& s = scene(state.range(0), state.range(1));
  Index edges = 0;
  for (auto _ : state) {
    const LaneCloud cloud{&s.lanes};
    const Tree tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    std::vector<std::pair<std::uint32_t, double>> hits;
    edges = 0;
    for (Index a = 0; a < s.agents.rows(); ++a) {
      const double q[2] = {s.agents(a, 0), s.agents(a, 1)};
      hits.clear();
      tree.radiusSearch(q, kRadius * kRadius, hits, nanoflann::SearchParams(32, 0.0f, false));
      std::sort(hits.begin(), hits.end());
      edges += static_cast<Index>(hits.size());
    }
    benchmark::DoNotOptimize(edges);
  }
  report(state, s, edges);
}

void BM_candidate_radius(benchmark::State& state) {
  const Scene& s = scene(state.range(0), state.range(1));
  Index edges = 0;
  for (auto _ : state) {
    EdgeList e = candidate_radius_edges(s.lanes, s.agents, s.candidates,
                                        {.radius = kLaneAgentL1, .metric = Metric::l1});
    edges = e.num_edges();
    benchmark::DoNotOptimize(e.src.data());
  }
  report(state, s, edges);
}

void BM_candidate_brute_force(benchmark::State& state) {  // what the candidate lists save: every lane node tested
  const Scene& s = scene(state.range(0), state.range(1));
  Index edges = 0;
  for (auto _ : state) {
    EdgeList e = radius_edges_brute_force(s.lanes, s.agents, {.radius = kLaneAgentL1, .metric = Metric::l1});
    edges = e.num_edges();
    benchmark::DoNotOptimize(e.src.data());
  }
  report(state, s, edges);
}

void BM_candidate_grid(benchmark::State& state) {  // the same L1 edges from the grid, without candidate lists
  const Scene& s = scene(state.range(0), state.range(1));
  Index edges = 0;
  for (auto _ : state) {
    EdgeList e = radius_edges(s.lanes, s.agents, {.radius = kLaneAgentL1, .metric = Metric::l1});
    edges = e.num_edges();
    benchmark::DoNotOptimize(e.src.data());
  }
  report(state, s, edges);
}

void BM_dfs_candidates(benchmark::State& state) {  // the preprocessing that produces the candidate lists
  const Scene& s = scene(state.range(0), state.range(1));
  const std::vector<double> budgets(static_cast<std::size_t>(s.agents.rows()), kDfsBudget);
  for (auto _ : state) {
    CandidateLists c = bgl::reachable_lists(s.roads, s.starts, budgets, {.lane_change_cost = kLaneChange});
    benchmark::DoNotOptimize(c.indices.data());
  }
  report(state, s, 0);
}

// agents x lane nodes: the full grid {10, 100, 1000, 10000} x {1k, 10k, 100k}, plus 2000 and 5000 agents and a
// 50k map for the doubling ratios (same map, twice the agents; and twice the whole scene).
void accelerated_args(benchmark::internal::Benchmark* b) {
  for (const Index lanes : {1000, 10000, 100000})
    for (const Index agents : {10, 100, 1000, 10000}) b->Args({agents, lanes});
  for (const Index agents : {2000, 5000}) b->Args({agents, 100000});
  for (const Index agents : {1000, 5000}) b->Args({agents, 50000});
  b->Unit(benchmark::kMillisecond);
}

// Brute force: 10000 x 100k (1e9 pair tests, seconds per call) runs a single iteration.
void brute_force_args(benchmark::internal::Benchmark* b) {
  for (const Index lanes : {1000, 10000, 100000})
    for (const Index agents : {10, 100, 1000}) b->Args({agents, lanes});
  b->Unit(benchmark::kMillisecond);
}
void brute_force_largest(benchmark::internal::Benchmark* b) {
  b->Args({10000, 100000})->Iterations(1)->Unit(benchmark::kMillisecond);
}

}  // namespace

BENCHMARK(BM_radius_grid)->Apply(accelerated_args);
BENCHMARK(BM_radius_prebuilt_grid)->Apply(accelerated_args);
BENCHMARK(BM_radius_kdtree)->Apply(accelerated_args);
BENCHMARK(BM_radius_brute_force)->Apply(brute_force_args);
BENCHMARK(BM_radius_brute_force)->Apply(brute_force_largest);
BENCHMARK(BM_candidate_radius)->Apply(accelerated_args);
BENCHMARK(BM_candidate_grid)->Apply(accelerated_args);
BENCHMARK(BM_candidate_brute_force)->Apply(brute_force_args);
BENCHMARK(BM_candidate_brute_force)->Apply(brute_force_largest);
BENCHMARK(BM_dfs_candidates)->Apply(accelerated_args);
