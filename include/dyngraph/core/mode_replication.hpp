#pragma once
/// \file
/// ModeReplication: the row layout that runs K modes (hypotheses) of B collated scenarios in one pass, so a
/// multi-modal decoder needs no per-mode copies, repeats or transposes of its own.
///
/// Scenario b has n_b agents of the replicated type, at rows [offsets[b], offsets[b+1]) of the un-replicated,
/// collated order (e.g. `Batch::node_offsets<T>()`). Replicated rows are ordered (scenario b, mode k, agent
/// slot i), b-major:
///
///     row(b, k, i) = K * offsets[b] + k * n_b + i,        num_rows() = K * offsets[B].
///
/// So each (b, k) block of n_b rows is contiguous (per-mode graphs of one scenario, e.g. fully connected agents,
/// are built inside a block), and each scenario's K blocks follow one another. Lanes are not replicated: a
/// model gathers per-scenario lane rows with scenario_of_rows(). The index vectors are computed on each call
/// (O(num_rows())); keep them if you use them every layer. A value type; const methods are thread-safe.

#include <span>
#include <string>
#include <vector>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

class ModeReplication {
public:
  /// num_modes K >= 1; offsets: B + 1 entries, offsets[0] == 0, non-decreasing (B may be 0). Copies offsets.
  /// Throws Error naming the argument otherwise.
  ModeReplication(Index num_modes, std::span<const Index> offsets)
      : num_modes_(num_modes), offsets_(offsets.begin(), offsets.end()) {
    if (num_modes < 1) throw Error("ModeReplication: num_modes is " + std::to_string(num_modes) + ", must be >= 1");
    if (offsets_.empty()) throw Error("ModeReplication: offsets is empty, expected B + 1 entries starting at 0");
    if (offsets_[0] != 0)
      throw Error("ModeReplication: offsets[0] is " + std::to_string(offsets_[0]) + ", expected 0");
    for (std::size_t b = 1; b < offsets_.size(); ++b)
      if (offsets_[b] < offsets_[b - 1])
        throw Error("ModeReplication: offsets[" + std::to_string(b) + "] = " + std::to_string(offsets_[b]) +
                    " is smaller than offsets[" + std::to_string(b - 1) + "] = " + std::to_string(offsets_[b - 1]));
  }

  /// K.
  Index num_modes() const noexcept { return num_modes_; }
  /// B.
  Index num_scenarios() const noexcept { return static_cast<Index>(offsets_.size()) - 1; }
  /// The B + 1 offsets of the un-replicated rows.
  std::span<const Index> offsets() const noexcept { return offsets_; }
  /// Un-replicated rows: offsets[B].
  Index num_source_rows() const noexcept { return offsets_.back(); }
  /// Replicated rows: K * offsets[B].
  Index num_rows() const noexcept { return num_modes_ * offsets_.back(); }
  /// n_b, the agents of scenario b. Throws Error if b is not in [0, B).
  Index num_agents(Index b) const {
    check_range(b, num_scenarios(), "scenario");
    return agents_in(b);
  }

  /// Replicated row of agent slot i (0-based within the scenario) of scenario b in mode k. Throws Error if b, k
  /// or i is out of range.
  Index row(Index b, Index k, Index i) const {
    check_range(b, num_scenarios(), "scenario");
    check_range(k, num_modes_, "mode");
    check_range(i, agents_in(b), "agent slot");
    return num_modes_ * offset(b) + k * agents_in(b) + i;
  }
  /// Index b * K + k of the (b, k) block, whose rows are [block_offsets()[block(b, k)],
  /// block_offsets()[block(b, k) + 1]). Throws Error if b or k is out of range.
  Index block(Index b, Index k) const {
    check_range(b, num_scenarios(), "scenario");
    check_range(k, num_modes_, "mode");
    return b * num_modes_ + k;
  }

  /// Per replicated row, its un-replicated row (offsets[b] + i): the gather index that replicates a per-agent
  /// matrix (num_source_rows() x c -> num_rows() x c, e.g. with ad::gather_rows).
  std::vector<Index> source_rows() const {
    return per_row([this](Index b, Index, Index i) { return offset(b) + i; });
  }
  /// The K * B + 1 offsets of the (b, k) blocks, b-major (block_offsets()[b * K + k] = K * offsets[b] + k * n_b).
  std::vector<Index> block_offsets() const {
    std::vector<Index> out;
    out.reserve(static_cast<std::size_t>(num_scenarios() * num_modes_ + 1));
    for (Index b = 0; b < num_scenarios(); ++b)
      for (Index k = 0; k < num_modes_; ++k) out.push_back(num_modes_ * offset(b) + k * agents_in(b));
    out.push_back(num_rows());
    return out;
  }
  /// Per replicated row, its mode k.
  std::vector<Index> mode_of_rows() const {
    return per_row([](Index, Index k, Index) { return k; });
  }
  /// Per replicated row, its scenario b (the gather index of per-scenario rows, e.g. lanes pooled per scenario).
  std::vector<Index> scenario_of_rows() const {
    return per_row([](Index b, Index, Index) { return b; });
  }
  /// Per replicated row, its block b * K + k: the segment index of a per-(scenario, mode) pooling, whose
  /// K * B output rows reshape to B x K (one row of mode scores per scenario).
  std::vector<Index> block_of_rows() const {
    return per_row([this](Index b, Index k, Index) { return b * num_modes_ + k; });
  }

private:
  Index offset(Index b) const noexcept { return offsets_[static_cast<std::size_t>(b)]; }
  Index agents_in(Index b) const noexcept { return offset(b + 1) - offset(b); }

  static void check_range(Index value, Index bound, const char* what) {
    if (value < 0 || value >= bound)
      throw Error(std::string("ModeReplication: ") + what + " " + std::to_string(value) + " is outside [0, " +
                  std::to_string(bound) + ")");
  }

  /// f(b, k, i) for every replicated row, in row order.
  template <class F>
  std::vector<Index> per_row(F f) const {
    std::vector<Index> out;
    out.reserve(static_cast<std::size_t>(num_rows()));
    for (Index b = 0; b < num_scenarios(); ++b)
      for (Index k = 0; k < num_modes_; ++k)
        for (Index i = 0; i < agents_in(b); ++i) out.push_back(f(b, k, i));
    return out;
  }

  Index num_modes_;
  std::vector<Index> offsets_;
};

}  // namespace dyngraph
