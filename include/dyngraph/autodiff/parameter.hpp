#pragma once
/// \file
/// Named trainable parameters that live outside any tape: `Parameter` (value + gradient) and
/// `ParameterStore` (owning, hierarchical dotted names such as `encoder.layers.0.self_attn.in_proj_weight`,
/// iteration in registration order).
///
/// Lifetimes: a store owns its parameters; a `Parameter&` or `Parameter*` stays valid for the store's lifetime
/// (adding more parameters never moves existing ones). Thread safety: concurrent reads of values are safe;
/// anything that writes (add, zero_grad, optimizer steps, Tape::backward flushing gradients) needs exclusive
/// access. zero_grad and the whole-store passes of optim/ (the gradient norm, clipping, optimizer steps) split
/// themselves over the intra-op threads (parallel/intra_op.hpp) in gradient chunks (for_each_gradient_chunk);
/// the caller still needs exclusive access to the store.

#include <algorithm>
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "dyngraph/parallel/intra_op.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::ad {

/// The elements of every gradient fall into chunks of this many consecutive elements (the last chunk of a
/// parameter may be shorter); whole-store passes split their work at chunk boundaries, which depend on the
/// parameters' shapes only, never on the thread count (see ParameterStore::for_each_gradient_chunk).
inline constexpr Index gradient_chunk = Index(1) << 14;

/// One named matrix of trainable values with its gradient.
/// `grad` is empty (0 x 0) until a backward pass reaches the parameter; it then has the shape of `value`
/// and accumulates (+=) over backward passes until `zero_grad`.
template <class Scalar>
struct Parameter {
  std::string name;         ///< full dotted name, unique within its store
  Index index = 0;          ///< position in the store's registration order (stable key for optimizer state)
  RowMatrix<Scalar> value;  ///< rows x cols, any shape (vectors are 1 x n)
  RowMatrix<Scalar> grad;   ///< empty or same shape as value

  bool has_grad() const noexcept { return grad.size() == value.size() && grad.rows() == value.rows(); }
  /// Adds `g` (same shape as value) into grad, allocating a zero gradient first if needed.
  template <class Derived>
  void accumulate_grad(const Eigen::MatrixBase<Derived>& g) {
    if (!has_grad()) grad.setZero(value.rows(), value.cols());
    grad.noalias() += g;
  }
};

/// Checks a dotted parameter name: non-empty segments of [A-Za-z0-9_] separated by single dots.
/// Throws dyngraph::Error naming the offending name.
inline void validate_parameter_name(std::string_view name) {
  bool segment_empty = true;
  for (char c : name) {
    if (c == '.') {
      if (segment_empty) break;
      segment_empty = true;
      continue;
    }
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
    if (!ok) throw Error("parameter name '" + std::string(name) + "': character '" + std::string(1, c) +
                         "' is not allowed (expected [A-Za-z0-9_] segments separated by '.')");
    segment_empty = false;
  }
  if (segment_empty)
    throw Error("parameter name '" + std::string(name) + "': empty segment (expected a.b.c with non-empty parts)");
}

/// Joins a prefix and a child name with a dot; an empty prefix gives the child unchanged.
inline std::string join_name(std::string_view prefix, std::string_view child) {
  if (prefix.empty()) return std::string(child);
  std::string s(prefix);
  s += '.';
  s += child;
  return s;
}

/// Owns named parameters. Iteration (`begin`/`end`, `operator[]`) is in registration order, which is
/// deterministic for a deterministic model construction.
template <class Scalar>
class ParameterStore {
public:
  using ParameterType = Parameter<Scalar>;

  ParameterStore() = default;
  ParameterStore(const ParameterStore&) = delete;
  ParameterStore& operator=(const ParameterStore&) = delete;
  ParameterStore(ParameterStore&&) noexcept = default;
  ParameterStore& operator=(ParameterStore&&) noexcept = default;

  /// Registers a new parameter holding `init` (moved in). Throws dyngraph::Error on a duplicate or invalid name.
  ParameterType& add(std::string name, RowMatrix<Scalar> init) {
    validate_parameter_name(name);
    if (by_name_.count(name) != 0)
      dyngraph::detail::throw_message<Error>({"parameter '", name, "' is already registered"});
    auto p = std::make_unique<ParameterType>();
    p->name = std::move(name);
    p->index = static_cast<Index>(params_.size());
    p->value = std::move(init);
    by_name_.emplace(p->name, p->index);
    params_.push_back(std::move(p));
    return *params_.back();
  }
  /// Registers a zero-filled rows x cols parameter.
  ParameterType& add(std::string name, Index rows, Index cols) {
    return add(std::move(name), RowMatrix<Scalar>::Zero(rows, cols));
  }

  /// The parameter called `name`, or nullptr.
  ParameterType* find(std::string_view name) noexcept {
    auto it = by_name_.find(std::string(name));
    return it == by_name_.end() ? nullptr : params_[static_cast<std::size_t>(it->second)].get();
  }
  const ParameterType* find(std::string_view name) const noexcept {
    return const_cast<ParameterStore*>(this)->find(name);
  }
  /// The parameter called `name`; throws dyngraph::Error if there is none.
  ParameterType& at(std::string_view name) {
    ParameterType* p = find(name);
    if (p == nullptr) dyngraph::detail::throw_message<Error>({"no parameter named '", name, "'"});
    return *p;
  }
  const ParameterType& at(std::string_view name) const { return const_cast<ParameterStore*>(this)->at(name); }
  bool contains(std::string_view name) const noexcept { return find(name) != nullptr; }

