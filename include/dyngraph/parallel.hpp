#pragma once
/// \file
/// Umbrella header of the parallel module: data-parallel forward/backward over the samples of a batch, and the
/// allocator setting that lets it scale.
#include "dyngraph/parallel/allocator.hpp"
#include "dyngraph/parallel/data_parallel.hpp"
