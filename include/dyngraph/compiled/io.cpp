// dyngraph::compiled: the float and double instantiations of dyngraph/io/ (see
// dyngraph/util/explicit_instantiation.hpp).
#include "dyngraph/io/checkpoint.hpp"

namespace dyngraph::io {

DYNGRAPH_DEFINE_FLOAT_DOUBLE(DYNGRAPH_INSTANTIATIONS_IO_CHECKPOINT)

}  // namespace dyngraph::io
