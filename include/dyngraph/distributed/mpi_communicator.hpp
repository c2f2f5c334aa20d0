#pragma once
/// \file
/// `distributed::MpiCommunicator`: train::Communicator over MPI, for train::fit on several processes (launched
/// with mpirun; docs/training.md, "Training on several machines"). Needs the dyngraph::mpi CMake target and an
/// MpiSession alive for the communicator's whole lifetime.
///
/// sum() is a deterministic allreduce: the values are cut into buckets of MpiOptions::bucket_bytes; each bucket
/// into size() contiguous pieces (piece r: elements [r m / R, (r + 1) m / R) of an m-element bucket); piece r of
/// every rank goes to rank r (MPI_Alltoallv), which adds the R copies in rank order ((v0 + v1) + v2) + ..., and
/// the summed pieces go back to every rank (MPI_Allgatherv). Every rank thus gets the same bits, in the order a
/// single process with R DataParallel threads uses, and each rank sends and receives 2 (R - 1) / R of the data,
/// as a ring allreduce does. MPI_Allreduce would leave the order to the MPI library.
///
/// Faults: MPI errors are returned (MPI_ERRORS_RETURN) and thrown as dyngraph::Error naming the operation, the
/// rank and the step. A watchdog thread ends the process (exit status 124, after a message naming the rank, the
/// step and the operation) when one collective waits longer than MpiOptions::timeout_seconds, e.g. because a
/// rank hangs; the launcher then ends the other ranks. A rank that dies is reported by mpirun itself.
/// Thread safety: one thread (the MpiSession's) uses the object; the watchdog only reads its own state.

#include <algorithm>
#include <chrono>
#include <climits>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <mutex>
#include <span>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include <mpi.h>

#include "dyngraph/distributed/mpi_session.hpp"
#include "dyngraph/train/communicator.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::distributed {

struct MpiOptions {
  std::size_t bucket_bytes = std::size_t{4} << 20;  ///< gradient bytes per allreduce bucket
  double timeout_seconds = 600;                     ///< longest wait in one collective (0: no watchdog)
};

class MpiCommunicator final : public train::Communicator {
public:
  /// Works on a duplicate of `comm` (so its traffic never mixes with the program's own). Throws dyngraph::Error
  /// for bucket_bytes < 8 or a negative timeout.
  explicit MpiCommunicator(MPI_Comm comm = MPI_COMM_WORLD, MpiOptions options = {}) : options_(options) {
    if (options.bucket_bytes < 8) throw Error("MpiCommunicator: bucket_bytes must be >= 8");
    if (!(options.timeout_seconds >= 0)) throw Error("MpiCommunicator: timeout_seconds must be >= 0");
    check(MPI_Comm_dup(comm, &comm_), "MPI_Comm_dup");
    MPI_Comm_set_errhandler(comm_, MPI_ERRORS_RETURN);
    MPI_Comm_rank(comm_, &rank_);
    MPI_Comm_size(comm_, &size_);
    if (options_.timeout_seconds > 0) watchdog_ = std::thread([this] { watch(); });
  }
  MpiCommunicator(const MpiCommunicator&) = delete;
  MpiCommunicator& operator=(const MpiCommunicator&) = delete;
  ~MpiCommunicator() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    if (watchdog_.joinable()) watchdog_.join();
    MPI_Comm_free(&comm_);
  }

  int rank() const noexcept override { return rank_; }
  int size() const noexcept override { return size_; }

  void sum(std::span<float> values) override { sum_in_rank_order(values, MPI_FLOAT); }
  void sum(std::span<double> values) override { sum_in_rank_order(values, MPI_DOUBLE); }

  void broadcast(std::span<std::byte> bytes) override {
    const Waiting waiting(*this, "a broadcast from rank 0");
    for (std::size_t at = 0; at < bytes.size(); at += kMaxCount) {
      const int n = static_cast<int>(std::min(kMaxCount, bytes.size() - at));
      check(MPI_Bcast(bytes.data() + at, n, MPI_BYTE, 0, comm_), "MPI_Bcast");
    }
  }

  std::vector<std::string> all_gather(const std::string& bytes) override {
    const Waiting waiting(*this, "an all-gather");
    if (bytes.size() > kMaxCount) throw Error("MpiCommunicator::all_gather: more than 1 GiB per rank");
    const int mine = static_cast<int>(bytes.size());
    std::vector<int> counts(static_cast<std::size_t>(size_)), displs(static_cast<std::size_t>(size_));
    check(MPI_Allgather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, comm_), "MPI_Allgather");
    long long total = 0;
    for (int r = 0; r < size_; ++r) {
      displs[static_cast<std::size_t>(r)] = static_cast<int>(total);
      total += counts[static_cast<std::size_t>(r)];
    }
    if (total > static_cast<long long>(INT_MAX)) throw Error("MpiCommunicator::all_gather: more than 2 GiB in all");
    std::string all(static_cast<std::size_t>(total), '\0');
    check(MPI_Allgatherv(bytes.data(), mine, MPI_CHAR, all.data(), counts.data(), displs.data(), MPI_CHAR, comm_),
          "MPI_Allgatherv");
    std::vector<std::string> out;
    for (int r = 0; r < size_; ++r)
      out.push_back(all.substr(static_cast<std::size_t>(displs[static_cast<std::size_t>(r)]),
                               static_cast<std::size_t>(counts[static_cast<std::size_t>(r)])));
    return out;
  }

  void set_step(std::int64_t step) noexcept override {
    step_ = step;
    note_step(rank_, step);
  }

