#pragma once
/// \file
/// Metrics module umbrella: INTERACTION multi-agent and Argoverse 2 multi-world metrics, the miss and
/// collision rules they share, yaw from predicted positions, and JSON/table reports.
#include "dyngraph/forecast/metrics/av2_metrics.hpp"
#include "dyngraph/forecast/metrics/collision.hpp"
#include "dyngraph/forecast/metrics/displacement.hpp"
#include "dyngraph/forecast/metrics/interaction_metrics.hpp"
#include "dyngraph/forecast/metrics/miss.hpp"
#include "dyngraph/forecast/metrics/report.hpp"
#include "dyngraph/forecast/metrics/yaw_from_positions.hpp"
