#pragma once
/// \file
/// Stochastic gradient descent with momentum, dampening, Nesterov momentum and L2 weight decay, with the
/// update rule of torch.optim.SGD:
///
///     g = grad + weight_decay * w
///     first step with momentum:  b = g;   later:  b = momentum b + (1 - dampening) g
///     d = nesterov ? g + momentum b : b   (d = g without momentum)
///     w -= lr d
///
/// State buffer (only with momentum != 0): "momentum_buffer", shaped like the parameter.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "dyngraph/optim/optimizer.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::optim {

/// Hyper-parameters of SGD (torch defaults).
struct SGDOptions {
  double lr = 1e-2;
  double momentum = 0.0;
  double dampening = 0.0;
  double weight_decay = 0.0;
  bool nesterov = false;
};

template <class Scalar>
class SGD : public Optimizer<Scalar> {
public:
  explicit SGD(SGDOptions options = {}) : Optimizer<Scalar>(options.lr), o_(options) {
    if (o_.nesterov && (o_.momentum <= 0 || o_.dampening != 0))
      throw Error("SGD: Nesterov momentum needs momentum > 0 and dampening = 0");
  }
  std::string_view kind() const override { return "sgd"; }
  const SGDOptions& options() const noexcept { return o_; }

protected:
  std::vector<std::string> buffer_names() const override {
    if (o_.momentum == 0) return {};
    return {"momentum_buffer"};
  }
  void begin_update(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s) override {
    ++s.step;
    if (o_.momentum != 0) this->buffer(s, "momentum_buffer", p);
  }
  void update_elements(ad::Parameter<Scalar>& p, ParameterState<Scalar>& s, const Scalar* grad, Index begin,
                       Index end) const override {
    const Scalar lr = static_cast<Scalar>(this->learning_rate());
    const Scalar wd = static_cast<Scalar>(o_.weight_decay);
    const Scalar mu = static_cast<Scalar>(o_.momentum);
    const Scalar keep = static_cast<Scalar>(1.0 - o_.dampening);
    const bool first = s.step == 1;  // begin_update has counted this step
    Scalar* w = p.value.data();
    if (o_.momentum == 0) {
      for (Index i = begin; i < end; ++i) w[i] -= lr * (grad[i - begin] + wd * w[i]);
      return;
    }
    Scalar* b = this->buffer_data(s, "momentum_buffer");
    for (Index i = begin; i < end; ++i) {
      const Scalar gi = grad[i - begin] + wd * w[i];
      b[i] = first ? gi : mu * b[i] + keep * gi;
      w[i] -= lr * (o_.nesterov ? gi + mu * b[i] : b[i]);
    }
  }

private:
  SGDOptions o_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_OPTIM_SGD(PREFIX, Scalar) \
  PREFIX template class SGD<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_SGD)

}  // namespace dyngraph::optim
