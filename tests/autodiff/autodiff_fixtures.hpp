#pragma once
// Matrices and the gradient-check function type shared by the autodiff tests.
#include <functional>
#include <initializer_list>
#include <random>
#include <vector>

#include "dyngraph/autodiff/tape.hpp"
#include "dyngraph/util/types.hpp"

namespace autodiff_test {

using dyngraph::Index;
using dyngraph::RowMatrix;

/// An r x c matrix of values drawn uniformly from [lo, hi) by std::mt19937(seed), in storage order.
inline RowMatrix<double> rnd(Index r, Index c, unsigned seed, double lo = -2.0, double hi = 2.0) {
  std::mt19937 g(seed);
  std::uniform_real_distribution<double> u(lo, hi);
  RowMatrix<double> m(r, c);
  for (Index k = 0; k < m.size(); ++k) m.data()[k] = u(g);
  return m;
}

/// An r x c matrix with the values v in row-major order (v holds r * c values).
inline RowMatrix<double> mat(Index r, Index c, std::initializer_list<double> v) {
  RowMatrix<double> m(r, c);
  Index k = 0;
  for (double x : v) m.data()[k++] = x;
  return m;
}

/// A function for `check_gradients`, type-erased: `check_gradients<F>` is a template on the function, so passing
/// every test's lambda as this one type compiles it once per test program instead of once per lambda (it was 40 %
/// of the autodiff tests' object code; docs/performance.md, "Build cost").
using GradFunction = std::function<dyngraph::ad::Var<double>(dyngraph::ad::Tape<double>&,
                                                             const std::vector<dyngraph::ad::Var<double>>&)>;

}  // namespace autodiff_test
