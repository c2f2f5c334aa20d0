// dyngraph::progd_compiled: the float instantiations of ProgD's progressive decoder, its heads and its
// constant-velocity prior (see progd/explicit_instantiation.hpp).
#include "progd/constant_velocity_prior.hpp"
#include "progd/heads.hpp"
#include "progd/progressive_decoder.hpp"

namespace progd {

PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_CONSTANT_VELOCITY_PRIOR)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_HEADS)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_PROGRESSIVE_DECODER)

}  // namespace progd
