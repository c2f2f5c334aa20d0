#pragma once
/// \file
/// Intra-op threading: one tape operation (a large matrix product, a large row-wise loop) split over a small
/// process-wide pool of threads, so ONE scene runs on several cores (latency), as opposed to DataParallel,
/// which runs several samples at once (throughput).
///
/// set_intra_op_threads(T) sets the thread count for the whole process (default 1: no pool thread, all on the
/// calling thread). What uses it, when large enough (min_parallel_flops, min_parallel_elements): the products of
/// ad::matmul, matmul_nt, linear, linear_relu (forward and backward); the loops of add_n, layer_norm (forward);
/// gather_rows, gather_add_rows, relu_gather_add_rows (forward by rows, backward by columns), scatter_add_rows
/// (forward by columns, backward by rows), scatter_max_rows (forward by columns, backward by segments),
/// scatter_mean_rows (backward by rows), edge_attention (forward by destinations, backward by destinations then
/// by columns: ad/segment.hpp). The backward of the products (and of linear_blocks) also runs its two gradient
/// products, of the left and of the right operand, as concurrent tasks (parallel_tasks). Every other operation,
/// and every other loop of these, runs on the calling thread.
///
/// Results do not depend on the thread count, bit for bit: each part writes its own rows (or columns) of the
/// result and never a partial sum of another part's; a product is split only along the rows or the columns of
/// its result, never along its inner dimension, and at multiples of split_granule, so every element is
/// computed by the same GEMM kernel with the same summation order as on one thread (tests/autodiff/
/// test_intra_op.cpp checks this for the shapes ProgD uses; with OpenBLAS only by rows: split_products_by_columns).
///
/// Thread safety: the pool runs one operation at a time. An operation that finds it busy (another thread's
/// operation, or a nested one) runs on its own thread instead, with the same result. A thread inside a
/// SingleThreadedScope never uses the pool: DataParallel's workers open one, so a data-parallel trainer uses
/// one thread per sample and never oversubscribes (its threads and the pool are separate budgets: run it with
/// intra-op threads 1, the default, or give the cores to one or the other). set_intra_op_threads may be called
/// at any time from any thread; it waits for a running operation to finish.

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::parallel {

/// Parts of a split product start at multiples of this many rows or columns: a multiple of every GEMM
/// register block Eigen uses for float and double (mr = 48 for float with AVX-512, 24 with AVX, nr = 4 or 8),
/// so each element lands in the same kind of micro-kernel as without the split.
inline constexpr Index split_granule = 48;
/// Whether a product may also be split along its result's columns (when it has too few rows). Eigen's kernels sum
/// every element in the same order either way; OpenBLAS's sgemm (EIGEN_USE_BLAS) does so only when a row-major
/// result is split by rows, its column blocks change the last bits, so with it such products run on one thread.
#ifdef EIGEN_USE_BLAS
inline constexpr bool split_products_by_columns = false;
#else
inline constexpr bool split_products_by_columns = true;
#endif
/// A product of fewer multiply-adds x 2 than this runs on one thread (the hand-off costs a few microseconds).
inline constexpr double min_parallel_flops = 4.0e6;
/// A row-wise loop over fewer result elements than this runs on one thread.
inline constexpr Index min_parallel_elements = Index(1) << 16;

namespace detail {

inline thread_local int single_threaded_depth = 0;

inline void cpu_relax() noexcept {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#else
  std::this_thread::yield();
#endif
}

// The pool: threads() - 1 worker threads plus the calling thread. A job is parts 0..n-1 of one function;
// parts are claimed from an atomic counter, and the caller returns once every worker has acknowledged the job
// (so no worker still reads the job's fields when the next one is written).
class IntraOpPool {
public:
  static IntraOpPool& instance() {
    static IntraOpPool pool;
    return pool;
  }
  IntraOpPool(const IntraOpPool&) = delete;
  IntraOpPool& operator=(const IntraOpPool&) = delete;
  ~IntraOpPool() { stop_workers(); }

  int threads() const noexcept { return threads_.load(std::memory_order_relaxed); }

  void resize(int threads) {
    std::lock_guard<std::mutex> lock(run_mutex_);
    stop_workers();
    stop_.store(false, std::memory_order_relaxed);
    // Each worker starts from the generation before any job of its own: read here, not on the new thread, which
    // may first run after the first job has been published.
    const std::uint64_t current = generation_.load(std::memory_order_relaxed);
    for (int w = 1; w < threads; ++w) workers_.emplace_back([this, current] { worker_loop(current); });
    threads_.store(threads, std::memory_order_relaxed);
  }

  // Runs call(context, part) for part in [0, parts); false (and nothing run) when the pool is busy or has no
  // worker. Not a template: one copy of the hand-off serves every operation.
  bool try_run(Index parts, const void* context, void (*call)(const void*, Index)) {
    std::unique_lock<std::mutex> lock(run_mutex_, std::try_to_lock);
    if (!lock.owns_lock() || workers_.empty()) return false;
    parts_ = parts;
    context_ = context;
    call_ = call;
    error_ = nullptr;
    next_part_.store(0, std::memory_order_relaxed);
    acknowledged_.store(0, std::memory_order_relaxed);
    start_next_generation();
    work();
    const auto workers = static_cast<Index>(workers_.size());
    for (int spin = 0; spin < spin_iterations && acknowledged_.load(std::memory_order_acquire) < workers; ++spin)
      cpu_relax();
    if (acknowledged_.load(std::memory_order_acquire) < workers) {
      std::unique_lock<std::mutex> sleep(sleep_mutex_);
      done_.wait(sleep, [&] { return acknowledged_.load(std::memory_order_acquire) >= workers; });
    }
    if (error_) std::rethrow_exception(error_);
    return true;
  }

private:
  IntraOpPool() = default;

  // About 20 microseconds of polling before a thread sleeps: operations of one pass follow each other closely.
  static constexpr int spin_iterations = 1000;

  // Publishes a job (or the stop request) to the workers. The counter changes under sleep_mutex_, so a worker
  // that checked it before sleeping cannot miss the notification.
  void start_next_generation() {
    {
      std::lock_guard<std::mutex> lock(sleep_mutex_);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
  }

  void stop_workers() {
    stop_.store(true, std::memory_order_relaxed);
    start_next_generation();
    for (std::thread& w : workers_) w.join();
    workers_.clear();
    threads_.store(1, std::memory_order_relaxed);
  }

  void work() {
    for (Index part; (part = next_part_.fetch_add(1, std::memory_order_relaxed)) < parts_;) {
      try {
        call_(context_, part);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }

  void worker_loop(std::uint64_t seen) {
    for (;;) {
      for (int spin = 0; spin < spin_iterations && generation_.load(std::memory_order_acquire) == seen; ++spin)
        cpu_relax();
      if (generation_.load(std::memory_order_acquire) == seen) {
        std::unique_lock<std::mutex> sleep(sleep_mutex_);
        wake_.wait(sleep, [&] { return generation_.load(std::memory_order_acquire) != seen; });
      }
      seen = generation_.load(std::memory_order_acquire);
      if (stop_.load(std::memory_order_relaxed)) return;
      work();
      {
        std::lock_guard<std::mutex> lock(sleep_mutex_);
        acknowledged_.fetch_add(1, std::memory_order_release);
      }
      done_.notify_one();
    }
  }

  std::mutex run_mutex_;    // held by the thread whose job runs (and by resize)
  std::mutex sleep_mutex_;  // guards the sleeping of workers (wake_) and of the caller (done_)
  std::condition_variable wake_, done_;
  std::vector<std::thread> workers_;
  std::atomic<int> threads_{1};
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> generation_{0};
  std::atomic<Index> next_part_{0};
  std::atomic<Index> acknowledged_{0};
  Index parts_ = 0;
  const void* context_ = nullptr;
  void (*call_)(const void*, Index) = nullptr;
  std::mutex error_mutex_;
  std::exception_ptr error_;
};

}  // namespace detail

/// Sets the number of threads one operation may use, for the whole process (default 1; 1 stops the pool's
/// threads). Throws dyngraph::Error unless 1 <= threads <= 256.
inline void set_intra_op_threads(int threads) {
  if (threads < 1 || threads > 256) throw Error("set_intra_op_threads: threads must be in [1, 256]");
  detail::IntraOpPool::instance().resize(threads);
}

/// The thread count set by set_intra_op_threads (1 by default).
inline int intra_op_threads() noexcept { return detail::IntraOpPool::instance().threads(); }

/// Sets the intra-op thread count for its lifetime and restores the previous count when destroyed (a test or a
/// benchmark that varies the count). Process-wide like set_intra_op_threads: not for concurrent use.
class IntraOpThreadsScope {
public:
  explicit IntraOpThreadsScope(int threads) : previous_(intra_op_threads()) { set_intra_op_threads(threads); }
  IntraOpThreadsScope(const IntraOpThreadsScope&) = delete;
  IntraOpThreadsScope& operator=(const IntraOpThreadsScope&) = delete;
  ~IntraOpThreadsScope() { set_intra_op_threads(previous_); }

private:
  int previous_;
};

/// While alive, operations on the constructing thread run on that thread only (see the file comment).
/// Destroy it on the thread that created it.
class SingleThreadedScope {
public:
  SingleThreadedScope() noexcept { ++detail::single_threaded_depth; }
  SingleThreadedScope(const SingleThreadedScope&) = delete;
  SingleThreadedScope& operator=(const SingleThreadedScope&) = delete;
  ~SingleThreadedScope() { --detail::single_threaded_depth; }
};

namespace detail {

// parallel_ranges with the function type erased: one instantiation of the splitting and the hand-off for all
// callers; each caller's body is compiled once, in its run function.
inline void parallel_ranges_erased(Index n, Index granule, bool worthwhile, const void* f,
                                   void (*run)(const void*, Index, Index)) {
  IntraOpPool& pool = IntraOpPool::instance();
  const Index parts = std::min<Index>(pool.threads(), n / std::max<Index>(granule, 1));
  if (!worthwhile || parts < 2 || single_threaded_depth > 0) {
    run(f, Index(0), n);
    return;
  }
  struct Split {
    Index n, granule, parts;
    const void* f;
    void (*run)(const void*, Index, Index);
    Index bound(Index p) const { return p == parts ? n : (n * p / parts + granule / 2) / granule * granule; }
  };
  const Split split{n, granule, parts, f, run};
  auto part = [](const void* c, Index p) {
    const Split& s = *static_cast<const Split*>(c);
    s.run(s.f, s.bound(p), s.bound(p + 1));
  };
  if (!pool.try_run(parts, &split, part)) run(f, Index(0), n);
}

}  // namespace detail

/// Runs f(begin, end) over a partition of [0, n) into consecutive ranges, one per pool thread, each starting at
/// a multiple of `granule` (so there are at most n / granule ranges), concurrently; or f(0, n) on the calling
/// thread when `worthwhile` is false, the intra-op thread count is 1, the calling thread is in a
/// SingleThreadedScope or the pool is busy. f must write disjoint data per range. An exception thrown by f is
/// rethrown here after every range has finished.
template <class F>
void parallel_ranges(Index n, Index granule, bool worthwhile, const F& f) {
  detail::parallel_ranges_erased(n, granule, worthwhile, &f, [](const void* c, Index begin, Index end) {
    (*static_cast<const F*>(c))(begin, end);
  });
}

/// Runs the independent tasks f(0), ..., f(n - 1): when `worthwhile` and there are at least two intra-op threads
/// (and the calling thread is in no SingleThreadedScope), concurrently on the pool's threads, each task whole on
/// one thread (inside a task, operations run on that thread alone, as in a SingleThreadedScope); otherwise one
/// after the other on the calling thread, each free to split its own operations. With more tasks than threads,
/// each thread runs a consecutive run of them in order. The tasks must write disjoint data; an exception thrown
/// by one is rethrown here after every task has finished.
template <class F>
void parallel_tasks(Index n, bool worthwhile, const F& f) {
  if (!worthwhile || intra_op_threads() < 2 || detail::single_threaded_depth > 0) {
    for (Index i = 0; i < n; ++i) f(i);
    return;
  }
  parallel_ranges(n, 1, true, [&](Index begin, Index end) {
    const SingleThreadedScope one_thread;
    for (Index i = begin; i < end; ++i) f(i);
  });
}

}  // namespace dyngraph::parallel
