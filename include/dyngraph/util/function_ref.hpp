#pragma once
/// \file
/// `FunctionRef<R(Args...)>`: a non-owning reference to a callable object with that signature (a lambda, a
/// function object, a function pointer variable), called through one function pointer.
///
///     double apply(FunctionRef<double(int)> f) { return f(3); }   // compiled once, whatever the callable
///     apply([&](int x) { return x * scale; });
///
/// Why: a function template on its callback (`template <class F> void run(F&& f)`) is compiled again for every
/// lambda passed to it; taking a FunctionRef instead compiles the function once (it can then be instantiated
/// in a library, dyngraph::compiled) and costs one indirect call per call of the callback. Unlike
/// std::function it neither copies nor allocates, so move-only callables work too.
///
/// Lifetime: the reference stores the callable's address only. The callable must outlive every call; a lambda
/// written in the argument list lives until the end of the full expression, so passing one to a function that
/// takes a FunctionRef parameter is safe, but keeping a FunctionRef to a temporary beyond that is not.
/// Calling goes to the referenced object itself (a mutable lambda's state changes; a const callable is called
/// as const). Thread safety: that of the referenced callable.

#include <memory>
#include <type_traits>
#include <utility>

namespace dyngraph {

template <class Signature>
class FunctionRef;

template <class R, class... Args>
class FunctionRef<R(Args...)> {
public:
  /// Refers to `f` (which must outlive the calls; see the file comment).
  template <class F>
    requires(!std::is_same_v<std::remove_cvref_t<F>, FunctionRef> && std::is_object_v<std::remove_reference_t<F>> &&
             std::is_invocable_r_v<R, F&, Args...>)
  FunctionRef(F&& f) noexcept  // NOLINT(google-explicit-constructor): converts from any callable, as std::function
      : object_(const_cast<void*>(static_cast<const void*>(std::addressof(f)))),
        call_([](void* object, Args... args) -> R {
          return (*static_cast<std::add_pointer_t<std::remove_reference_t<F>>>(object))(std::forward<Args>(args)...);
        }) {}

  R operator()(Args... args) const { return call_(object_, std::forward<Args>(args)...); }

private:
  void* object_;
  R (*call_)(void*, Args...);
};

}  // namespace dyngraph
