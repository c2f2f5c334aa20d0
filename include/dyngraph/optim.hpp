#pragma once
/// \file
/// Umbrella header of the optim module: Adam, AdamW, SGD, gradient clipping and learning-rate schedules.
#include "dyngraph/optim/adam.hpp"
#include "dyngraph/optim/clip.hpp"
#include "dyngraph/optim/optimizer.hpp"
#include "dyngraph/optim/schedule.hpp"
#include "dyngraph/optim/sgd.hpp"
