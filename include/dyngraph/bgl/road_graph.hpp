#pragma once
/// \file
/// RoadGraph: lane segments with a length (metres) and typed adjacency (successor, predecessor, left, right),
/// and the budgeted depth-first reachability ProgD uses for its lane -> agent candidates: from start segments,
/// every segment whose shortest path length (metres, accumulated along successors; left/right moves optional,
/// at their own cost) is within a budget.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/edges/candidate_lists.hpp"
#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::bgl {

/// How segment `to` relates to segment `from` (LaneGCN / lanelet2 vocabulary).
enum class LaneLink : std::uint8_t {
  successor,    ///< `to` continues `from` in the driving direction.
  predecessor,  ///< `to` leads into `from`.
  left,         ///< `to` is the neighbour a permitted lane change to the left reaches.
  right,        ///< Same, to the right.
};
inline constexpr std::size_t num_lane_links = 4;

/// A typed adjacency from -> to.
struct LaneEdge {
  Index from;
  Index to;
  LaneLink link;
};

/// Immutable after construction; const use is safe from many threads. Per link type, the neighbours of a
/// segment are a sorted CSR list. Predecessor links are stored (for the road GCN) but reachability only
/// follows successors and, when enabled, left/right links.
class RoadGraph {
public:
  /// No segments.
  RoadGraph() = default;

  /// `lengths`: metres per segment, finite and >= 0. `edges`: typed links between segments in
  /// [0, lengths.size()); each (from, to, link) at most once. Throws InputError naming the offending entry.
  RoadGraph(std::vector<double> lengths, std::span<const LaneEdge> edges) : lengths_(std::move(lengths)) {
    constexpr std::string_view who = "RoadGraph";
    const Index n = num_segments();
    for (Index s = 0; s < n; ++s)
      dyngraph::detail::check_length(who, "lengths", s, lengths_[static_cast<std::size_t>(s)]);
    for (auto& t : links_) t.offsets.assign(static_cast<std::size_t>(n) + 1, 0);
    for (std::size_t k = 0; k < edges.size(); ++k) {
      const LaneEdge& e = edges[k];
      const auto type = static_cast<std::size_t>(e.link);
      if (type >= num_lane_links)
        dyngraph::detail::throw_argument_error(who, {"edges[", k, "].link"}, {"is not a LaneLink value"});
      for (const Index v : {e.from, e.to}) {
        if (v < 0 || v >= n)
          dyngraph::detail::throw_argument_error(who, {"edges[", k, "]"},
                                                 {"joins segment ", v, "; expected a segment in [0, ", n, ")"});
      }
      ++links_[type].offsets[static_cast<std::size_t>(e.from) + 1];
    }
    for (auto& t : links_) {
      for (std::size_t i = 1; i < t.offsets.size(); ++i) t.offsets[i] += t.offsets[i - 1];
      t.to.resize(static_cast<std::size_t>(t.offsets.back()));
    }
    std::array<std::vector<Index>, num_lane_links> cursor;
    for (std::size_t type = 0; type < num_lane_links; ++type)
      cursor[type].assign(links_[type].offsets.begin(), links_[type].offsets.end() - 1);
    for (const LaneEdge& e : edges) {
      const auto type = static_cast<std::size_t>(e.link);
      links_[type].to[static_cast<std::size_t>(cursor[type][static_cast<std::size_t>(e.from)]++)] = e.to;
    }
    for (std::size_t type = 0; type < num_lane_links; ++type) {
      Links& t = links_[type];
      for (Index s = 0; s < n; ++s) {
        const auto first = t.to.begin() + t.offsets[static_cast<std::size_t>(s)];
        const auto last = t.to.begin() + t.offsets[static_cast<std::size_t>(s) + 1];
        std::sort(first, last);
        const auto repeat = std::adjacent_find(first, last);
        if (repeat != last)
          dyngraph::detail::throw_argument_error(who, {"edges"},
                                                 {"link ", link_name(static_cast<LaneLink>(type)), " ", s, " -> ",
                                                  *repeat, " is listed twice; expected each (from, to, link) once"});
      }
    }
  }

