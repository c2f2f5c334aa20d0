#pragma once
/// \file
/// Umbrella header of the ProgD reference model (target dyngraph::progd): configuration, scene batches, the
/// encoder and decoder blocks, losses, the model and its forecast::Predictor. See docs/progd.md.

#include "progd/agent_encoder.hpp"
#include "progd/config.hpp"
#include "progd/fusion_gcn.hpp"
#include "progd/heads.hpp"
#include "progd/losses.hpp"
#include "progd/model.hpp"
#include "progd/prediction_bytes.hpp"
#include "progd/predictor.hpp"
#include "progd/progressive_decoder.hpp"
#include "progd/road_gcn.hpp"
#include "progd/run_dir.hpp"
#include "progd/scene_batch.hpp"
#include "progd/scene_cache.hpp"
#include "progd/schema.hpp"
#include "progd/temporal_module.hpp"
#include "progd/training.hpp"
