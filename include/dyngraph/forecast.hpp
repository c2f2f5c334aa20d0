#pragma once
/// \file
/// Forecasting support: scenarios, dataset formats, lane graphs, synthetic traffic, metrics and plots.
/// Needs the dyngraph::forecast CMake target (pugixml, snappy, zlib, zstd).
#include "dyngraph/dyngraph.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/parquet.hpp"
#include "dyngraph/forecast/av2.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/prediction.hpp"
#include "dyngraph/forecast/metrics.hpp"
#include "dyngraph/forecast/metrics/report.hpp"
#include "dyngraph/forecast/baselines.hpp"
#include "dyngraph/forecast/submission.hpp"
#include "dyngraph/forecast/interaction.hpp"
#include "dyngraph/forecast/scene_frame.hpp"
#include "dyngraph/forecast/plot.hpp"
#include "dyngraph/forecast/lane_graph.hpp"
#include "dyngraph/forecast/scene_inputs.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/synthetic.hpp"
