// dyngraph::compiled: the float and double instantiations of dyngraph/parallel/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/parallel/data_parallel.hpp"

namespace dyngraph::parallel {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_PARALLEL_DATA_PARALLEL)

}  // namespace dyngraph::parallel
