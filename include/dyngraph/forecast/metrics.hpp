#pragma once
/// \file
/// Metrics module umbrella: INTERACTION multi-agent and Argoverse 2 multi-world metrics, the miss and
/// collision rules they share and yaw from predicted positions. The JSON/table reports
/// (dyngraph/forecast/metrics/report.hpp) are included by dyngraph/forecast.hpp but not here: they need
/// nlohmann-json, which computing metrics does not.
#include "dyngraph/forecast/metrics/av2_metrics.hpp"
#include "dyngraph/forecast/metrics/collision.hpp"
#include "dyngraph/forecast/metrics/displacement.hpp"
#include "dyngraph/forecast/metrics/interaction_metrics.hpp"
#include "dyngraph/forecast/metrics/miss.hpp"
#include "dyngraph/forecast/metrics/yaw_from_positions.hpp"
