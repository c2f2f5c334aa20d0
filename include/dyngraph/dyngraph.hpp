#pragma once
/// \file
/// Everything in dyngraph's core target. Forecasting support (formats, metrics, plots) is in
/// dyngraph/forecast.hpp and needs the dyngraph::forecast target.
#include "dyngraph/autodiff.hpp"
#include "dyngraph/bgl.hpp"
#include "dyngraph/nn.hpp"
#include "dyngraph/core.hpp"
#include "dyngraph/edges.hpp"
#include "dyngraph/util.hpp"
#include "dyngraph/io.hpp"
#include "dyngraph/mp.hpp"
#include "dyngraph/optim.hpp"
#include "dyngraph/parallel.hpp"
#include "dyngraph/train.hpp"
