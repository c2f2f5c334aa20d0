#pragma once
/// \file
/// Umbrella header of the util module: errors and their messages, atomic file output, reading input files and JSON,
/// aliases, angles, XML escaping, non-owning callable references.
#include "dyngraph/util/angle.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/explicit_instantiation.hpp"
#include "dyngraph/util/function_ref.hpp"
#include "dyngraph/util/input_file.hpp"
#include "dyngraph/util/json_input.hpp"
#include "dyngraph/util/types.hpp"
#include "dyngraph/util/xml.hpp"
