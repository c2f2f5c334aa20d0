#pragma once
/// \file
/// Umbrella header of the parallel module: data-parallel forward/backward over the samples of a batch.
#include "dyngraph/parallel/data_parallel.hpp"
