// dyngraph::compiled: the float and double instantiations of dyngraph/nn/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/nn/dropout.hpp"
#include "dyngraph/nn/embedding.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/layer_norm.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/mlp.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/nn/multi_head_attention.hpp"
#include "dyngraph/nn/positional_encoding.hpp"
#include "dyngraph/nn/transformer_encoder_layer.hpp"

namespace dyngraph::nn {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_DROPOUT)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_EMBEDDING)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_INIT)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_LAYER_NORM)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_LINEAR)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_MLP)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_MODULE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_MULTI_HEAD_ATTENTION)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_POSITIONAL_ENCODING)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_NN_TRANSFORMER_ENCODER_LAYER)

}  // namespace dyngraph::nn
