#pragma once
/// \file
/// The optimizer interface shared by Adam, AdamW and SGD: a learning rate, a step counter, and per-parameter
/// state buffers keyed by parameter NAME (never by address or index), so state survives rebuilding a model
/// and round-trips through a checkpoint (io/checkpoint.hpp) bit for bit.
///
/// Semantics follow torch.optim: `step(store)` updates every parameter of the store that holds a gradient
/// (Parameter::has_grad) from its current gradient, and skips the others (their state is not touched, as
/// torch skips parameters whose .grad is None). It never zeroes gradients; call store.zero_grad(), which
/// keeps zero-filled gradients: those count as gradients (torch 1.x's zero_grad(set_to_none=False)), so
/// momentum keeps moving such parameters.
///
/// Thread safety: an optimizer is single-threaded; step() writes parameter values and needs exclusive access
/// to the store.

#include <cstdint>
#include <map>
#include <string>
#include <string_view>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/util/error.hpp"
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
  void step(ad::ParameterStore<Scalar>& store) {
    for (ad::Parameter<Scalar>& p : store) {
      if (p.grad.size() == 0) continue;
      if (p.grad.rows() != p.value.rows() || p.grad.cols() != p.value.cols())
        throw Error("optimizer: gradient of '" + p.name + "' has the wrong shape");
      update(p, state_[p.name]);
    }
    ++steps_;
  }

  /// The learning rate the next step() uses. Schedules set it before each step (schedule.hpp).
  double learning_rate() const noexcept { return lr_; }
  void set_learning_rate(double lr) noexcept { lr_ = lr; }

  /// Number of completed step() calls (the global step, also the input of a learning-rate schedule).
  std::int64_t steps() const noexcept { return steps_; }

  /// Per-parameter state, by parameter name. Read by checkpoints; mutable access restores it.
  const State& state() const noexcept { return state_; }
  /// Replaces the whole state (checkpoint restore). The caller checks names and shapes.
  void restore(State state, std::int64_t steps, double lr) {
    state_ = std::move(state);
    steps_ = steps;
    lr_ = lr;
  }

protected:
  explicit Optimizer(double lr) : lr_(lr) {
    if (!(lr >= 0)) throw Error("optimizer: learning rate must be >= 0");
  }
  /// Updates one parameter in place from p.grad (assigns p.value) and advances its state.
  virtual void update(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s) = 0;

  /// The named buffer of `s`, created as zeros shaped like `p.value` on first use.
  static RowMatrix<Scalar>& buffer(ParameterState<Scalar>& s, const std::string& name, const ad::Parameter<Scalar>& p) {
    auto [it, inserted] = s.buffers.try_emplace(name);
    if (inserted) it->second.setZero(p.value.rows(), p.value.cols());
    return it->second;
  }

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
