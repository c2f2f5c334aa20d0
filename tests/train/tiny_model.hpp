#pragma once
// The tiny model of the training-loop tests (test_fit.cpp, mpi/mpi_fit.cpp): a tanh MLP 3 -> 8 -> 2 with fixed
// initial weights, plus a parameter "rare" that the tests' loss uses for sample 0 only (so between its uses it
// moves by momentum alone, and with several ranks it gets a gradient on one rank only).
#include <cmath>

#include "dyngraph/autodiff/linalg.hpp"
#include "dyngraph/autodiff/parameter.hpp"
#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/autodiff/unary.hpp"

namespace dyngraph::testing {

inline void add_tiny_model(ad::ParameterStore<float>& s) {
  auto fill = [](Index r, Index c, float k) {
    RowMatrix<float> m(r, c);
    for (Index i = 0; i < m.size(); ++i) m.data()[i] = 0.3f * std::sin(k * static_cast<float>(i + 1));
    return m;
  };
  s.add("hidden.weight", fill(8, 3, 0.7f));
  s.add("hidden.bias", fill(1, 8, 1.3f));
  s.add("out.weight", fill(2, 8, 2.1f));
  s.add("out.bias", fill(1, 2, 0.3f));
  s.add("rare", fill(1, 2, 0.9f));
}

/// The MLP's output (1 x 2) for one input row x (1 x 3).
inline ad::Var<float> tiny_model_predict(ad::ParameterStore<float>& s, ad::Tape<float>& tape, const RowMatrix<float>& x) {
  auto h = ad::tanh(ad::linear(tape.constant_ref(x), tape.param(s.at("hidden.weight")), tape.param(s.at("hidden.bias"))));
  return ad::linear(h, tape.param(s.at("out.weight")), tape.param(s.at("out.bias")));
}

}  // namespace dyngraph::testing
