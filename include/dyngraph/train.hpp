#pragma once
/// \file
/// Umbrella header of the training loop (namespace dyngraph::train): train::fit, its options, loss callback
/// types, schedule, progress display, JSON-lines log, resume state and the seam for several processes
/// (train::Communicator; its MPI implementation is dyngraph/distributed.hpp). See docs/training.md.
#include "dyngraph/train/communicator.hpp"
#include "dyngraph/train/epoch_order.hpp"
#include "dyngraph/train/fit.hpp"
#include "dyngraph/train/json_lines_log.hpp"
#include "dyngraph/train/loss.hpp"
#include "dyngraph/train/lr_plan.hpp"
#include "dyngraph/train/options.hpp"
#include "dyngraph/train/progress.hpp"
#include "dyngraph/train/trainer_state.hpp"
