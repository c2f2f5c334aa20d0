#pragma once
/// \file
/// Reverse-mode automatic differentiation over matrices: `Tape` (a Wengert list of matrix nodes),
/// `Var` (a cheap handle to one node), `NoGradGuard` and `backward`.
///
/// Design. Every operation appends one node holding its value (RowMatrix<Scalar>, rows x cols) and, when a
/// gradient is needed, a backward closure that captures node indices (never pointers: the node vector may
/// grow). Creation order is a topological order, so `backward` is one reverse sweep with no sort and no
/// visited set. Gradients are allocated lazily (zero-initialised on first use) and accumulate (+=); an
/// operation whose contribution covers a whole gradient may assign it instead when it is the first
/// (`Tape::grad_target`), which skips the zero-fill.
/// Parameters own their storage outside the tape (see parameter.hpp); a parameter leaf reads the
/// parameter's value in place, and in a backward that flushes parameter gradients (the default) its
/// contributions are added straight into `Parameter::grad`, in sweep order, with no gradient copy on the tape.
///
/// Lifetimes: a Var is valid until its tape is reset or destroyed. A parameter (and any matrix given to
/// `constant_ref`) must outlive the tape's use of it. Thread safety: a Tape is single-threaded; distinct
/// tapes may read the same ParameterStore concurrently if gradient flushing is serialised (use
/// `BackwardOptions::flush_parameter_grads = false` and `parameter_grads()` for per-thread gradients).

#include <cassert>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "dyngraph/autodiff/backward_closure.hpp"
#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::ad {

template <class Scalar>
class Tape;

/// Handle to one node of a tape: a tape pointer and the node's index. Copy freely.
template <class Scalar>
struct Var {
  Tape<Scalar>* tape = nullptr;
  Index id = -1;

  bool valid() const noexcept { return tape != nullptr && id >= 0; }
  /// The node's value (rows x cols).
  const RowMatrix<Scalar>& value() const { return tape->value(id); }
  /// The node's gradient; an empty matrix when no gradient has reached the node. After backward only leaves
  /// (inputs) keep theirs; parameter gradients are in Parameter::grad.
  const RowMatrix<Scalar>& grad() const { return tape->grad(id); }
  Index rows() const { return value().rows(); }
  Index cols() const { return value().cols(); }
  bool requires_grad() const { return tape->requires_grad(id); }
};

/// Options of Tape::backward.
struct BackwardOptions {
  /// Add the gradients of parameter leaves into Parameter::grad: during the sweep, each contribution straight
  /// into it (a leaf that already holds a gradient on the tape from an earlier non-flushing backward keeps
  /// accumulating there and is added at the end). Set false to keep them on the tape and read them with
  /// Tape::parameter_grads (data-parallel training). If a backward closure throws, Parameter::grad may hold
  /// part of the pass's contributions.
  bool flush_parameter_grads = true;
};

/// A tape of matrix-valued nodes. Scalar is float (training) or double (gradient checks).
template <class Scalar>
class Tape {
public:
  using Matrix = RowMatrix<Scalar>;
  /// A node's backward closure: any callable void(Tape&), moved in (backward_closure.hpp).
  using Backward = BackwardClosure<Scalar>;

  Tape() = default;
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  // ---- leaves

  /// A constant leaf holding `value` (moved in). Never receives a gradient.
  Var<Scalar> constant(Matrix value) {
    const Index id = push_leaf(false);
    nodes_[static_cast<std::size_t>(id)].value = std::move(value);
    return {this, id};
  }
  /// A constant leaf that reads `value` in place (no copy). `value` must outlive the tape's current use.
  Var<Scalar> constant_ref(const Matrix& value) {
    const Index id = push_leaf(false);
    nodes_[static_cast<std::size_t>(id)].external = &value;
    return {this, id};
  }
  /// A differentiable leaf holding `value` (its gradient stays on the tape; read it with Var::grad).
  /// In no-grad mode it is a constant.
  Var<Scalar> input(Matrix value) {
    const Index id = push_leaf(grad_enabled_);
    nodes_[static_cast<std::size_t>(id)].value = std::move(value);
    return {this, id};
  }
  /// The leaf of parameter `p`: reads p.value in place; its gradient is added into p.grad by backward.
  /// Calling it again for the same parameter before reset() returns the same node.
  Var<Scalar> param(Parameter<Scalar>& p) {
    auto it = param_nodes_.find(&p);
    if (it != param_nodes_.end() && requires_grad(it->second) == grad_enabled_) return {this, it->second};
    const Index id = push_leaf(grad_enabled_);
    Node& n = nodes_[static_cast<std::size_t>(id)];
    n.external = &p.value;
    n.parameter = &p;
    param_nodes_.insert_or_assign(&p, id);
    param_order_.push_back(id);
    return {this, id};
  }

