#pragma once
/// \file
/// `distributed::MpiSession`: MPI's lifetime in a program (MPI_Init_thread ... MPI_Finalize), plus what a
/// training job needs when a rank fails: MPI_Abort instead of a hang, and a note naming the rank and step.
///
/// Needs the dyngraph::mpi CMake target (Open MPI or another MPI; DYNGRAPH_MPI). Threads: MPI is initialised
/// with MPI_THREAD_FUNNELED, i.e. only the thread that created the session calls MPI; other threads of a rank
/// (parallel::DataParallel) may run meanwhile.
///
/// Faults: when the launcher (mpirun) ends the job because another rank died, it sends SIGTERM to the others;
/// the session's handler then prints "rank R: ended by the launcher during step S ..." (the step the
/// communicator last reported, see note_step) and exits with status 143. A session destroyed while an exception
/// unwinds (an error on this rank only) calls MPI_Abort, so the other ranks do not wait for it forever.
/// One session per process, created before any other MPI call.

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include <mpi.h>
#include <unistd.h>

#include "dyngraph/util/error.hpp"

namespace dyngraph::distributed {

namespace detail {

/// The text the SIGTERM handler writes (no formatting is allowed in a signal handler): refreshed by note_step.
inline char fault_note[160] = "";
inline volatile std::sig_atomic_t fault_note_length = 0;

extern "C" inline void write_fault_note_and_exit(int) {
  if (fault_note_length > 0) {
    const ssize_t written = ::write(2, fault_note, static_cast<std::size_t>(fault_note_length));
    (void)written;
  }
  ::_exit(143);
}

}  // namespace detail

/// Records the step rank `rank` is in, for the message printed if the launcher ends the job (see the file
/// comment). Called by MpiCommunicator::set_step; async-signal-safe to read.
inline void note_step(int rank, std::int64_t step) noexcept {
  detail::fault_note_length = 0;
  const char* const tail = "(another rank failed; the last checkpoint stays loadable)\n";
  const int n = step > 0 ? std::snprintf(detail::fault_note, sizeof detail::fault_note,
                                         "rank %d: ended by the launcher during step %lld %s", rank,
                                         static_cast<long long>(step), tail)
                         : std::snprintf(detail::fault_note, sizeof detail::fault_note,
                                         "rank %d: ended by the launcher before the first step %s", rank, tail);
  detail::fault_note_length = n > 0 ? std::min<int>(n, static_cast<int>(sizeof detail::fault_note) - 1) : 0;
}

class MpiSession {
public:
  /// Initialises MPI (argc/argv may be null). Throws dyngraph::Error if MPI is already initialised or fails.
  MpiSession(int* argc = nullptr, char*** argv = nullptr) {
    int initialised = 0;
    MPI_Initialized(&initialised);
    if (initialised != 0) throw Error("MpiSession: MPI is already initialised (one session per process)");
    int provided = 0;
    if (MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw Error("MpiSession: MPI_Init_thread failed");
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    uncaught_at_start_ = std::uncaught_exceptions();
    note_step(rank_, 0);
    std::signal(SIGTERM, detail::write_fault_note_and_exit);
  }
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  /// MPI_Finalize; MPI_Abort(MPI_COMM_WORLD, 1) instead when an exception is unwinding through the session.
  ~MpiSession() {
    if (std::uncaught_exceptions() > uncaught_at_start_) abort(1);
    std::signal(SIGTERM, SIG_DFL);
    MPI_Finalize();
  }

  /// True when the process was started by an MPI launcher (Open MPI's mpirun, or a PMI/PMIx launcher such as
  /// srun), so that a program can create a session only then.
  static bool launched_by_mpi() noexcept {
    return std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr || std::getenv("PMIX_RANK") != nullptr ||
           std::getenv("PMI_RANK") != nullptr;
  }

  int rank() const noexcept { return rank_; }
  int size() const noexcept { return size_; }

  /// Ends every rank of the job with exit status `code` (MPI_Abort); does not return.
  [[noreturn]] void abort(int code) const noexcept {
    std::fflush(nullptr);
    MPI_Abort(MPI_COMM_WORLD, code);
    std::_Exit(code);  // MPI_Abort does not return; this satisfies [[noreturn]]
  }

private:
  int rank_ = 0, size_ = 1;
  int uncaught_at_start_ = 0;
};

}  // namespace dyngraph::distributed
