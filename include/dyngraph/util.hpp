#pragma once
/// \file
/// Umbrella header of the util module: errors and atomic file output.
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/types.hpp"
