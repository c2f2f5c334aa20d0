#pragma once
/// \file
/// Umbrella header of the nn module (namespace dyngraph::nn): layers with PyTorch's semantics and weight
/// names, built on the autodiff tape.
#include "dyngraph/autodiff.hpp"
#include "dyngraph/nn/dropout.hpp"
#include "dyngraph/nn/embedding.hpp"
#include "dyngraph/nn/init.hpp"
#include "dyngraph/nn/layer_norm.hpp"
#include "dyngraph/nn/linear.hpp"
#include "dyngraph/nn/mlp.hpp"
#include "dyngraph/nn/module.hpp"
#include "dyngraph/nn/multi_head_attention.hpp"
#include "dyngraph/nn/positional_encoding.hpp"
#include "dyngraph/nn/transformer_encoder_layer.hpp"