private:
  static constexpr std::size_t kMaxCount = std::size_t{1} << 30;  // elements per MPI call (an int count)

  // Marks the time this rank spends in one collective, for the watchdog.
  class Waiting {
  public:
    Waiting(MpiCommunicator& c, const char* what) : c_(c) {
      std::lock_guard<std::mutex> lock(c_.mutex_);
      c_.waiting_for_ = what;
      c_.waiting_since_ = std::chrono::steady_clock::now();
    }
    ~Waiting() {
      std::lock_guard<std::mutex> lock(c_.mutex_);
      c_.waiting_for_ = nullptr;
    }
    Waiting(const Waiting&) = delete;
    Waiting& operator=(const Waiting&) = delete;

  private:
    MpiCommunicator& c_;
  };

  void check(int code, const char* operation) const {
    if (code == MPI_SUCCESS) return;
    char text[MPI_MAX_ERROR_STRING];
    int length = 0;
    MPI_Error_string(code, text, &length);
    throw Error(std::string(operation) + " failed on rank " + std::to_string(rank_) + " during step " +
                std::to_string(step_) + ": " + std::string(text, static_cast<std::size_t>(length)));
  }

  template <class T>
  void sum_in_rank_order(std::span<T> values, MPI_Datatype type) {
    if (size_ == 1 || values.empty()) return;
    const Waiting waiting(*this, "the gradient sum");
    const std::size_t R = static_cast<std::size_t>(size_), me = static_cast<std::size_t>(rank_);
    const std::size_t bucket = std::min(kMaxCount, std::max<std::size_t>(1, options_.bucket_bytes / sizeof(T)));
    std::vector<int> counts(R), displs(R), recv_counts(R), recv_displs(R);
    for (std::size_t begin = 0; begin < values.size(); begin += bucket) {
      const std::size_t m = std::min(bucket, values.size() - begin);
      for (std::size_t r = 0; r < R; ++r) {
        displs[r] = static_cast<int>(r * m / R);
        counts[r] = static_cast<int>((r + 1) * m / R - r * m / R);
      }
      const auto mine = static_cast<std::size_t>(counts[me]);
      for (std::size_t r = 0; r < R; ++r) {
        recv_counts[r] = counts[me];
        recv_displs[r] = static_cast<int>(r * mine);
      }
      std::vector<T>& buffer = pieces<T>();
      buffer.resize(R * mine);
      T* const copies = buffer.data();
      T* const bucket_data = values.data() + begin;
      check(MPI_Alltoallv(bucket_data, counts.data(), displs.data(), type, copies, recv_counts.data(),
                          recv_displs.data(), type, comm_),
            "MPI_Alltoallv");
      T* const out = bucket_data + displs[me];
      std::copy(copies, copies + mine, out);
      for (std::size_t r = 1; r < R; ++r) {
        const T* const piece = copies + r * mine;
        for (std::size_t i = 0; i < mine; ++i) out[i] += piece[i];
      }
      check(MPI_Allgatherv(MPI_IN_PLACE, 0, type, bucket_data, counts.data(), displs.data(), type, comm_),
            "MPI_Allgatherv");
    }
  }

  template <class T>
  std::vector<T>& pieces() {
    if constexpr (std::is_same_v<T, float>) return float_pieces_;
    else return double_pieces_;
  }

  void watch() {
    std::unique_lock<std::mutex> lock(mutex_);
    const auto limit = std::chrono::duration<double>(options_.timeout_seconds);
    while (!stopping_) {
      wake_.wait_for(lock, std::chrono::milliseconds(200));
      if (waiting_for_ != nullptr && std::chrono::steady_clock::now() - waiting_since_ > limit) {
        std::fprintf(stderr,
                     "rank %d: step %lld: %s waited more than %g s for the other ranks (MpiOptions::timeout_seconds): "
                     "a rank died or hangs; ending this rank (the last checkpoint stays loadable)\n",
                     rank_, static_cast<long long>(step_), waiting_for_, options_.timeout_seconds);
        std::fflush(stderr);
        std::_Exit(124);
      }
    }
  }

  MpiOptions options_;
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1;
  std::int64_t step_ = 0;
  // This rank's piece of every rank's bucket, reused between calls.
  std::vector<float> float_pieces_;
  std::vector<double> double_pieces_;

  std::mutex mutex_;  // guards the watchdog's view below
  std::condition_variable wake_;
  const char* waiting_for_ = nullptr;
  std::chrono::steady_clock::time_point waiting_since_;
  bool stopping_ = false;
  std::thread watchdog_;
};

}  // namespace dyngraph::distributed
