#pragma once
/// \file
/// Umbrella header of the mp module (namespace dyngraph::mp): heterogeneous message passing, the graph
/// Transformer layer, fused neighbourhood aggregation, graph pooling, and progressive decoding over snapshots.
#include "dyngraph/mp/aggregation.hpp"
#include "dyngraph/mp/graph_transformer.hpp"
#include "dyngraph/mp/hetero_conv.hpp"
#include "dyngraph/mp/node_features.hpp"
#include "dyngraph/mp/pooling.hpp"
#include "dyngraph/mp/progressive.hpp"
