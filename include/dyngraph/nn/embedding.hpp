#pragma once
/// \file
/// `Embedding` (torch.nn.Embedding): `weight` num x dim, init N(0, 1). forward: indices (n) -> n x dim rows of
/// the table; the gradient scatter-adds into the used rows.

#include <span>
#include <string>

#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"

namespace dyngraph::nn {

template <class Scalar>
class Embedding : public Module<Scalar> {
public:
  Embedding(ParameterStore<Scalar>& store, std::string prefix, Index num_embeddings, Index dim, Rng& rng)
      : Module<Scalar>(store, std::move(prefix)) {
    weight_ = &this->add_parameter("weight", normal_init<Scalar>(num_embeddings, dim, 1.0, rng));
  }
  /// Rows weight[indices[k]]; throws dyngraph::Error on an index outside [0, num_embeddings).
  Var<Scalar> forward(Tape<Scalar>& tape, std::span<const Index> indices) const {
    return ad::gather_rows(tape.param(*weight_), indices);
  }
  Parameter<Scalar>& weight() const noexcept { return *weight_; }

private:
  Parameter<Scalar>* weight_ = nullptr;
};

// The float and double instantiations of this header: extern with DYNGRAPH_COMPILED, defined once in the
// dyngraph::compiled library (see dyngraph/util/explicit_instantiation.hpp).
#define DYNGRAPH_INSTANTIATIONS_NN_EMBEDDING(PREFIX, Scalar) \
  PREFIX template class Embedding<Scalar>;
DYNGRAPH_EXTERN_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_EMBEDDING)

}  // namespace dyngraph::nn
