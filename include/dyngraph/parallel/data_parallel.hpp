#pragma once
/// \file
/// `DataParallel`: forward and backward over the independent samples of a batch on several threads, one
/// tape per thread, with a reproducible gradient reduction.
///
/// run(store, n, f) splits samples 0..n-1 into num_threads contiguous chunks (thread t gets
/// [t n / T, (t+1) n / T)); each thread records f(tape, sample) -> 1 x 1 loss on its own tape, runs backward
/// with cotangent 1 / n, and adds the parameter gradients into its own buffers in sample order. After all
/// threads finish, the buffers are added into Parameter::grad in thread order 0, 1, ..., T-1. So:
///   - the result is the gradient of the MEAN sample loss, accumulated (+=) into Parameter::grad;
///   - for a fixed thread count the gradients are bit-for-bit reproducible (no atomics, fixed order);
///   - different thread counts sum in a different order and agree to float rounding.
/// f must be safe to call concurrently: read-only use of modules and parameters (every dyngraph layer's
/// forward is const and reads only the parameters), no shared mutable state. Dropout draws from the generator
/// passed to forward, so give each sample its own (e.g. nn::Rng(seed + sample)): a generator shared between
/// threads is a data race, and per-sample seeds make the masks independent of the thread count.
/// run_slice(store, first, count, batch_size, f) does the same for samples [first, first + count) of a larger
/// batch of batch_size samples (split the same way among the threads): cotangent 1 / batch_size, so summing the
/// slices' gradients over processes in slice order gives run()'s gradient of the whole batch, bit for bit, when
/// each process runs one thread per slice as run() would (train::Communicator).
/// An exception thrown by f on any thread is rethrown by run() after all threads have stopped; gradients are
/// then left unchanged.
/// Intra-op threads (intra_op.hpp): with num_threads > 1 every worker, the calling thread included, runs its
/// operations on one thread (a parallel::SingleThreadedScope), so T workers use T cores whatever
/// set_intra_op_threads says; with num_threads == 1 the one worker may use the intra-op pool. Either way the
/// results are the same (intra-op splits do not change them).
/// Thread safety: one run() at a time per DataParallel object; nothing else may write the store meanwhile.

#include <exception>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::parallel {

/// The number of hardware threads (at least 1).
inline int hardware_threads() {
  const unsigned n = std::thread::hardware_concurrency();
  return n == 0 ? 1 : static_cast<int>(n);
}

template <class Scalar>
class DataParallel {
public:
  /// Throws dyngraph::Error unless num_threads >= 1.
  explicit DataParallel(int num_threads = hardware_threads()) {
    if (num_threads < 1) throw Error("DataParallel: num_threads must be >= 1");
    for (int t = 0; t < num_threads; ++t) workers_.push_back(std::make_unique<Worker>());
  }

  int num_threads() const noexcept { return static_cast<int>(workers_.size()); }

  /// Runs f(ad::Tape<Scalar>&, Index sample) -> ad::Var<Scalar> (1 x 1) for every sample (see the file
  /// comment), adds the gradient of the mean loss into the parameters' grad (+=) and returns the mean loss.
  /// num_samples == 0 returns 0 and changes nothing.
  template <class F>
  double run(ad::ParameterStore<Scalar>& store, Index num_samples, F&& f) {
    if (num_samples <= 0) return 0.0;
    return run_slice(store, 0, num_samples, num_samples, f) / static_cast<double>(num_samples);
  }

  /// Runs f for the samples first, ..., first + count - 1 of a batch of batch_size samples (see the file
  /// comment): adds the gradient of (sum of these losses) / batch_size into the parameters' grad (+=) and
  /// returns the SUM of these losses. count == 0 returns 0 and changes nothing. Throws dyngraph::Error unless
  /// 0 <= first, 0 <= count and first + count <= batch_size.
  template <class F>
  double run_slice(ad::ParameterStore<Scalar>& store, Index first, Index count, Index batch_size, F&& f) {
    if (first < 0 || count < 0 || first + count > batch_size)
      throw Error("DataParallel: the slice [first, first + count) must lie in the batch");
    if (count == 0) return 0.0;
    const Index threads = static_cast<Index>(workers_.size());
    const Scalar weight = Scalar(1) / static_cast<Scalar>(batch_size);
    auto work = [&](Index t) {
      std::optional<SingleThreadedScope> one_thread_per_worker;
      if (threads > 1) one_thread_per_worker.emplace();
      Worker& w = *workers_[static_cast<std::size_t>(t)];
      w.loss = 0;
      w.error = nullptr;
      try {
        w.grads.resize(static_cast<std::size_t>(store.size()));
        w.live.assign(static_cast<std::size_t>(store.size()), 0);
        const RowMatrix<Scalar> cotangent = RowMatrix<Scalar>::Constant(1, 1, weight);
        for (Index s = first + t * count / threads; s < first + (t + 1) * count / threads; ++s) {
          w.tape.reset();
          const ad::Var<Scalar> loss = f(w.tape, s);
          if (loss.tape != &w.tape || loss.rows() != 1 || loss.cols() != 1)
            throw Error("DataParallel: the sample function must return a 1x1 loss on the tape it was given");
          w.loss += static_cast<double>(loss.value()(0, 0));
          w.tape.backward(loss, cotangent, ad::BackwardOptions{.flush_parameter_grads = false});
          for (const auto& [param, grad] : w.tape.parameter_grads()) {
            if (param->index >= store.size() || &store[param->index] != param)
              throw Error("DataParallel: the sample function used parameter '" + param->name +
                          "' that is not in the store passed to run()");
            const auto i = static_cast<std::size_t>(param->index);
            RowMatrix<Scalar>& acc = w.grads[i];
            if (!w.live[i]) acc.setZero(grad->rows(), grad->cols());  // keeps the buffer of the last run
            w.live[i] = 1;
            acc.noalias() += *grad;
          }
        }
        w.tape.reset();
      } catch (...) {
        w.error = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    for (Index t = 1; t < threads; ++t) pool.emplace_back(work, t);
    work(0);
    for (std::thread& th : pool) th.join();
    for (const auto& w : workers_)
      if (w->error) std::rethrow_exception(w->error);
    double total = 0;
    for (const auto& w : workers_) {
      total += w->loss;
      for (Index i = 0; i < store.size(); ++i)
        if (w->live[static_cast<std::size_t>(i)]) store[i].accumulate_grad(w->grads[static_cast<std::size_t>(i)]);
    }
    return total;
  }

private:
  struct Worker {
    ad::Tape<Scalar> tape;
    std::vector<RowMatrix<Scalar>> grads;  // per parameter index
    std::vector<char> live;                // grads[i] holds this run's gradient
    double loss = 0;
    std::exception_ptr error;
  };
  std::vector<std::unique_ptr<Worker>> workers_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_PARALLEL_DATA_PARALLEL(PREFIX, Scalar) \
  PREFIX template class DataParallel<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_PARALLEL_DATA_PARALLEL)

}  // namespace dyngraph::parallel
