// dyngraph::compiled: the float and double instantiations of dyngraph/core/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/core/batch.hpp"

namespace dyngraph {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_BATCH)

}  // namespace dyngraph
