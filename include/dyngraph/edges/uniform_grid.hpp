#pragma once
/// \file
/// UniformGrid: 2-D points bucketed into square cells (counting sort, cell-major copies of x and y), for
/// box queries in expected O(points near the box). The spatial index behind radius_edges.

#include <algorithm>
#include <cmath>
#include <vector>

#include "dyngraph/edges/detail/checks.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph {

/// Immutable after construction; const queries are safe from many threads. Holds its own copy of the
/// points (no reference to the input).
class UniformGrid {
public:
  /// An empty grid (every query visits nothing).
  UniformGrid() = default;

  /// Buckets the rows of `points` (N x 2, metres) into cells of side at least `min_cell_size` metres. The side
  /// grows when needed so the grid has at most 6N + 4 cells (a tiny radius over a large map does not
  /// allocate a huge grid). Inside a cell, points keep increasing row order.
  /// Throws InputError on a non-finite coordinate or a negative / non-finite cell size.
  UniformGrid(const Coordinates& points, double min_cell_size);

  /// Number of points.
  Index size() const { return static_cast<Index>(ids_.size()); }
  /// Side of a cell in metres (0 for an empty grid).
  double cell_size() const { return cell_; }
  /// Number of cells along x and y.
  Index cells_x() const { return nx_; }
  Index cells_y() const { return ny_; }

  /// Calls f(row, x, y) for every point in a cell that meets the box [lo_x, hi_x] x [lo_y, hi_y] (metres):
  /// a superset of the points inside the box. Order: cell rows by increasing y, within a row by cell, within a
  /// cell by row index.
  template <class F>
  void for_each_in_box(double lo_x, double lo_y, double hi_x, double hi_y, F&& f) const {
    if (ids_.empty() || hi_x < min_x_ || lo_x > max_x_ || hi_y < min_y_ || lo_y > max_y_) return;
    const Index cx0 = cell_x(lo_x);
    const Index cx1 = cell_x(hi_x);
    const Index cy0 = cell_y(lo_y);
    const Index cy1 = cell_y(hi_y);
    const double* xs = xs_.data();
    const double* ys = ys_.data();
    const Index* ids = ids_.data();
    for (Index cy = cy0; cy <= cy1; ++cy) {
      const Index first = cell_start_[static_cast<std::size_t>(cy * nx_ + cx0)];
      const Index last = cell_start_[static_cast<std::size_t>(cy * nx_ + cx1 + 1)];
      for (Index k = first; k < last; ++k) f(ids[k], xs[k], ys[k]);
    }
  }

private:
  // Monotone in v: a larger coordinate never gets a smaller cell, which makes box queries exact supersets.
  static Index clamp_cell(double t, Index n) {
    if (!(t > 0.0)) return 0;  // also NaN
    if (t >= static_cast<double>(n)) return n - 1;
    return static_cast<Index>(t);
  }
  Index cell_x(double x) const { return clamp_cell(std::floor((x - min_x_) / cell_), nx_); }
  Index cell_y(double y) const { return clamp_cell(std::floor((y - min_y_) / cell_), ny_); }
  Index cells_along(double extent) const {
    const double c = std::floor(extent / cell_);
    return (c >= 0.0 && c < 1e9) ? static_cast<Index>(c) + 1 : 1;
  }

  double min_x_ = 0.0, min_y_ = 0.0, max_x_ = 0.0, max_y_ = 0.0;
  double cell_ = 0.0;
  Index nx_ = 0, ny_ = 0;
  std::vector<Index> cell_start_;  // nx * ny + 1
  std::vector<double> xs_, ys_;    // N, cell-major
  std::vector<Index> ids_;         // N, row index of each cell-major slot
};

// The constructor is the long member: compiled once with dyngraph::compiled (see compiled_functions.hpp).
#if DYNGRAPH_FUNCTION_BODIES
DYNGRAPH_DECL UniformGrid::UniformGrid(const Coordinates& points, double min_cell_size) {
  detail::check_length("UniformGrid", "min_cell_size", min_cell_size);
  detail::check_finite_coordinates("UniformGrid", "points", points);
  const Index n = points.rows();
  if (n == 0) return;
  const double* p = points.data();
  min_x_ = max_x_ = p[0];
  min_y_ = max_y_ = p[1];
  for (Index i = 1; i < n; ++i) {
    min_x_ = std::min(min_x_, p[2 * i]);
    max_x_ = std::max(max_x_, p[2 * i]);
    min_y_ = std::min(min_y_, p[2 * i + 1]);
    max_y_ = std::max(max_y_, p[2 * i + 1]);
  }
  const double w = max_x_ - min_x_;
  const double h = max_y_ - min_y_;
  const double max_cells = 2.0 * static_cast<double>(n) + 1.0;
  cell_ = std::max({min_cell_size, w / max_cells, h / max_cells, std::sqrt(w * h / max_cells)});
  if (!(cell_ > 0.0) || !std::isfinite(cell_)) cell_ = 1.0;
  nx_ = cells_along(w);
  ny_ = cells_along(h);
  if (!std::isfinite(w) || !std::isfinite(h)) nx_ = ny_ = 1;  // extent overflows a double: one cell

  // Counting sort by cell: cell_start_[c] is the first point of cell c, points of a cell in row order.
  std::vector<Index> cell_of(static_cast<std::size_t>(n));
  cell_start_.assign(static_cast<std::size_t>(nx_ * ny_ + 1), 0);
  for (Index i = 0; i < n; ++i) {
    const Index c = cell_y(p[2 * i + 1]) * nx_ + cell_x(p[2 * i]);
    cell_of[static_cast<std::size_t>(i)] = c;
    ++cell_start_[static_cast<std::size_t>(c + 1)];
  }
  for (std::size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  std::vector<Index> fill(cell_start_.begin(), cell_start_.end() - 1);
  xs_.resize(static_cast<std::size_t>(n));
  ys_.resize(static_cast<std::size_t>(n));
  ids_.resize(static_cast<std::size_t>(n));
  for (Index i = 0; i < n; ++i) {
    const auto slot = static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[static_cast<std::size_t>(i)])]++);
    xs_[slot] = p[2 * i];
    ys_[slot] = p[2 * i + 1];
    ids_[slot] = i;
  }
}
#endif

}  // namespace dyngraph
