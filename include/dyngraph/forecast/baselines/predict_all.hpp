#pragma once
/// \file
/// Running a forecaster over many cases on several threads:
///  - `for_each_case_parallel(count, threads, f)`: f(i) for i = 0..count-1, the results in index order;
///  - `predict_all(model, cases, threads)`: model.predict(case) for every case (a Predictor's predict must be
///    thread safe, as the baselines' and progd::Predictor's are).
/// Each index is computed on its own, so the results do not depend on the thread count. Exceptions are carried
/// to the caller: when f throws, no further index is started, the threads are joined and the exception of the
/// lowest failing index among those that ran is rethrown (its type unchanged), never std::terminate.

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <span>
#include <thread>
#include <type_traits>
#include <vector>

#include "dyngraph/forecast/baselines/predictor.hpp"

namespace dyngraph::forecast {

/// The results of f(0), ..., f(count - 1), computed on up to `threads` threads (0 counts as 1). See the file
/// comment for exceptions. f runs concurrently and must only read shared state.
template <class F>
auto for_each_case_parallel(std::size_t count, unsigned threads, F&& f)
    -> std::vector<std::invoke_result_t<F&, std::size_t>> {
  std::vector<std::invoke_result_t<F&, std::size_t>> out(count);
  std::atomic<std::size_t> next{0};
  std::atomic<bool> failed{false};
  std::exception_ptr failure;
  std::size_t failure_index = count;
  std::mutex failure_mutex;
  auto work = [&] {
    while (!failed.load()) {
      const std::size_t i = next++;
      if (i >= count) return;
      try {
        out[i] = std::invoke(f, i);
      } catch (...) {
        const std::lock_guard lock(failure_mutex);
        if (i < failure_index) {
          failure = std::current_exception();
          failure_index = i;
        }
        failed = true;
      }
    }
  };
  const std::size_t workers = std::clamp<std::size_t>(threads, 1, std::max<std::size_t>(count, 1));
  {
    std::vector<std::jthread> pool;
    for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(work);
    work();
  }  // joins
  if (failure) std::rethrow_exception(failure);
  return out;
}

/// model.predict(c) for every case of `cases`, in case order, on up to `threads` threads.
inline std::vector<Prediction> predict_all(const Predictor& model, std::span<const Scenario> cases, unsigned threads) {
  return for_each_case_parallel(cases.size(), threads, [&](std::size_t i) { return model.predict(cases[i]); });
}

}  // namespace dyngraph::forecast
