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

#include <cmath>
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

/// One Adam/AdamW step on elements [begin, end) of p (assigns p.value, updates the buffers "exp_avg" and
/// "exp_avg_sq" of s), s.step being the step t already advanced. `decoupled` selects AdamW's decay.
template <class Scalar>
void adam_update(ad::Parameter<Scalar>& p, Scalar* mm, Scalar* vv, std::int64_t t, const AdamOptions& o, double lr,
                 bool decoupled, Index begin, Index end) {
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
  const Scalar* g = p.grad.data();
  for (Index i = begin; i < end; ++i) {
    Scalar gi = g[i];
    if (decoupled)
      w[i] *= decay;
    else if (wd != Scalar(0))
      gi += wd * w[i];
    mm[i] = mm[i] * b1 + one_minus_b1 * gi;
    vv[i] = vv[i] * b2 + one_minus_b2 * gi * gi;
    w[i] -= step_size * (mm[i] / (std::sqrt(vv[i]) / inv_bias2_sqrt + eps));
  }
}

/// The buffers Adam and AdamW keep per parameter.
inline std::vector<std::string> adam_buffer_names() { return {"exp_avg", "exp_avg_sq"}; }

/// The second moment is a running mean of squares: a negative one would make sqrt(v) NaN.
inline std::optional<std::string> adam_buffer_value_problem(const std::string& name, double value) {
  if (name == "exp_avg_sq" && value < 0) return std::to_string(value) + " is negative (a mean of squares)";
  return std::nullopt;
}

}  // namespace detail

/// Adam with L2 weight decay added to the gradient (torch.optim.Adam).
template <class Scalar>
class Adam : public Optimizer<Scalar> {
public:
  explicit Adam(AdamOptions options = {}) : Optimizer<Scalar>(options.lr), o_(options) {}
  std::string_view kind() const override { return "adam"; }
  const AdamOptions& options() const noexcept { return o_; }

protected:
  std::vector<std::string> buffer_names() const override { return detail::adam_buffer_names(); }
  std::optional<std::string> buffer_value_problem(const std::string& name, Scalar value) const override {
    return detail::adam_buffer_value_problem(name, static_cast<double>(value));
  }
  void begin_update(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s) override {
    ++s.step;
    this->buffer(s, "exp_avg", p);
    this->buffer(s, "exp_avg_sq", p);
  }
  void update_elements(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s, Index begin, Index end) const override {
    detail::adam_update(p, this->buffer_data(s, "exp_avg"), this->buffer_data(s, "exp_avg_sq"), s.step, o_,
                        this->learning_rate(), false, begin, end);
  }

private:
  AdamOptions o_;
};

/// AdamW: Adam with decoupled weight decay (torch.optim.AdamW). Default weight_decay 0.01 as in torch.
template <class Scalar>
class AdamW : public Optimizer<Scalar> {
public:
  static AdamOptions defaults() {
    AdamOptions o;
    o.weight_decay = 0.01;
    return o;
  }
  explicit AdamW(AdamOptions options = defaults()) : Optimizer<Scalar>(options.lr), o_(options) {}
  std::string_view kind() const override { return "adamw"; }
  const AdamOptions& options() const noexcept { return o_; }

protected:
  std::vector<std::string> buffer_names() const override { return detail::adam_buffer_names(); }
  std::optional<std::string> buffer_value_problem(const std::string& name, Scalar value) const override {
    return detail::adam_buffer_value_problem(name, static_cast<double>(value));
  }
  void begin_update(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s) override {
    ++s.step;
    this->buffer(s, "exp_avg", p);
    this->buffer(s, "exp_avg_sq", p);
  }
  void update_elements(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s, Index begin, Index end) const override {
    detail::adam_update(p, this->buffer_data(s, "exp_avg"), this->buffer_data(s, "exp_avg_sq"), s.step, o_,
                        this->learning_rate(), true, begin, end);
  }

private:
  AdamOptions o_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_OPTIM_ADAM(PREFIX, Scalar) \
  PREFIX template class Adam<Scalar>; \
  PREFIX template class AdamW<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_ADAM)

}  // namespace dyngraph::optim
