#pragma once
/// \file
/// Snapshot: one graph of a discrete-time dynamic graph, with its index p in the sequence and the time steps
/// it covers.

#include <cstdint>
#include <utility>

#include "dyngraph/core/hetero_graph.hpp"

namespace dyngraph {

/// Time steps covered by a snapshot, inclusive at both ends (ProgD's snapshot p covers
/// [tau (p-1) + 1, tau p]). Steps, not seconds: the step length belongs to the data set.
struct TimeInterval {
  std::int64_t first_step = 0;
  std::int64_t last_step = 0;
  std::int64_t num_steps() const { return last_step - first_step + 1; }
  bool contains(std::int64_t step) const { return first_step <= step && step <= last_step; }
  friend bool operator==(const TimeInterval&, const TimeInterval&) = default;
};

/// A HeteroGraph plus its position in a sequence and its time interval.
template <SchemaType S, class Scalar = float>
class Snapshot : public HeteroGraph<S, Scalar> {
public:
  using graph_type = HeteroGraph<S, Scalar>;

  Snapshot() = default;
  Snapshot(graph_type graph, Index index, TimeInterval interval)
      : graph_type(std::move(graph)), index_(index), interval_(interval) {}

  /// Position p in the sequence this snapshot was made for (0-based).
  Index index() const noexcept { return index_; }
  const TimeInterval& interval() const noexcept { return interval_; }
  void set_index(Index p) noexcept { index_ = p; }
  void set_interval(TimeInterval iv) noexcept { interval_ = iv; }

  const graph_type& graph() const noexcept { return *this; }
  graph_type& graph() noexcept { return *this; }

private:
  Index index_ = 0;
  TimeInterval interval_{};
};

}  // namespace dyngraph
