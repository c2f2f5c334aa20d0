// dyngraph::compiled: the float and double instantiations of dyngraph/optim/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/optim/adam.hpp"
#include "dyngraph/optim/clip.hpp"
#include "dyngraph/optim/optimizer.hpp"
#include "dyngraph/optim/sgd.hpp"

namespace dyngraph::optim {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_ADAM)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_CLIP)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_OPTIMIZER)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_OPTIM_SGD)

}  // namespace dyngraph::optim
