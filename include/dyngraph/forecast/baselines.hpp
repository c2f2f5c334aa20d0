#pragma once
/// \file
/// Baselines module umbrella: the Predictor interface, constant velocity and the multimodal kinematic baseline.
#include "dyngraph/forecast/baselines/constant_velocity.hpp"
#include "dyngraph/forecast/baselines/kinematic.hpp"
#include "dyngraph/forecast/baselines/predict_all.hpp"
#include "dyngraph/forecast/baselines/predictor.hpp"
