#pragma once
/// \file
/// The learning-rate schedule of train::fit, adapted to the run's bound: a linear warm-up over W steps, then a
/// cosine from the base rate down to `min_factor` x base at the end of the run.
///
///     factor(step) = (step + 1) / W                                        for step < W
///                  = min + (1 - min) (1 + cos(pi p)) / 2                   after, p in [0, 1]
///     p = max((step - W) / (planned_steps - W), elapsed / max_seconds)     (each part only if that bound is set)
///
/// planned_steps is the smaller of epochs x steps-per-epoch and max_steps, fixed when the run starts (a resumed
/// run keeps it); W = clamp(round(warmup_fraction x planned_steps), 1, max_warmup_steps), or max_warmup_steps
/// when only a time bound is set. Under a time bound the factor depends on the wall clock, so such runs are not
/// reproducible bit for bit (step and epoch bounds are). Value type.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>

namespace dyngraph::train {

struct LearningRatePlan {
  std::int64_t planned_steps = 0;  ///< 0: no step bound (time bound only)
  std::int64_t warmup_steps = 1;
  double max_seconds = 0;          ///< 0: no time bound
  double min_factor = 0.05;

  /// The plan for a run bounded by `planned_steps` (0: none) and `max_seconds` (0: none).
  static LearningRatePlan for_bounds(std::int64_t planned_steps, double max_seconds, double warmup_fraction,
                                     std::int64_t max_warmup_steps, double min_factor) {
    LearningRatePlan p;
    p.planned_steps = planned_steps;
    p.max_seconds = max_seconds;
    p.min_factor = min_factor;
    const auto from_fraction = static_cast<std::int64_t>(std::llround(warmup_fraction * static_cast<double>(planned_steps)));
    p.warmup_steps = std::max<std::int64_t>(1, planned_steps > 0 ? std::min(from_fraction, max_warmup_steps) : max_warmup_steps);
    return p;
  }

  /// The factor of the base learning rate for the step after `step` completed steps, `elapsed_seconds` in.
  double factor(std::int64_t step, double elapsed_seconds) const {
    if (step < warmup_steps) return static_cast<double>(step + 1) / static_cast<double>(warmup_steps);
    double progress = 0;
    if (planned_steps > warmup_steps)
      progress = static_cast<double>(step - warmup_steps) / static_cast<double>(planned_steps - warmup_steps);
    if (max_seconds > 0) progress = std::max(progress, elapsed_seconds / max_seconds);
    progress = std::clamp(progress, 0.0, 1.0);
    return min_factor + (1.0 - min_factor) * 0.5 * (1.0 + std::cos(std::numbers::pi * progress));
  }
};

}  // namespace dyngraph::train
