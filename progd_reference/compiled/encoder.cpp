// dyngraph::progd_compiled: the float instantiations of ProgD's encoder (agent Transformer, temporal module,
// road GCN, FusionGCN; see progd/explicit_instantiation.hpp).
#include "progd/agent_encoder.hpp"
#include "progd/fusion_gcn.hpp"
#include "progd/road_gcn.hpp"
#include "progd/temporal_module.hpp"

namespace progd {

PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_AGENT_ENCODER)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_FUSION_GCN)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_ROAD_GCN)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_TEMPORAL_MODULE)

}  // namespace progd
