#pragma once
/// \file
/// The optimizer interface shared by Adam, AdamW and SGD: a learning rate, a step counter, and per-parameter
/// state buffers keyed by parameter NAME (never by address or index), so state survives rebuilding a model
/// and round-trips through a checkpoint (io/checkpoint.hpp) bit for bit.
///
/// Semantics follow torch.optim: `step(store)` updates every parameter of the store that holds a gradient
/// (Parameter::has_grad) from its current gradient, and skips the others (their state is not touched, as
/// torch skips parameters whose .grad is None). It zeroes gradients only when asked (step's Gradients::zero);
/// otherwise call store.zero_grad(), which
/// keeps zero-filled gradients: those count as gradients (torch 1.x's zero_grad(set_to_none=False)), so
/// momentum keeps moving such parameters.
///
/// Thread safety: one step() at a time per optimizer; step() writes parameter values and needs exclusive access
/// to the store. step() itself splits the element-wise update over the intra-op threads (parallel/intra_op.hpp)
/// in gradient chunks (ad::ParameterStore::for_each_gradient_chunk; on the calling thread alone inside a
/// parallel::SingleThreadedScope); every element is updated by the same formula whatever the chunk, so values
/// and state buffers are the same bit for bit at any thread count.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::optim {

/// State one optimizer keeps for one parameter: its own update count (torch's state['step']) and named
/// buffers with the parameter's shape (e.g. "exp_avg", "exp_avg_sq", "momentum_buffer").
template <class Scalar>
struct ParameterState {
  std::int64_t step = 0;
  std::map<std::string, RowMatrix<Scalar>> buffers;
};

/// Base class of the optimizers. Owns the learning rate, the number of step() calls and the state map.
template <class Scalar>
class Optimizer {
public:
  using State = std::map<std::string, ParameterState<Scalar>>;

  virtual ~Optimizer() = default;

  /// Short name of the algorithm ("adam", "adamw", "sgd"); checkpoints refuse to load another kind's state.
  virtual std::string_view kind() const = 0;

  /// Applies one update to every parameter of `store` that has a gradient (see the file comment), then
  /// increments steps(). Throws dyngraph::Error if a gradient's shape differs from its value's.
  void step(ad::ParameterStore<Scalar>& store) { step(store, Scalar(1)); }

  /// What step() leaves in the gradients it read.
  enum class Gradients {
    keep,  ///< unchanged
    zero,  ///< zero-filled, as store.zero_grad() leaves them (still gradients: Parameter::has_grad)
  };

  /// step(store) as if every gradient had first been multiplied by grad_scale in place (g *= grad_scale, as
  /// clip_grad_norm rescales), without writing the gradients: values and state come out bit for bit as from that
  /// rescale followed by step(store), with one pass over the gradients fewer; the gradients keep their values.
  /// grad_scale == 1 is step(store). With `after` = Gradients::zero, each chunk of a gradient is zero-filled right
  /// after its update read it (while it is in cache): the same state as step() followed by store.zero_grad(),
  /// without zero_grad's pass over the gradients; a training loop that zeroes this way calls zero_grad() only
  /// before its first step.
  void step(ad::ParameterStore<Scalar>& store, Scalar grad_scale, Gradients after = Gradients::keep) {
    // Serial part, in registration order: checks, state lookup (may insert), step counts, buffer allocation.
    std::vector<ParameterState<Scalar>*> states(static_cast<std::size_t>(store.size()), nullptr);
    for (ad::Parameter<Scalar>& p : store) {
      if (p.grad.size() == 0) continue;
      if (p.grad.rows() != p.value.rows() || p.grad.cols() != p.value.cols())
        dyngraph::detail::throw_message<Error>({"optimizer: gradient of '", p.name, "' has the wrong shape"});
    }
    for (ad::Parameter<Scalar>& p : store) {
      if (p.grad.size() == 0) continue;
      ParameterState<Scalar>& s = state_[p.name];
      begin_update(p, s);
      states[static_cast<std::size_t>(p.index)] = &s;
    }
    // Element-wise part, over the intra-op threads: reads the state map only (find), writes disjoint elements.
    // A scaled chunk is rounded into a buffer of its own first (the product g * grad_scale as the in-place
    // rescale stores it, never contracted into the update's arithmetic), which stays in cache.
    store.for_each_gradient_chunk([&](ad::Parameter<Scalar>& p, Index, Index begin, Index end) {
      const Scalar* g = p.grad.data() + begin;
      thread_local std::vector<Scalar> scaled;
      if (grad_scale != Scalar(1)) {
        scaled.resize(static_cast<std::size_t>(end - begin));
        for (Index i = 0; i < end - begin; ++i) scaled[static_cast<std::size_t>(i)] = g[i] * grad_scale;
        g = scaled.data();
      }
      update_elements(p, *states[static_cast<std::size_t>(p.index)], g, begin, end);
      if (after == Gradients::zero) std::fill(p.grad.data() + begin, p.grad.data() + end, Scalar(0));
    });
    ++steps_;
  }

  /// The learning rate the next step() uses. Schedules set it before each step (schedule.hpp).
  double learning_rate() const noexcept { return lr_; }
  void set_learning_rate(double lr) noexcept { lr_ = lr; }

