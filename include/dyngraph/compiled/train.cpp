// dyngraph::compiled: the float and double instantiations of dyngraph/train/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/train/fit.hpp"

namespace dyngraph::train {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_TRAIN_FIT)

}  // namespace dyngraph::train
