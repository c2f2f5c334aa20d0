#pragma once
/// \file
/// Plot module umbrella: an SVG canvas in metres, scenario figures in the style of the ProgD paper, and
/// dynamic-graph figures (one panel per snapshot).
#include "dyngraph/forecast/plot/dynamic_graph_figure.hpp"
#include "dyngraph/forecast/plot/scenario_figure.hpp"
#include "dyngraph/forecast/plot/svg_canvas.hpp"
