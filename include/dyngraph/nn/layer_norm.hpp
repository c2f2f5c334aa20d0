#pragma once
/// \file
/// `LayerNorm` (torch.nn.LayerNorm(dim, eps) with elementwise affine): `weight` 1 x dim (ones), `bias`
/// 1 x dim (zeros). forward: x (n x dim) -> n x dim, normalised over each row.

#include <string>

#include "dyngraph/autodiff/layer_norm.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

template <class Scalar>
class LayerNorm : public Module<Scalar> {
public:
  LayerNorm(ParameterStore<Scalar>& store, std::string prefix, Index dim, double eps = 1e-5)
      : Module<Scalar>(store, std::move(prefix)), dim_(dim), eps_(eps) {
    if (dim < 1) dyngraph::detail::throw_message<Error>({"LayerNorm '", this->prefix(), "': dim must be >= 1"});
    weight_ = &this->add_parameter("weight", RowMatrix<Scalar>::Ones(1, dim));
    bias_ = &this->add_parameter("bias", RowMatrix<Scalar>::Zero(1, dim));
  }

  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x) const {
    if (x.cols() != dim_)
      dyngraph::detail::throw_message<Error>(
          {"LayerNorm '", this->prefix(), "': input has ", x.cols(), " columns, expected ", dim_});
    return ad::layer_norm(x, tape.param(*weight_), tape.param(*bias_), static_cast<Scalar>(eps_));
  }

  Index dim() const noexcept { return dim_; }

private:
  Index dim_;
  double eps_;
  Parameter<Scalar>* weight_ = nullptr;
  Parameter<Scalar>* bias_ = nullptr;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_LAYER_NORM(PREFIX, Scalar) \
  PREFIX template class LayerNorm<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_LAYER_NORM)

}  // namespace dyngraph::nn
