#pragma once
/// \file
/// Learning-rate schedules: a Schedule maps the global step (0, 1, 2, ... = the number of optimizer steps
/// already taken) to a factor of the base learning rate. Schedules compose:
///
///     auto s = optim::linear_warmup(100).then(100, optim::cosine_decay(900, 0.05));  // warm-up, then cosine
///     opt.set_learning_rate(base_lr * s(opt.steps()));  opt.step(store);
///
/// `a * b` multiplies two schedules; `a.then(k, b)` follows a for steps < k and b (restarted at 0) after.
/// A Schedule is a value (copyable, immutable, safe to share between threads).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <utility>

#include "dyngraph/util/error.hpp"

namespace dyngraph::optim {

class Schedule {
public:
  using Fn = std::function<double(std::int64_t)>;
  /// The constant factor 1.
  Schedule() : fn_([](std::int64_t) { return 1.0; }) {}
  explicit Schedule(Fn fn) : fn_(std::move(fn)) {}

  /// The factor at `step` (>= 0).
  double operator()(std::int64_t step) const { return fn_(step); }

  /// This schedule for steps < `switch_step`, then `next` evaluated at (step - switch_step).
  Schedule then(std::int64_t switch_step, Schedule next) const {
    Fn first = fn_;
    return Schedule(
        [first, switch_step, next](std::int64_t s) { return s < switch_step ? first(s) : next(s - switch_step); });
  }

  friend Schedule operator*(const Schedule& a, const Schedule& b) {
    return Schedule([a, b](std::int64_t s) { return a(s) * b(s); });
  }

private:
  Fn fn_;
};

/// Factor 1 at every step.
inline Schedule constant_schedule() { return Schedule(); }

/// gamma^floor(step / step_size) (torch StepLR).
inline Schedule step_decay(std::int64_t step_size, double gamma) {
  if (step_size <= 0) throw Error("step_decay: step_size must be > 0");
  return Schedule([step_size, gamma](std::int64_t s) { return std::pow(gamma, static_cast<double>(s / step_size)); });
}

/// Cosine from 1 at step 0 down to `min_factor` at `total_steps`, constant afterwards (torch
/// CosineAnnealingLR with eta_min = min_factor * base lr, without restarts).
inline Schedule cosine_decay(std::int64_t total_steps, double min_factor = 0.0) {
  if (total_steps <= 0) throw Error("cosine_decay: total_steps must be > 0");
  return Schedule([total_steps, min_factor](std::int64_t s) {
    const double x = static_cast<double>(std::min(s, total_steps)) / static_cast<double>(total_steps);
    return min_factor + (1.0 - min_factor) * 0.5 * (1.0 + std::cos(std::numbers::pi * x));
  });
}

/// Linear warm-up: (step + 1) / warmup_steps for step < warmup_steps, then 1 (the first step already
/// trains, with factor 1 / warmup_steps).
inline Schedule linear_warmup(std::int64_t warmup_steps) {
  if (warmup_steps <= 0) throw Error("linear_warmup: warmup_steps must be > 0");
  return Schedule([warmup_steps](std::int64_t s) {
    return s < warmup_steps ? static_cast<double>(s + 1) / static_cast<double>(warmup_steps) : 1.0;
  });
}

}  // namespace dyngraph::optim
