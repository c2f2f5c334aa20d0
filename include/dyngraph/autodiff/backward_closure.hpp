#pragma once
/// \file
/// `BackwardClosure<Scalar>`: the backward closure a tape node holds (`Tape<Scalar>::Backward`), a move-only
/// callable `void(Tape<Scalar>&)` built from any lambda or function object.
///
/// Why not std::function: every tape operation records its own lambda type, and a std::function of each
/// instantiates a manager (copy, destroy and type query, with the lambda's RTTI) besides the call, in every
/// translation unit that records the operation. This holds one plain call function per lambda type and, only
/// for a lambda that is not trivially copyable (one that captures a std::vector, say), one move/destroy
/// function. Lambdas of up to `inline_bytes` are stored in place (no allocation per recorded node), larger ones
/// on the heap. Not copyable: a tape never copies its nodes.
///
/// Thread safety: none (a closure belongs to one node of one tape).

#include <cstddef>
#include <cstring>
#include <new>
#include <type_traits>
#include <utility>

#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::ad {

template <class Scalar>
class Tape;

template <class Scalar>
class BackwardClosure {
public:
  /// Lambdas of at most this many bytes (and nothrow movable) are stored inside the closure.
  static constexpr std::size_t inline_bytes = 96;

  BackwardClosure() noexcept = default;
  BackwardClosure(std::nullptr_t) noexcept {}  // NOLINT: as std::function, `= nullptr` clears
  /// Takes `fn` (moved in). `fn(tape)` must be callable with a Tape<Scalar>&.
  template <class F>
    requires(!std::is_same_v<std::remove_cvref_t<F>, BackwardClosure> &&
             std::is_invocable_v<std::remove_cvref_t<F>&, Tape<Scalar>&>)
  BackwardClosure(F&& fn) {  // NOLINT: implicit, so that set_backward takes a lambda as before
    using Fn = std::remove_cvref_t<F>;
    if constexpr (stored_inline<Fn>) {
      ::new (static_cast<void*>(storage_)) Fn(std::forward<F>(fn));
      call_ = [](void* storage, Tape<Scalar>& tape) { (*std::launder(static_cast<Fn*>(storage)))(tape); };
      if constexpr (!std::is_trivially_copyable_v<Fn>)
        manage_ = [](void* from, void* to) noexcept {
          Fn* f = std::launder(static_cast<Fn*>(from));
          if (to != nullptr) ::new (to) Fn(std::move(*f));
          f->~Fn();
        };
    } else {
      Fn* heap = new Fn(std::forward<F>(fn));
      std::memcpy(storage_, &heap, sizeof heap);
      call_ = [](void* storage, Tape<Scalar>& tape) { (*pointer_in<Fn>(storage))(tape); };
      manage_ = [](void* from, void* to) noexcept {
        if (to != nullptr)
          std::memcpy(to, from, sizeof(Fn*));
        else
          delete pointer_in<Fn>(from);
      };
    }
  }
  BackwardClosure(BackwardClosure&& other) noexcept { take(other); }
  BackwardClosure& operator=(BackwardClosure&& other) noexcept {
    if (this != &other) {
      clear();
      take(other);
    }
    return *this;
  }
  BackwardClosure& operator=(std::nullptr_t) noexcept {
    clear();
    return *this;
  }
  BackwardClosure(const BackwardClosure&) = delete;
  BackwardClosure& operator=(const BackwardClosure&) = delete;
  ~BackwardClosure() { clear(); }

  /// Whether a callable is held.
  explicit operator bool() const noexcept { return call_ != nullptr; }
  /// Runs the callable (precondition: one is held).
  void operator()(Tape<Scalar>& tape) { call_(storage_, tape); }

private:
  template <class Fn>
  static constexpr bool stored_inline = sizeof(Fn) <= inline_bytes &&
                                        alignof(Fn) <= alignof(std::max_align_t) &&
                                        std::is_nothrow_move_constructible_v<Fn>;

  template <class Fn>
  static Fn* pointer_in(void* storage) noexcept {
    Fn* p;
    std::memcpy(&p, storage, sizeof p);
    return p;
  }

  // Moves other's callable here (this holds none) and leaves other empty.
  void take(BackwardClosure& other) noexcept {
    if (other.call_ == nullptr) return;
    if (other.manage_ != nullptr)
      other.manage_(other.storage_, storage_);
    else
      std::memcpy(storage_, other.storage_, inline_bytes);
    call_ = std::exchange(other.call_, nullptr);
    manage_ = std::exchange(other.manage_, nullptr);
  }

  void clear() noexcept {
    if (manage_ != nullptr) manage_(storage_, nullptr);
    call_ = nullptr;
    manage_ = nullptr;
  }

  alignas(std::max_align_t) unsigned char storage_[inline_bytes];
  void (*call_)(void*, Tape<Scalar>&) = nullptr;
  // Moves the callable from `from` to `to` and destroys it at `from`, or only destroys it when `to` is null;
  // null for a trivially copyable callable stored in place (moved by copying the bytes, nothing to destroy).
  void (*manage_)(void*, void*) noexcept = nullptr;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_BACKWARD_CLOSURE(PREFIX, Scalar) PREFIX template class BackwardClosure<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_BACKWARD_CLOSURE)

}  // namespace dyngraph::ad