  // ---- state

  /// Number of nodes recorded since the last reset.
  Index size() const noexcept { return used_; }
  /// Drops every node (Vars become invalid) but keeps the node slots and their matrix buffers, so a training
  /// loop that records the same shapes each step stops allocating after the first step.
  void reset() noexcept {
    for (Index i = 0; i < used_; ++i) {
      Node& n = nodes_[static_cast<std::size_t>(i)];
      n.backward = nullptr;
      n.external = nullptr;
      n.parameter = nullptr;
      n.grad_live = false;
      n.grad_in_parameter = false;
      n.requires_grad = false;
    }
    used_ = 0;
    param_nodes_.clear();
    param_order_.clear();
  }
  /// Whether operations record backward closures (false inside a NoGradGuard).
  bool grad_enabled() const noexcept { return grad_enabled_; }
  void set_grad_enabled(bool on) noexcept { grad_enabled_ = on; }

  // ---- node access (for operation authors)

  const Matrix& value(Index id) const {
    assert(id >= 0 && id < used_);
    const Node& n = nodes_[static_cast<std::size_t>(id)];
    return n.external != nullptr ? *n.external : n.value;
  }
  /// Writable value of a node created by an operation (not of a leaf that reads external storage).
  Matrix& value_mut(Index id) {
    assert(id >= 0 && id < used_ && nodes_[static_cast<std::size_t>(id)].external == nullptr);
    return nodes_[static_cast<std::size_t>(id)].value;
  }
  bool requires_grad(Index id) const noexcept { return nodes_[static_cast<std::size_t>(id)].requires_grad; }
  /// True once a gradient has been accumulated into the node.
  bool has_grad(Index id) const noexcept { return nodes_[static_cast<std::size_t>(id)].grad_live; }
  /// The node's gradient (same shape as its value), or an empty matrix if none has reached it.
  const Matrix& grad(Index id) const {
    const Node& n = nodes_[static_cast<std::size_t>(id)];
    if (!n.grad_live) return empty_;
    return n.grad_in_parameter ? n.parameter->grad : n.grad;
  }
  /// The node's gradient for accumulation (+=): allocated and zeroed on first use. For a parameter leaf during
  /// a flushing backward (BackwardOptions) it is the parameter's own gradient (zeroed only if it had none).
  Matrix& grad_acc(Index id) {
    Node& n = nodes_[static_cast<std::size_t>(id)];
    if (n.grad_in_parameter) return n.parameter->grad;
    if (!n.grad_live) {
      if (n.parameter != nullptr && route_parameter_grads_) {
        if (!n.parameter->has_grad()) n.parameter->grad.setZero(n.external->rows(), n.external->cols());
        n.grad_live = n.grad_in_parameter = true;
        return n.parameter->grad;
      }
      const Matrix& v = n.external != nullptr ? *n.external : n.value;
      n.grad.setZero(v.rows(), v.cols());
      n.grad_live = true;
    }
    return n.grad;
  }
  /// Where a contribution that writes EVERY entry of node `id`'s gradient goes. `assign` is true for the first
  /// contribution to an operation's node (not a leaf) in this sweep: `grad` is then allocated but not
  /// initialised, and the caller must assign (=) every entry instead of adding. Otherwise it is grad_acc(id)
  /// and the caller adds (+=). An assigned entry may be -0 where the sum into zeros would be +0; such a gradient
  /// is only read by backward closures (a leaf's gradient, including a parameter's, is never assigned), which
  /// multiply or add it and never branch on its sign, so no result changes. The library's operations write
  /// either case with detail::add_grad_term (0 + term when assigned: the values of adding into zeros exactly).
  struct GradTarget {
    Matrix& grad;
    bool assign;
  };
  GradTarget grad_target(Index id) {
    Node& n = nodes_[static_cast<std::size_t>(id)];
    if (n.grad_live || !n.backward) return {grad_acc(id), false};
    n.grad.resize(n.value.rows(), n.value.cols());
    n.grad_live = true;
    return {n.grad, true};
  }
  Var<Scalar> var(Index id) noexcept { return {this, id}; }

