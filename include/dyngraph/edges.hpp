#pragma once
/// \file
/// Umbrella header of the edges module: deterministic edge builders (fully connected over a subset or inside
/// row blocks, radius brute force and grid-accelerated, candidate-restricted radius, k-nearest) producing
/// EdgeList, distances in metres.
#include "dyngraph/edges/block_fully_connected.hpp"
#include "dyngraph/edges/candidate_lists.hpp"
#include "dyngraph/edges/candidate_radius.hpp"
#include "dyngraph/edges/edge_list.hpp"
#include "dyngraph/edges/fully_connected.hpp"
#include "dyngraph/edges/knn.hpp"
#include "dyngraph/edges/metric.hpp"
#include "dyngraph/edges/radius_brute_force.hpp"
#include "dyngraph/edges/radius_grid.hpp"
#include "dyngraph/edges/radius_options.hpp"
#include "dyngraph/edges/row_blocks.hpp"
#include "dyngraph/edges/to_relation_store.hpp"
#include "dyngraph/edges/uniform_grid.hpp"
