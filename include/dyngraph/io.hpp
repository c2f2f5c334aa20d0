#pragma once
/// \file
/// Umbrella header of the io module: safetensors files and training checkpoints.
#include "dyngraph/io/safetensors.hpp"
#include "dyngraph/io/checkpoint.hpp"