  /// Number of parameters (matrices).
  Index size() const noexcept { return static_cast<Index>(params_.size()); }
  bool empty() const noexcept { return params_.empty(); }
  /// Total number of scalars over all parameters.
  Index scalar_count() const noexcept {
    Index n = 0;
    for (const auto& p : params_) n += p->value.size();
    return n;
  }
  /// Parameter number i in registration order (0 <= i < size(); unchecked).
  ParameterType& operator[](Index i) noexcept { return *params_[static_cast<std::size_t>(i)]; }
  const ParameterType& operator[](Index i) const noexcept { return *params_[static_cast<std::size_t>(i)]; }

  /// Sets every allocated gradient to zero (keeps the memory; unallocated gradients stay empty). Split over the
  /// intra-op threads like for_each_gradient_chunk.
  void zero_grad() noexcept {
    for_each_gradient_chunk([](ParameterType& p, Index, Index begin, Index end) {
      std::fill(p.grad.data() + begin, p.grad.data() + end, Scalar(0));
    });
  }

  /// Calls f(p, chunk, begin, end) once for every gradient chunk: for every parameter p with has_grad(), in
  /// registration order, for the element ranges [begin, end) = [k gradient_chunk, min((k + 1) gradient_chunk,
  /// p.grad.size())) of its row-major storage, k = 0, 1, ...; `chunk` numbers the chunks of the whole store
  /// consecutively from 0 in that order (store.gradient_chunks() of them). Consecutive runs of chunks run
  /// concurrently on the intra-op threads when the gradients hold at least parallel::min_parallel_elements
  /// scalars, on the calling thread otherwise (and inside a parallel::SingleThreadedScope): f must touch only
  /// elements [begin, end) of p's arrays (or its own slot `chunk` of an output); an exception thrown by f is
  /// rethrown here after every range of chunks has finished. Since the chunks do not depend on the thread count, a pass whose
  /// per-chunk result is fixed gives the same result bit for bit at any thread count.
  template <class F>
  void for_each_gradient_chunk(const F& f) {
    chunks_of(*this, f);
  }
  template <class F>
  void for_each_gradient_chunk(const F& f) const {
    chunks_of(*this, f);
  }
  /// Number of chunks for_each_gradient_chunk visits.
  Index gradient_chunks() const noexcept {
    Index chunks = 0;
    for (const auto& p : params_)
      if (p->has_grad()) chunks += (p->grad.size() + gradient_chunk - 1) / gradient_chunk;
    return chunks;
  }

  /// Iterates over Parameter& in registration order.
  template <class It, class Ref>
  class Iterator {
  public:
    using difference_type = std::ptrdiff_t;
    using value_type = ParameterType;
    Iterator() = default;
    explicit Iterator(It it) : it_(it) {}
    Ref operator*() const { return **it_; }
    auto* operator->() const { return it_->get(); }
    Iterator& operator++() {
      ++it_;
      return *this;
    }
    Iterator operator++(int) {
      Iterator tmp = *this;
      ++it_;
      return tmp;
    }
    bool operator==(const Iterator& o) const { return it_ == o.it_; }

  private:
    It it_{};
  };
  using iterator = Iterator<typename std::vector<std::unique_ptr<ParameterType>>::iterator, ParameterType&>;
  using const_iterator =
      Iterator<typename std::vector<std::unique_ptr<ParameterType>>::const_iterator, const ParameterType&>;
  iterator begin() noexcept { return iterator(params_.begin()); }
  iterator end() noexcept { return iterator(params_.end()); }
  const_iterator begin() const noexcept { return const_iterator(params_.begin()); }
  const_iterator end() const noexcept { return const_iterator(params_.end()); }

private:
  // for_each_gradient_chunk for a const or a mutable store. Each range of chunks finds its first parameter by
  // walking the store (a few hundred parameters): no allocation, so zero_grad stays noexcept.
  template <class Self, class F>
  static void chunks_of(Self& self, const F& f) {
    Index scalars = 0;
    for (const auto& p : self.params_)
      if (p->has_grad()) scalars += p->grad.size();
    const bool worthwhile = scalars >= parallel::min_parallel_elements;
    parallel::parallel_ranges(self.gradient_chunks(), 1, worthwhile, [&](Index first, Index last) {
      Index chunk = 0;  // number of the first chunk of the parameter at hand
      for (const auto& owned : self.params_) {
        if (chunk >= last) return;
        std::conditional_t<std::is_const_v<Self>, const ParameterType&, ParameterType&> p = *owned;
        if (!p.has_grad()) continue;
        const Index n = p.grad.size();
        const Index chunks = (n + gradient_chunk - 1) / gradient_chunk;
        for (Index k = std::max<Index>(first - chunk, 0); k < chunks && chunk + k < last; ++k)
          f(p, chunk + k, k * gradient_chunk, std::min(n, (k + 1) * gradient_chunk));
        chunk += chunks;
      }
    });
  }

  std::vector<std::unique_ptr<ParameterType>> params_;
  std::unordered_map<std::string, Index> by_name_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_AD_PARAMETER(PREFIX, Scalar) \
  PREFIX template struct Parameter<Scalar>; \
  PREFIX template class ParameterStore<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_PARAMETER)

}  // namespace dyngraph::ad
