// dyngraph::compiled: the float and double instantiations of dyngraph/autodiff/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/autodiff/attention.hpp"
#include "dyngraph/autodiff/backward_closure.hpp"
#include "dyngraph/autodiff/check_gradients.hpp"
#include "dyngraph/autodiff/column_blocks.hpp"
#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/layer_norm.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/loss.hpp"
#include "dyngraph/autodiff/mask.hpp"
#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/autodiff/reduce.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/autodiff/softmax.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/autodiff/tile.hpp"
#include "dyngraph/autodiff/unary.hpp"

namespace dyngraph::ad {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_ATTENTION)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_COLUMN_BLOCKS)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_BACKWARD_CLOSURE)
DYNGRAPH_INSTANTIATIONS_AD_CHECK_GRADIENTS_DOUBLE()
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_ELEMENTWISE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_LAYER_NORM)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_LINALG)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_LOSS)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_MASK)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_PARAMETER)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_REDUCE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SEGMENT)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SHAPE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_SOFTMAX)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_TAPE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_TILE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_AD_UNARY)

}  // namespace dyngraph::ad
