// dyngraph::compiled: the float and double instantiations of dyngraph/mp/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/mp/aggregation.hpp"
#include "dyngraph/mp/hetero_conv.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/mp/pooling.hpp"

namespace dyngraph::mp {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_AGGREGATION)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_HETERO_CONV)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_NODE_FEATURES)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_MP_POOLING)

}  // namespace dyngraph::mp
