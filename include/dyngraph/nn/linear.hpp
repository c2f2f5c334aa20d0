#pragma once
/// \file
/// `Linear` (torch.nn.Linear) and `Conv1d` with kernel size 1 (torch.nn.Conv1d(in, out, 1)).
/// Parameters: `weight` out x in, `bias` 1 x out (optional). Init: U(-1/sqrt(in), 1/sqrt(in)) for both.
/// forward: x (n x in) -> n x out, y = x W^T + b.

#include <string>

#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/unary.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

template <class Scalar>
class Linear : public Module<Scalar> {
public:
  Linear(ParameterStore<Scalar>& store, std::string prefix, Index in_features, Index out_features, Rng& rng,
         bool bias = true)
      : Module<Scalar>(store, std::move(prefix)), in_(in_features), out_(out_features) {
    const double bound = default_uniform_bound(in_features);
    weight_ = &this->add_parameter("weight", uniform_init<Scalar>(out_features, in_features, bound, rng));
    if (bias) bias_ = &this->add_parameter("bias", uniform_init<Scalar>(1, out_features, bound, rng));
  }

  /// x: n x in_features -> n x out_features.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x) const {
    check_input(x);
    if (bias_ == nullptr) return ad::linear(x, tape.param(*weight_));
    return ad::linear(x, tape.param(*weight_), tape.param(*bias_));
  }
  /// relu(forward(tape, x)) as one tape node (ad::linear_relu when the layer has a bias).
  Var<Scalar> forward_relu(Tape<Scalar>& tape, Var<Scalar> x) const {
    if (bias_ == nullptr) return ad::relu(forward(tape, x));
    check_input(x);
    return ad::linear_relu(x, tape.param(*weight_), tape.param(*bias_));
  }

  Index in_features() const noexcept { return in_; }
  Index out_features() const noexcept { return out_; }
  Parameter<Scalar>& weight() const noexcept { return *weight_; }
  /// nullptr without bias.
  Parameter<Scalar>* bias() const noexcept { return bias_; }

private:
  void check_input(Var<Scalar> x) const {
    if (x.cols() != in_)
      dyngraph::detail::throw_message<Error>(
          {"Linear '", this->prefix(), "': input has ", x.cols(), " columns, expected ", in_});
  }

  Index in_, out_;
  Parameter<Scalar>* weight_ = nullptr;
  Parameter<Scalar>* bias_ = nullptr;
};

/// torch.nn.Conv1d(in, out, kernel_size=1) on a sequence stored one position per row: x (length x in) ->
/// length x out. PyTorch's weight is out x in x 1; ours is the same data as out x in. Same init as Linear
/// (fan_in = in * kernel_size = in), so it is a Linear under Conv1d's names.
template <class Scalar>
using Conv1dK1 = Linear<Scalar>;

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_LINEAR(PREFIX, Scalar) \
  PREFIX template class Linear<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_LINEAR)

}  // namespace dyngraph::nn
