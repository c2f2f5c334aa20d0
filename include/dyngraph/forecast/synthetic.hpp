#pragma once
/// \file
/// Synthetic traffic: procedural maps of five INTERACTION-like kinds, a seeded microscopic simulation (IDM car
/// following, gap acceptance, lane changes, pedestrians on zebra crossings) and INTERACTION-style cases cut from
/// it, written through the INTERACTION challenge CSV and lanelet2 writers.
#include "dyngraph/forecast/synthetic/cases.hpp"
#include "dyngraph/forecast/synthetic/dataset.hpp"
#include "dyngraph/forecast/synthetic/driver.hpp"
#include "dyngraph/forecast/synthetic/geometry.hpp"
#include "dyngraph/forecast/synthetic/map_builder.hpp"
#include "dyngraph/forecast/synthetic/maps.hpp"
#include "dyngraph/forecast/synthetic/random.hpp"
#include "dyngraph/forecast/synthetic/road_network.hpp"
#include "dyngraph/forecast/synthetic/safety.hpp"
#include "dyngraph/forecast/synthetic/simulation.hpp"
