#pragma once
/// \file
/// Adam (Kingma & Ba, with bias correction) and AdamW (Loshchilov & Hutter, decoupled weight decay), with the
/// update rules of torch.optim.Adam / torch.optim.AdamW (amsgrad=False, maximize=False):
///
///     t += 1;  g = grad (+ weight_decay * w for Adam's L2 form)
///     m = beta1 m + (1 - beta1) g;   v = beta2 v + (1 - beta2) g^2
///     w -= lr / (1 - beta1^t) * m / (sqrt(v) / sqrt(1 - beta2^t) + eps)
///     AdamW first multiplies w by (1 - lr * weight_decay) and does not add weight decay to g.
///
/// t is counted per parameter (a parameter without a gradient in a step keeps its count, as in torch).
/// State buffers: "exp_avg" (m) and "exp_avg_sq" (v), shaped like the parameter.

#include <algorithm>
#include <cmath>
#include <type_traits>
#if defined(__SSE2__)
#include <immintrin.h>
#endif
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/optim/optimizer.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::optim {

/// Hyper-parameters of Adam and AdamW (torch defaults, except that AdamW's weight decay defaults to 0.01).
struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;
};

namespace detail {

/// Elements per block of adam_update (on the stack).
inline constexpr Index sqrt_block = 256;

/// out[i] = sqrt(x[i]) for i in [0, n), the IEEE square root (correctly rounded, NaN for a negative x) as
/// std::sqrt gives it, but with vector instructions: std::sqrt's errno handling (no -fno-math-errno in this
/// project) keeps the compiler from vectorising a loop that calls it, which made it Adam's bottleneck.
template <class Scalar>
void square_roots(const Scalar* x, Scalar* out, Index n) {
  Index i = 0;
#if defined(__AVX512F__)
  if constexpr (std::is_same_v<Scalar, float>)
    for (; i + 16 <= n; i += 16) _mm512_storeu_ps(out + i, _mm512_sqrt_ps(_mm512_loadu_ps(x + i)));
  else if constexpr (std::is_same_v<Scalar, double>)
    for (; i + 8 <= n; i += 8) _mm512_storeu_pd(out + i, _mm512_sqrt_pd(_mm512_loadu_pd(x + i)));
#elif defined(__AVX__)
  if constexpr (std::is_same_v<Scalar, float>)
    for (; i + 8 <= n; i += 8) _mm256_storeu_ps(out + i, _mm256_sqrt_ps(_mm256_loadu_ps(x + i)));
  else if constexpr (std::is_same_v<Scalar, double>)
    for (; i + 4 <= n; i += 4) _mm256_storeu_pd(out + i, _mm256_sqrt_pd(_mm256_loadu_pd(x + i)));
#elif defined(__SSE2__)
  if constexpr (std::is_same_v<Scalar, float>)
    for (; i + 4 <= n; i += 4) _mm_storeu_ps(out + i, _mm_sqrt_ps(_mm_loadu_ps(x + i)));
  else if constexpr (std::is_same_v<Scalar, double>)
    for (; i + 2 <= n; i += 2) _mm_storeu_pd(out + i, _mm_sqrt_pd(_mm_loadu_pd(x + i)));
#endif
  for (; i < n; ++i) out[i] = std::sqrt(x[i]);
}

/// One Adam/AdamW step on elements [begin, end) of p (assigns p.value, updates the buffers "exp_avg" and
/// "exp_avg_sq" of s) from the gradient grad (grad[i - begin] is element i's), s.step being the step t already
/// advanced. `decoupled` selects AdamW's decay.
template <class Scalar>
void adam_update(ad::Parameter<Scalar>& p, Scalar* mm, Scalar* vv, const Scalar* grad, std::int64_t t,
                 const AdamOptions& o, double lr, bool decoupled, Index begin, Index end) {
  // Coefficients are formed in double and rounded once, as torch does with its Python-float arguments.
  const Scalar b1 = static_cast<Scalar>(o.beta1), b2 = static_cast<Scalar>(o.beta2);
  const Scalar one_minus_b1 = static_cast<Scalar>(1.0 - o.beta1);
  const Scalar one_minus_b2 = static_cast<Scalar>(1.0 - o.beta2);
  const Scalar wd = static_cast<Scalar>(o.weight_decay);
  const double bias1 = 1.0 - std::pow(o.beta1, static_cast<double>(t));
  const double bias2_sqrt = std::sqrt(1.0 - std::pow(o.beta2, static_cast<double>(t)));
  const Scalar step_size = static_cast<Scalar>(lr / bias1);
  const Scalar inv_bias2_sqrt = static_cast<Scalar>(bias2_sqrt);
  const Scalar eps = static_cast<Scalar>(o.eps);
  const Scalar decay = static_cast<Scalar>(1.0 - lr * o.weight_decay);
  Scalar* w = p.value.data();
  // In blocks: the moments (a loop the compiler vectorises), their square roots (square_roots), the weights.
  Scalar root[sqrt_block];
  for (Index first = begin; first < end; first += sqrt_block) {
    const Index last = std::min(end, first + sqrt_block);
    for (Index i = first; i < last; ++i) {
      Scalar gi = grad[i - begin];
      if (decoupled)
        w[i] *= decay;
      else if (wd != Scalar(0))
        gi += wd * w[i];
      mm[i] = mm[i] * b1 + one_minus_b1 * gi;
      vv[i] = vv[i] * b2 + one_minus_b2 * gi * gi;
    }
    square_roots(vv + first, root, last - first);
    for (Index i = first; i < last; ++i) w[i] -= step_size * (mm[i] / (root[i - first] / inv_bias2_sqrt + eps));
  }
}

/// The buffers Adam and AdamW keep per parameter.
inline std::vector<std::string> adam_buffer_names() { return {"exp_avg", "exp_avg_sq"}; }

/// The second moment is a running mean of squares: a negative one would make sqrt(v) NaN.
inline std::optional<std::string> adam_buffer_value_problem(const std::string& name, double value) {
  if (name == "exp_avg_sq" && value < 0) return std::to_string(value) + " is negative (a mean of squares)";
  return std::nullopt;
}

/// What Adam and AdamW share: the options, the two buffers and the update. Only `decoupled` (AdamW's weight
/// decay on the weights instead of L2 on the gradient) tells them apart.
template <class Scalar>
class AdamFamily : public Optimizer<Scalar> {
public:
  const AdamOptions& options() const noexcept { return o_; }

protected:
  AdamFamily(AdamOptions options, bool decoupled) : Optimizer<Scalar>(options.lr), o_(options), decoupled_(decoupled) {}

