#pragma once
/// \file
/// `Module`: the common base of the layers. A module registers its parameters in a ParameterStore under a
/// dotted prefix (PyTorch's state_dict names, e.g. `encoder.layers.0.linear1.weight`) and exposes
/// a const `forward(Tape&, ...)`. Modules hold pointers into the store: the store must outlive them. Modules are
/// immutable after construction (randomness such as dropout comes from a generator passed to forward), so one
/// module may run forward on several tapes (threads) at once as long as no thread changes the parameters
/// meanwhile.
/// Also: `Activation`, the activation functions the layers accept.

#include <string>
#include <string_view>
#include <utility>

#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/autodiff/unary.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

using ad::Parameter;
using ad::ParameterStore;
using ad::Tape;
using ad::Var;

/// Base of every layer: knows its store and name prefix, registers parameters.
template <class Scalar>
class Module {
public:
  /// The dotted prefix of this module's parameters ("" for a top-level module).
  const std::string& prefix() const noexcept { return prefix_; }
  /// The full name of a child (parameter or sub-module) of this module.
  std::string child_name(std::string_view child) const { return ad::join_name(prefix_, child); }
  ParameterStore<Scalar>& store() const noexcept { return *store_; }

protected:
  Module(ParameterStore<Scalar>& store, std::string prefix) : store_(&store), prefix_(std::move(prefix)) {}
  /// Registers `prefix.leaf` holding `init`; throws dyngraph::Error if the name is taken or invalid.
  Parameter<Scalar>& add_parameter(std::string_view leaf, RowMatrix<Scalar> init) {
    return store_->add(child_name(leaf), std::move(init));
  }

private:
  ParameterStore<Scalar>* store_;
  std::string prefix_;
};

/// Activation functions a layer can apply. GELU is the exact erf form (torch's default).
enum class Activation { Identity, ReLU, GELU, Tanh, Sigmoid };

/// Applies `a` to x (same shape).
template <class Scalar>
Var<Scalar> activate(Activation a, Var<Scalar> x) {
  switch (a) {
    case Activation::ReLU: return ad::relu(x);
    case Activation::GELU: return ad::gelu(x);
    case Activation::Tanh: return ad::tanh(x);
    case Activation::Sigmoid: return ad::sigmoid(x);
    case Activation::Identity: break;
  }
  return x;
}

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_MODULE(PREFIX, Scalar) \
  PREFIX template class Module<Scalar>; \
  PREFIX template Var<Scalar> activate<Scalar>(Activation, Var<Scalar>);
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_MODULE)

}  // namespace dyngraph::nn