  Index num_segments() const { return static_cast<Index>(lengths_.size()); }
  /// Length of segment s in metres.
  double length(Index s) const { return lengths_[static_cast<std::size_t>(s)]; }
  /// Segments linked from s by `link`, ascending (a view into this graph).
  std::span<const Index> neighbours(Index s, LaneLink link) const {
    const Links& t = links_[static_cast<std::size_t>(link)];
    const auto first = static_cast<std::size_t>(t.offsets[static_cast<std::size_t>(s)]);
    const auto last = static_cast<std::size_t>(t.offsets[static_cast<std::size_t>(s) + 1]);
    return std::span<const Index>(t.to).subspan(first, last - first);
  }
  /// Number of links of one type.
  Index num_links(LaneLink link) const { return static_cast<Index>(links_[static_cast<std::size_t>(link)].to.size()); }

  static constexpr std::string_view link_name(LaneLink l) {
    constexpr std::array<std::string_view, num_lane_links> names{"successor", "predecessor", "left", "right"};
    return names[static_cast<std::size_t>(l)];
  }

private:
  struct Links {
    std::vector<Index> offsets{0};
    std::vector<Index> to;
  };
  std::vector<double> lengths_;
  std::array<Links, num_lane_links> links_{};
};

/// Settings of the reachability search.
struct ReachOptions {
  /// None (the default): lane changes are not followed. A value: a left or right move costs this many metres
  /// (finite, >= 0) and consumes no segment length.
  std::optional<double> lane_change_cost = std::nullopt;
};

/// Segments reached, ascending, each with its path length in metres (the shortest over all allowed paths).
struct Reachable {
  std::vector<Index> segments;
  std::vector<double> cost;
};

namespace detail {

/// Depth-first search with pruning on the best path length found so far: a segment is expanded again when
/// a later path reaches it more cheaply, so the result is exactly the set of segments whose shortest path
/// length is <= budget, whatever the visiting order. Path length: a start segment costs 0; moving from u to a
/// successor adds length(u) (u is driven through); a lane change adds lane_change_cost. Label-correcting:
/// worst case exponential on adversarial graphs, near-linear on road graphs within a driving budget.
/// Reusable workspace; not thread-safe (one per thread).
class BudgetedDfs {
public:
  void run(const RoadGraph& g, std::span<const Index> starts, double budget, const ReachOptions& options,
           Reachable& out) {
    const Index n = g.num_segments();
    if (static_cast<Index>(best_.size()) != n) best_.assign(static_cast<std::size_t>(n), kUnreached);
    auto relax = [&](Index v, double c) {
      double& b = best_[static_cast<std::size_t>(v)];
      if (c > budget || !(c < b)) return;
      if (b == kUnreached) touched_.push_back(v);
      b = c;
      stack_.push_back({v, c});
    };
    for (auto it = starts.rbegin(); it != starts.rend(); ++it) relax(*it, 0.0);
    while (!stack_.empty()) {
      const auto [u, c] = stack_.back();
      stack_.pop_back();
      if (c > best_[static_cast<std::size_t>(u)]) continue;  // a cheaper path to u was found after this push
      // Pushed in reverse so the first successor is explored first (depth-first, in index order).
      if (options.lane_change_cost) {
        const double lc = c + *options.lane_change_cost;
        for (const LaneLink side : {LaneLink::right, LaneLink::left}) {
          const auto nb = g.neighbours(u, side);
          for (auto v = nb.rbegin(); v != nb.rend(); ++v) relax(*v, lc);
        }
      }
      const double through = c + g.length(u);
      const auto succ = g.neighbours(u, LaneLink::successor);
      for (auto v = succ.rbegin(); v != succ.rend(); ++v) relax(*v, through);
    }
    std::sort(touched_.begin(), touched_.end());
    out.segments.assign(touched_.begin(), touched_.end());
    out.cost.resize(touched_.size());
    for (std::size_t k = 0; k < touched_.size(); ++k) {
      out.cost[k] = best_[static_cast<std::size_t>(touched_[k])];
      best_[static_cast<std::size_t>(touched_[k])] = kUnreached;
    }
    touched_.clear();
  }

private:
  static constexpr double kUnreached = std::numeric_limits<double>::infinity();
  struct Item {
    Index segment;
    double cost;
  };
  std::vector<double> best_;
  std::vector<Index> touched_;
  std::vector<Item> stack_;
};

inline void check_reach_arguments(std::string_view who, const RoadGraph& g, std::span<const Index> starts,
                                  const ReachOptions& options) {
  if (options.lane_change_cost) dyngraph::detail::check_length(who, "lane_change_cost", *options.lane_change_cost);
  for (std::size_t k = 0; k < starts.size(); ++k) {
    if (starts[k] < 0 || starts[k] >= g.num_segments())
      dyngraph::detail::throw_argument_error(who, {"starts[", k, "]"},
                                             {"is ", starts[k], "; expected a segment in [0, ", g.num_segments(), ")"});
  }
}

}  // namespace detail

