#pragma once
/// \file
/// Umbrella header of the parallel module: data-parallel forward/backward over the samples of a batch, intra-op
/// threading of one operation, and the allocator setting that lets them scale.
#include "dyngraph/parallel/allocator.hpp"
#include "dyngraph/parallel/data_parallel.hpp"
#include "dyngraph/parallel/intra_op.hpp"