  /// Appends a node computed from `parents` with an uninitialised rows x cols value. It requires a gradient
  /// iff gradients are enabled and some parent requires one. Returns its index; attach the backward closure
  /// with set_backward only when requires_grad(id). References to node values obtained before this call may
  /// be invalidated (external values are not).
  Index push_op(Index rows, Index cols, std::initializer_list<Index> parents) {
    bool rg = false;
    if (grad_enabled_)
      for (Index p : parents) rg = rg || requires_grad(p);
    const Index id = push_leaf(rg);
    nodes_[static_cast<std::size_t>(id)].value.resize(rows, cols);
    return id;
  }
  /// Same, for a variable number of parents.
  Index push_op(Index rows, Index cols, const std::vector<Index>& parents) {
    bool rg = false;
    if (grad_enabled_)
      for (Index p : parents) rg = rg || requires_grad(p);
    const Index id = push_leaf(rg);
    nodes_[static_cast<std::size_t>(id)].value.resize(rows, cols);
    return id;
  }
  /// Sets the backward closure of node `id`. The closure reads grad(id) and adds into grad_acc(parent) for
  /// parents that require a gradient. It must capture indices, never node references.
  void set_backward(Index id, Backward fn) { nodes_[static_cast<std::size_t>(id)].backward = std::move(fn); }

  // ---- backward

  /// Reverse sweep from `out`, seeded with d(out) += `cotangent` (same shape as out's value).
  /// Accumulates into the gradients of the leaves (inputs and parameters). Gradients of intermediate nodes
  /// are consumed by the sweep (as in torch, only leaves keep a gradient), so several backward calls on one
  /// tape, for the same or different outputs, each add exactly their own contribution. With default options
  /// parameter gradients are then added into Parameter::grad and cleared on the tape.
  void backward(Var<Scalar> out, const Matrix& cotangent, BackwardOptions opt = {}) {
    check_var(out, "backward");
    const Matrix& v = value(out.id);
    if (cotangent.rows() != v.rows() || cotangent.cols() != v.cols())
      dyngraph::detail::throw_message<Error>({"backward: cotangent is ", cotangent.rows(), "x", cotangent.cols(),
                                              " but the output is ", v.rows(), "x", v.cols()});
    if (!requires_grad(out.id)) return;
    route_parameter_grads_ = opt.flush_parameter_grads;
    try {
      grad_acc(out.id).noalias() += cotangent;
      sweep(out.id);
    } catch (...) {
      end_routing();
      throw;
    }
    end_routing();
    if (opt.flush_parameter_grads) flush_parameter_grads();
  }
  /// Reverse sweep from a 1 x 1 `loss`, seeded with 1.
  void backward(Var<Scalar> loss, BackwardOptions opt = {}) {
    check_var(loss, "backward");
    const Matrix& v = value(loss.id);
    if (v.rows() != 1 || v.cols() != 1)
      dyngraph::detail::throw_message<Error>({"backward: the loss must be 1x1, got ", v.rows(), "x", v.cols(),
                                              " (pass a cotangent for non-scalar outputs)"});
    backward(loss, Matrix::Ones(1, 1), opt);
  }

  /// Parameter leaves that hold a gradient on the tape (only non-empty after backward with
  /// flush_parameter_grads = false), in the order the parameters were first used.
  std::vector<std::pair<Parameter<Scalar>*, const Matrix*>> parameter_grads() const {
    std::vector<std::pair<Parameter<Scalar>*, const Matrix*>> out;
    for (Index id : param_order_) {
      const Node& n = nodes_[static_cast<std::size_t>(id)];
      if (n.grad_live) out.emplace_back(n.parameter, &n.grad);
    }
    return out;
  }
  /// Adds the tape's parameter gradients into Parameter::grad and clears them on the tape.
  void flush_parameter_grads() {
    for (Index id : param_order_) {
      Node& n = nodes_[static_cast<std::size_t>(id)];
      if (!n.grad_live) continue;
      n.parameter->accumulate_grad(n.grad);
      n.grad_live = false;
    }
  }

