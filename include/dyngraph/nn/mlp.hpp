#pragma once
/// \file
/// `MLP`: `depth` Linear layers; every layer but the last is followed by an optional LayerNorm and the
/// activation. Names: `layers.0`, `layers.1`, ... and `norms.0`, ... (hidden layers only).

#include <string>
#include <vector>

#include "dyngraph/nn/layer_norm.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

struct MLPOptions {
  Index in = 0;                               ///< input features
  Index hidden = 0;                           ///< width of the hidden layers
  Index out = 0;                              ///< output features
  Index depth = 2;                            ///< number of Linear layers (>= 1)
  Activation activation = Activation::ReLU;   ///< after each hidden layer
  bool layer_norm = false;                    ///< LayerNorm after each hidden Linear, before the activation
};

template <class Scalar>
class MLP : public Module<Scalar> {
public:
  MLP(ParameterStore<Scalar>& store, std::string prefix, const MLPOptions& opt, Rng& rng)
      : Module<Scalar>(store, std::move(prefix)), opt_(opt) {
    if (opt.depth < 1) dyngraph::detail::throw_message<Error>({"MLP '", this->prefix(), "': depth must be >= 1"});
    for (Index i = 0; i < opt.depth; ++i) {
      const Index in = i == 0 ? opt.in : opt.hidden;
      const Index out = i + 1 == opt.depth ? opt.out : opt.hidden;
      layers_.emplace_back(store, this->child_name("layers." + std::to_string(i)), in, out, rng);
      if (opt.layer_norm && i + 1 < opt.depth)
        norms_.emplace_back(store, this->child_name("norms." + std::to_string(i)), out);
    }
  }

  /// x: n x in -> n x out.
  Var<Scalar> forward(Tape<Scalar>& tape, Var<Scalar> x) const {
    for (std::size_t i = 0; i < layers_.size(); ++i) {
      const bool hidden = i + 1 < layers_.size();
      if (hidden && !opt_.layer_norm && opt_.activation == Activation::ReLU) {  // one node for Linear + ReLU
        x = layers_[i].forward_relu(tape, x);
        continue;
      }
      x = layers_[i].forward(tape, x);
      if (!hidden) break;
      if (opt_.layer_norm) x = norms_[i].forward(tape, x);
      x = activate(opt_.activation, x);
    }
    return x;
  }

  const MLPOptions& options() const noexcept { return opt_; }
  /// Linear layer i (0 <= i < depth), e.g. to run the first layer as a block of a larger product.
  const Linear<Scalar>& layer(std::size_t i) const { return layers_.at(i); }

private:
  MLPOptions opt_;
  std::vector<Linear<Scalar>> layers_;
  std::vector<LayerNorm<Scalar>> norms_;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_MLP(PREFIX, Scalar) \
  PREFIX template class MLP<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_MLP)

}  // namespace dyngraph::nn
