#pragma once
/// \file
/// Umbrella header of the util module: errors, atomic file output, aliases, angles, XML escaping.
#include "dyngraph/util/angle.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/types.hpp"
#include "dyngraph/util/xml.hpp"
