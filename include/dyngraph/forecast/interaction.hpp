#pragma once
/// \file
/// INTERACTION dataset formats: raw track files, v1.2 challenge CSVs, lanelet2 .osm maps.
#include "dyngraph/forecast/interaction/centerline.hpp"
#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_line_types.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/interaction/osm_document.hpp"
#include "dyngraph/forecast/interaction/track_columns.hpp"
#include "dyngraph/forecast/interaction/track_file.hpp"
