// dyngraph::progd_compiled: the bodies of ProgD's long non-template functions (configuration JSON, predictor,
// training data and loop, scene cache, prediction bytes), compiled once here (see progd/compiled_functions.hpp).
// The only source that defines PROGD_COMPILED_FUNCTION_BODIES.
#define PROGD_COMPILED_FUNCTION_BODIES
#include "progd/config.hpp"
#include "progd/prediction_bytes.hpp"
#include "progd/predictor.hpp"
#include "progd/scene_cache.hpp"
#include "progd/training.hpp"