  std::vector<std::string> buffer_names() const override { return adam_buffer_names(); }
  std::optional<std::string> buffer_value_problem(const std::string& name, Scalar value) const override {
    return adam_buffer_value_problem(name, static_cast<double>(value));
  }
  void begin_update(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s) override {
    ++s.step;
    this->buffer(s, "exp_avg", p);
    this->buffer(s, "exp_avg_sq", p);
  }
  void update_elements(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s, const Scalar* grad, Index begin,
                       Index end) const override {
    adam_update(p, this->buffer_data(s, "exp_avg"), this->buffer_data(s, "exp_avg_sq"), grad, s.step, o_,
                this->learning_rate(), decoupled_, begin, end);
  }

private:
  AdamOptions o_;
  bool decoupled_;
};

}  // namespace detail

/// Adam with L2 weight decay added to the gradient (torch.optim.Adam).
template <class Scalar>
class Adam : public detail::AdamFamily<Scalar> {
public:
  explicit Adam(AdamOptions options = {}) : detail::AdamFamily<Scalar>(options, false) {}
  std::string_view kind() const override { return "adam"; }
};

/// AdamW: Adam with decoupled weight decay (torch.optim.AdamW). Default weight_decay 0.01 as in torch.
template <class Scalar>
class AdamW : public detail::AdamFamily<Scalar> {
public:
  static AdamOptions defaults() {
    AdamOptions o;
    o.weight_decay = 0.01;
    return o;
  }
  explicit AdamW(AdamOptions options = defaults()) : detail::AdamFamily<Scalar>(options, true) {}
  std::string_view kind() const override { return "adamw"; }
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_OPTIM_ADAM(PREFIX, Scalar) \
  PREFIX template class detail::AdamFamily<Scalar>; \
  PREFIX template class Adam<Scalar>; \
  PREFIX template class AdamW<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_ADAM)

}  // namespace dyngraph::optim