/// Every segment reachable from `starts` (any order, repeats allowed) with path length <= `budget` metres
/// (inclusive; see detail::BudgetedDfs for the path-length rule). Returns segments ascending with their
/// shortest path lengths. Throws InputError on a start outside the graph or a negative / non-finite budget or
/// lane-change cost.
inline Reachable reachable_within(const RoadGraph& g, std::span<const Index> starts, double budget,
                                  const ReachOptions& options = {}) {
  constexpr std::string_view who = "reachable_within";
  dyngraph::detail::check_length(who, "budget", budget);
  detail::check_reach_arguments(who, g, starts, options);
  Reachable out;
  detail::BudgetedDfs dfs;
  dfs.run(g, starts, budget, options, out);
  return out;
}

/// ProgD's DFS candidates for many agents at once: list i of the result holds the segments reachable from
/// list i of `starts` (CSR lists of start segments, one per agent) within `budgets[i]` metres, ascending.
/// Feed the result to candidate_radius_edges as the lane -> agent candidate lists. Throws InputError on
/// malformed start lists, a budgets size other than the number of lists, or a bad budget.
inline CandidateLists reachable_lists(const RoadGraph& g, const CandidateLists& starts, std::span<const double> budgets,
                                      const ReachOptions& options = {}) {
  constexpr std::string_view who = "reachable_lists";
  const Index lists = starts.num_lists();
  if (static_cast<Index>(budgets.size()) != lists)
    dyngraph::detail::throw_argument_error(
        who, {"budgets"}, {"has ", budgets.size(), " entries; expected ", lists, " (one per start list)"});
  if (!starts.offsets.empty())
    dyngraph::detail::check_candidate_lists(who, starts.offsets, starts.indices, lists, g.num_segments());
  for (Index i = 0; i < lists; ++i)
    dyngraph::detail::check_length(who, "budgets", i, budgets[static_cast<std::size_t>(i)]);
  detail::check_reach_arguments(who, g, {}, options);
  CandidateLists out;
  out.offsets.reserve(static_cast<std::size_t>(lists) + 1);
  out.offsets.push_back(0);
  detail::BudgetedDfs dfs;
  Reachable r;
  for (Index i = 0; i < lists; ++i) {
    dfs.run(g, starts.list(i), budgets[static_cast<std::size_t>(i)], options, r);
    out.indices.insert(out.indices.end(), r.segments.begin(), r.segments.end());
    out.offsets.push_back(static_cast<Index>(out.indices.size()));
  }
  return out;
}

}  // namespace dyngraph::bgl
