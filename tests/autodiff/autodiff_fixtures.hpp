#pragma once
// Matrices shared by the autodiff tests.
#include <initializer_list>
#include <random>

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

}  // namespace autodiff_test
