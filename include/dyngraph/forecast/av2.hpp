#pragma once
/// \file
/// Argoverse 2 motion forecasting: scenario parquet files, static map JSON files, scenario directories.
#include "dyngraph/forecast/av2/scenario_directory.hpp"
#include "dyngraph/forecast/av2/scenario_parquet.hpp"
#include "dyngraph/forecast/av2/static_map.hpp"
