#pragma once
/// \file
/// `train::Communicator`: the seam through which train::fit shares every batch between several processes
/// (ranks), e.g. over MPI (dyngraph/distributed/). The training loop only calls this interface, so the core
/// library stays free of any transport; TrainOptions::communicator is null for a run in one process.
///
/// What train::fit does with it (docs/training.md, "Training on several machines"):
///   - at start, rank 0's parameters (or the bytes of its last checkpoint, on resume) are broadcast;
///   - every step, rank r runs slots [r n / R, (r + 1) n / R) of the n-sample batch (the epoch order is the same
///     on every rank: epoch_order(seed, epoch)), then the gradients are summed with sum(), so every rank takes
///     the same optimizer step;
///   - rank 0 alone writes checkpoints, the log and the progress display.
///
/// Contract of an implementation: every rank calls the same collective operations in the same order with the
/// same sizes; sum() adds the ranks' values in rank order ((v0 + v1) + v2) + ... and gives every rank the same
/// bits, so a run is reproducible for a fixed rank count. Errors are thrown as dyngraph::Error; an
/// implementation must also end the whole job (not hang) when a rank dies. One thread at a time per object.

#include <cstddef>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "dyngraph/util/error.hpp"

namespace dyngraph::train {

class Communicator {
public:
  virtual ~Communicator() = default;

  /// This process's rank, 0 <= rank() < size().
  virtual int rank() const noexcept = 0;
  /// The number of ranks (>= 1).
  virtual int size() const noexcept = 0;

  /// Element-wise sum over all ranks, in place, in rank order (see the file comment). `values` has the same
  /// length on every rank.
  virtual void sum(std::span<float> values) = 0;
  virtual void sum(std::span<double> values) = 0;

  /// Overwrites `bytes` on every rank with rank 0's (the same length on every rank).
  virtual void broadcast(std::span<std::byte> bytes) = 0;

  /// Every rank's `bytes` (any length), indexed by rank, on every rank.
  virtual std::vector<std::string> all_gather(const std::string& bytes) = 0;

  /// The 1-based step the caller is in (0: before the first step); implementations name it in fault messages.
  virtual void set_step(std::int64_t step) noexcept = 0;
};

/// Rank 0's `text` (any length) on every rank.
inline void broadcast_string(Communicator& comm, std::string& text) {
  std::uint64_t length = text.size();
  comm.broadcast(std::as_writable_bytes(std::span<std::uint64_t>(&length, 1)));
  text.resize(static_cast<std::size_t>(length));
  comm.broadcast(std::as_writable_bytes(std::span<char>(text.data(), text.size())));
}

/// The element-wise sum over ranks (rank order) of named values, e.g. validation metrics each rank computed on
/// its own part of the data (as sums, to be divided by a summed count). Every rank must pass the same names;
/// throws dyngraph::Error naming the first rank whose names differ from rank 0's.
inline std::map<std::string, double> sum_over_ranks(Communicator& comm, const std::map<std::string, double>& values) {
  std::string names;
  for (const auto& entry : values) names += entry.first + '\n';
  const std::vector<std::string> all = comm.all_gather(names);
  for (std::size_t r = 1; r < all.size(); ++r)
    if (all[r] != all[0])
      throw Error("sum_over_ranks: rank " + std::to_string(r) + " passed other names than rank 0");
  std::vector<double> sums;
  for (const auto& entry : values) sums.push_back(entry.second);
  comm.sum(sums);
  std::map<std::string, double> out;
  std::size_t k = 0;
  for (const auto& entry : values) out[entry.first] = sums[k++];
  return out;
}

}  // namespace dyngraph::train