  /// Throws dyngraph::Error unless `v` is a live node of this tape. `what` names the caller.
  void check_var(Var<Scalar> v, const char* what) const {
    if (v.tape != this || v.id < 0 || v.id >= used_)
      dyngraph::detail::throw_message<Error>({what, ": variable does not belong to this tape (or the tape was reset)"});
  }

private:
  struct Node {
    Matrix value;
    const Matrix* external = nullptr;      // leaf reading outside storage (parameter or constant_ref)
    Parameter<Scalar>* parameter = nullptr;  // set for parameter leaves
    Matrix grad;
    Backward backward;
    bool grad_live = false;
    bool grad_in_parameter = false;  // a parameter leaf whose gradient is parameter->grad (flushing backward)
    bool requires_grad = false;
  };

  Index push_leaf(bool requires_grad) {
    if (used_ == static_cast<Index>(nodes_.size())) nodes_.emplace_back();
    Node& n = nodes_[static_cast<std::size_t>(used_)];
    n.requires_grad = requires_grad;
    n.grad_live = false;
    return used_++;
  }

  // After a sweep: routed parameter leaves hold nothing on the tape (their contributions are in
  // Parameter::grad already), and later grad_acc calls allocate on the tape again.
  void end_routing() noexcept {
    route_parameter_grads_ = false;
    for (Index id : param_order_) {
      Node& n = nodes_[static_cast<std::size_t>(id)];
      if (!n.grad_in_parameter) continue;
      n.grad_in_parameter = false;
      n.grad_live = false;
    }
  }

  void sweep(Index from) {
    for (Index id = from; id >= 0; --id) {
      Node& n = nodes_[static_cast<std::size_t>(id)];
      if (!n.grad_live || !n.backward) continue;
      n.backward(*this);
      // Consumed: a later backward (another loss on the same tape) must not propagate it again.
      n.grad_live = false;
    }
  }

  std::vector<Node> nodes_;
  Index used_ = 0;
  bool grad_enabled_ = true;
  bool route_parameter_grads_ = false;  // during a flushing backward's sweep
  std::unordered_map<const Parameter<Scalar>*, Index> param_nodes_;
  std::vector<Index> param_order_;
  Matrix empty_;
};

namespace detail {

/// Entry `to` of a Tape::grad_target gradient after one contribution's term: the term added into it, or into 0
/// when the target is assigned (its entries are then uninitialised, and not read). The value of adding into a
/// zero-filled gradient, sign of zero included, with one loop for both cases in the source (less code in a
/// header-only user's file than a loop per case). Inlined, a product term contracts with the sum as in
/// `to += a * b` (fma(a, b, 0) when assigned, which rounds as a * b).
template <class Scalar>
void add_grad_term(Scalar& to, bool assign, Scalar term) {
  to = (assign ? Scalar(0) : to) + term;
}

}  // namespace detail

/// Disables gradient recording on a tape for its lifetime (inference): operations record values only, no
/// closures, and no gradient memory is allocated. Restores the previous mode on destruction.
template <class Scalar>
class NoGradGuard {
public:
  explicit NoGradGuard(Tape<Scalar>& tape) : tape_(tape), previous_(tape.grad_enabled()) {
    tape.set_grad_enabled(false);
  }
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;
  ~NoGradGuard() { tape_.set_grad_enabled(previous_); }

private:
  Tape<Scalar>& tape_;
  bool previous_;
};

/// Free-function forms of Tape::backward.
template <class Scalar>
void backward(Var<Scalar> loss, BackwardOptions opt = {}) {
  loss.tape->backward(loss, opt);
}
template <class Scalar>
void backward(Var<Scalar> out, const RowMatrix<Scalar>& cotangent, BackwardOptions opt = {}) {
  out.tape->backward(out, cotangent, opt);
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_TAPE(PREFIX, Scalar) \
  PREFIX template struct Var<Scalar>; \
  PREFIX template class Tape<Scalar>; \
  PREFIX template class NoGradGuard<Scalar>; \
  PREFIX template void backward<Scalar>(Var<Scalar>, BackwardOptions); \
  PREFIX template void backward<Scalar>(Var<Scalar>, const RowMatrix<Scalar>&, BackwardOptions);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_TAPE)

}  // namespace dyngraph::ad
