#pragma once
/// \file
/// EdgeList: the result of every edge builder. Edges sorted by destination, then source, each with its distance
/// in metres, plus the count of edges a neighbour cap removed (never a silent truncation).

#include <algorithm>
#include <optional>
#include <utility>
#include <vector>

#include "dyngraph/edges/metric.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Whether the one-set builders (source set == destination set) add the edge d -> d.
enum class SelfLoops { excluded, included };

/// Directed edges src -> dst between a source set of `num_src` points and a destination set of `num_dst`
/// points. Sorted by (dst, src); a (src, dst) pair occurs at most once. Plain value type, safe to copy and move.
struct EdgeList {
  Index num_src = 0;
  Index num_dst = 0;
  Metric metric = Metric::l2;      ///< The metric `distance` was measured in.
  std::vector<Index> src;          ///< E source indices in [0, num_src).
  std::vector<Index> dst;          ///< E destination indices in [0, num_dst), non-decreasing.
  std::vector<double> distance;    ///< E distances src -> dst in metres under `metric` (not squared).
  Index dropped_edges = 0;         ///< Edges that passed the test but were removed by max_neighbors.
  Index capped_destinations = 0;   ///< Destinations that lost at least one edge to max_neighbors.

  Index num_edges() const { return static_cast<Index>(src.size()); }
};

namespace detail {

/// One source accepted for the destination being built, with its distance (metres).
struct Candidate {
  Index src;
  double distance;
};

/// Collects the accepted candidates of one destination at a time and appends them to an EdgeList in the
/// canonical order. With a cap of k, a destination keeps its k closest candidates (ties: lower source index)
/// and the rest are counted in dropped_edges. Destinations must be finished in increasing order.
class EdgeListBuilder {
public:
  EdgeListBuilder(Index num_src, Index num_dst, Metric metric, std::optional<Index> max_neighbors)
      : max_neighbors_(max_neighbors) {
    list_.num_src = num_src;
    list_.num_dst = num_dst;
    list_.metric = metric;
  }

  /// Accepts source `src` at `distance_m` metres for the current destination.
  void add(Index src, double distance_m) { pending_.push_back({src, distance_m}); }

  /// Appends the pending candidates as in-edges of destination `d` (capped, sorted by source) and clears them.
  void finish_destination(Index d);

  /// The finished list. The builder is empty afterwards.
  EdgeList take() { return std::move(list_); }

private:
  // Grows the output a few times instead of doubling ~log2(E) times: once 64 destinations are done, to the
  // edges per destination so far extrapolated to all destinations (+25%). Reallocation copies and first-touch
  // page faults dominated large builds before.
  void reserve_for(std::size_t needed, Index d) {
    std::size_t target = std::max<std::size_t>(2 * list_.src.capacity(), 1024);
    if (d >= 63) {
      const double per_dst = static_cast<double>(needed) / static_cast<double>(d + 1);
      target = std::max(target, static_cast<std::size_t>(1.25 * per_dst * static_cast<double>(list_.num_dst)));
    }
    target = std::max(target, needed);
    list_.src.reserve(target);
    list_.dst.reserve(target);
    list_.distance.reserve(target);
  }

  std::optional<Index> max_neighbors_;
  std::vector<Candidate> pending_;
  EdgeList list_;
};

#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL void EdgeListBuilder::finish_destination(Index d) {
  const auto by_src = [](const Candidate& a, const Candidate& b) { return a.src < b.src; };
  if (max_neighbors_ && static_cast<Index>(pending_.size()) > *max_neighbors_) {
    const auto closest = [](const Candidate& a, const Candidate& b) {
      return a.distance < b.distance || (a.distance == b.distance && a.src < b.src);
    };
    const auto keep = static_cast<std::ptrdiff_t>(*max_neighbors_);
    std::nth_element(pending_.begin(), pending_.begin() + keep, pending_.end(), closest);
    list_.dropped_edges += static_cast<Index>(pending_.size()) - *max_neighbors_;
    ++list_.capped_destinations;
    pending_.resize(static_cast<std::size_t>(keep));
  }
  if (!std::is_sorted(pending_.begin(), pending_.end(), by_src)) std::sort(pending_.begin(), pending_.end(), by_src);
  const std::size_t needed = list_.src.size() + pending_.size();
  if (needed > list_.src.capacity()) reserve_for(needed, d);
  list_.dst.insert(list_.dst.end(), pending_.size(), d);
  for (const Candidate& c : pending_) {
    list_.src.push_back(c.src);
    list_.distance.push_back(c.distance);
  }
  pending_.clear();
}
#endif

}  // namespace detail
}  // namespace dyngraph
