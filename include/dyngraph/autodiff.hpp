#pragma once
/// \file
/// Umbrella header of the autodiff module (namespace dyngraph::ad): the matrix tape, parameters,
/// differentiable operations and check_gradients.
#include "dyngraph/autodiff/attention.hpp"
#include "dyngraph/autodiff/backward_closure.hpp"
#include "dyngraph/autodiff/check_gradients.hpp"
#include "dyngraph/autodiff/column_blocks.hpp"
#include "dyngraph/autodiff/elementwise.hpp"
#include "dyngraph/autodiff/layer_norm.hpp"
#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/loss.hpp"
#include "dyngraph/autodiff/mask.hpp"
#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/autodiff/reduce.hpp"
#include "dyngraph/autodiff/segment.hpp"
#include "dyngraph/autodiff/shape.hpp"
#include "dyngraph/autodiff/softmax.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/autodiff/tile.hpp"
#include "dyngraph/autodiff/unary.hpp"
