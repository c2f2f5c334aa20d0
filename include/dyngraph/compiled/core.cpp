// dyngraph::compiled: the float and double instantiations of dyngraph/core/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/core/batch.hpp"
#include "dyngraph/core/node_store.hpp"
#include "dyngraph/core/relation_store.hpp"

namespace dyngraph {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_BATCH)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_NODE_STORE)
DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_CORE_RELATION_STORE)

}  // namespace dyngraph
