#pragma once
/// \file
/// Umbrella header of the bgl module: Boost.Graph views of heterogeneous graphs (RelationView, FlatView) and
/// the road graph with its budgeted DFS reachability (lane -> agent candidate lists).
#include "dyngraph/bgl/flat_view.hpp"
#include "dyngraph/bgl/relation_view.hpp"
#include "dyngraph/bgl/road_graph.hpp"
#include "dyngraph/bgl/view_base.hpp"
