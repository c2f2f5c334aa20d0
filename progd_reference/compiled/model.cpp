// dyngraph::progd_compiled: the float instantiations of the whole ProgD model, its losses and its batches
// (see progd/explicit_instantiation.hpp).
#include "progd/batch_tensors.hpp"
#include "progd/losses.hpp"
#include "progd/model.hpp"
#include "progd/scene_batch.hpp"

namespace progd {

PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_BATCH_TENSORS)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_LOSSES)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_MODEL)
PROGD_DEFINE_FLOAT(PROGD_INSTANTIATIONS_SCENE_BATCH)

}  // namespace progd
