#pragma once
/// \file
/// SnapshotSequence: the snapshots of a discrete-time dynamic graph as a stateless random-access range, with
/// slices, sliding windows and node alignment between snapshots.

#include <algorithm>
#include <cstddef>
#include <ranges>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/core/node_alignment.hpp"
#include "dyngraph/core/snapshot.hpp"

namespace dyngraph {

/// An owning sequence of snapshots. Iteration holds no state in the sequence (unlike PyG Temporal's signals),
/// so nested loops over one sequence work. Node sets may differ between snapshots: match rows with align<T>.
/// Value type; const access is thread-safe.
template <SchemaType S, class Scalar = float>
class SnapshotSequence {
public:
  using value_type = Snapshot<S, Scalar>;
  using const_iterator = typename std::vector<value_type>::const_iterator;
  using iterator = typename std::vector<value_type>::iterator;

  SnapshotSequence() = default;
  explicit SnapshotSequence(std::vector<value_type> snapshots) : snapshots_(std::move(snapshots)) {}

  /// Appends a snapshot; its index() is set to its position in the sequence.
  value_type& push_back(value_type s) {
    s.set_index(size());
    snapshots_.push_back(std::move(s));
    return snapshots_.back();
  }
  /// Appends a graph as the next snapshot covering `interval`.
  value_type& push_back(HeteroGraph<S, Scalar> g, TimeInterval interval) {
    return push_back(value_type(std::move(g), size(), interval));
  }

  Index size() const noexcept { return static_cast<Index>(snapshots_.size()); }
  bool empty() const noexcept { return snapshots_.empty(); }
  const value_type& operator[](Index p) const { return snapshots_[static_cast<std::size_t>(p)]; }
  value_type& operator[](Index p) { return snapshots_[static_cast<std::size_t>(p)]; }
  /// Bounds-checked access; throws std::out_of_range.
  const value_type& at(Index p) const { return snapshots_.at(static_cast<std::size_t>(p)); }

  const_iterator begin() const noexcept { return snapshots_.begin(); }
  const_iterator end() const noexcept { return snapshots_.end(); }
  iterator begin() noexcept { return snapshots_.begin(); }
  iterator end() noexcept { return snapshots_.end(); }

  /// All snapshots as a non-owning view (valid while the sequence is alive and not resized).
  std::span<const value_type> view() const noexcept { return snapshots_; }
  /// Snapshots [first, last) as a non-owning view. Throws std::out_of_range on a bad range.
  std::span<const value_type> slice(Index first, Index last) const {
    if (first < 0 || last < first || last > size())
      throw std::out_of_range("SnapshotSequence::slice(" + std::to_string(first) + ", " + std::to_string(last) +
                              ") on " + std::to_string(size()) + " snapshots");
    return view().subspan(static_cast<std::size_t>(first), static_cast<std::size_t>(last - first));
  }
  /// Every run of k consecutive snapshots, as a random-access view of spans (size() - k + 1 windows; none if
  /// k > size()); valid while the sequence is alive and not resized. (A std::views pipeline rather than
  /// range-v3's views::sliding, whose header alone costs every including file about a second of compile time.)
  auto windows(Index k) const {
    if (k <= 0) throw std::invalid_argument("SnapshotSequence::windows: k must be positive");
    const std::span<const value_type> all = view();
    const auto width = static_cast<std::size_t>(k);
    return std::views::iota(Index{0}, std::max<Index>(size() - k + 1, 0)) |
           std::views::transform([all, width](Index first) { return all.subspan(static_cast<std::size_t>(first), width); });
  }
  /// Chronological split: the first `n_first` snapshots and the rest.
  std::pair<std::span<const value_type>, std::span<const value_type>> temporal_split(Index n_first) const {
    return {slice(0, n_first), slice(n_first, size())};
  }

  /// How the nodes of type T in snapshot q relate to those in snapshot p (by stable id).
  template <class T>
  NodeAlignment align(Index p, Index q) const {
    return align_nodes(at(p).template nodes<T>(), at(q).template nodes<T>());
  }

private:
  std::vector<value_type> snapshots_;
};

}  // namespace dyngraph