  /// Number of completed step() calls (the global step, also the input of a learning-rate schedule).
  std::int64_t steps() const noexcept { return steps_; }

  /// Per-parameter state, by parameter name. Read by checkpoints; mutable access restores it.
  const State& state() const noexcept { return state_; }

  /// Why this optimizer could not continue from `state`, `steps` and `lr` (nullopt: it can). `where` is the
  /// parameter name ("" for steps/lr) and `what` the buffer name, "step", "steps" or "lr". Refused: a learning
  /// rate that is NaN, infinite or negative; a step count outside 0..kMaxSteps or a parameter's count above
  /// the global one; a buffer this kind does not keep (buffer_names); a non-finite buffer value; and what the
  /// kind itself rejects (buffer_value_problem, e.g. Adam's negative second moment).
  struct StateProblem {
    std::string where, what, problem;
  };
  std::optional<StateProblem> restore_problem(const State& state, std::int64_t steps, double lr) const {
    if (!std::isfinite(lr) || lr < 0) return StateProblem{"", "lr", "learning rate " + std::to_string(lr) + ", expected finite and >= 0"};
    if (steps < 0 || steps > kMaxSteps)
      return StateProblem{"", "steps", std::to_string(steps) + " is outside 0.." + std::to_string(kMaxSteps)};
    const std::vector<std::string> known = buffer_names();
    for (const auto& [name, s] : state) {
      if (s.step < 0 || s.step > steps)
        return StateProblem{name, "step", std::to_string(s.step) + " is outside 0.." + std::to_string(steps) +
                                              " (the optimizer's step count)"};
      for (const auto& [buf, m] : s.buffers) {
        if (std::find(known.begin(), known.end(), buf) == known.end())
          return StateProblem{name, buf, "'" + std::string(kind()) + "' keeps no buffer of this name"};
        for (Index i = 0; i < m.size(); ++i) {
          if (!std::isfinite(static_cast<double>(m.data()[i])))
            return StateProblem{name, buf, "element " + std::to_string(i) + " is not finite"};
          if (auto p = buffer_value_problem(buf, m.data()[i]))
            return StateProblem{name, buf, "element " + std::to_string(i) + ": " + *p};
        }
      }
    }
    return std::nullopt;
  }

  /// Replaces the whole state (checkpoint restore). The caller checks names and shapes. Throws dyngraph::Error
  /// (and changes nothing) if restore_problem finds one.
  void restore(State state, std::int64_t steps, double lr) {
    if (auto p = restore_problem(state, steps, lr))
      throw Error("optimizer restore: " + (p->where.empty() ? "" : "'" + p->where + "' ") + p->what + ": " + p->problem);
    state_ = std::move(state);
    steps_ = steps;
    lr_ = lr;
  }

  /// Largest step count a restored optimizer accepts (2^53: exact in double, far from int64 overflow).
  static constexpr std::int64_t kMaxSteps = std::int64_t{1} << 53;

protected:
  explicit Optimizer(double lr) : lr_(lr) {
    if (!(lr >= 0)) throw Error("optimizer: learning rate must be >= 0");
  }
  /// Advances the state of p for the step about to be taken (its step count; buffers created with `buffer`).
  /// Called on the calling thread, once per parameter with a gradient, before any update_elements.
  virtual void begin_update(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s) = 0;
  /// Updates elements [begin, end) of p.value (assigns) and of the buffers of s from the gradient `grad`, whose
  /// grad[i - begin] is element i's (p.grad's entries, or their rescaled copy). Called concurrently for disjoint
  /// ranges of one parameter and of different ones: reads s (the buffers through `buffer_data`) and writes only
  /// those elements.
  virtual void update_elements(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s, const Scalar* grad, Index begin,
                               Index end) const = 0;
  /// The buffers this kind keeps per parameter (restore refuses others).
  virtual std::vector<std::string> buffer_names() const = 0;
  /// Why `value` cannot be an element of buffer `name` beyond being finite (nullopt: it can).
  virtual std::optional<std::string> buffer_value_problem(const std::string& /*name*/, Scalar /*value*/) const {
    return std::nullopt;
  }

  /// The named buffer of `s`, created as zeros shaped like `p.value` on first use.
  static RowMatrix<Scalar>& buffer(ParameterState<Scalar>& s, const std::string& name, const ad::Parameter<Scalar>& p) {
    auto [it, inserted] = s.buffers.try_emplace(name);
    if (inserted) it->second.setZero(p.value.rows(), p.value.cols());
    return it->second;
  }
  /// The storage of the existing buffer `name` of `s` (a lookup only: safe from concurrent update_elements).
  static Scalar* buffer_data(ParameterState<Scalar>& s, const std::string& name) { return s.buffers.find(name)->second.data(); }

private:
  double lr_;
  std::int64_t steps_ = 0;
  State state_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_OPTIM_OPTIMIZER(PREFIX, Scalar) \
  PREFIX template struct ParameterState<Scalar>; \
  PREFIX template class Optimizer<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_OPTIMIZER)

}  // namespace dyngraph::optim
