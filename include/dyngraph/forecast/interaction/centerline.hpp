#pragma once
/// \file
/// Centrelines from two lane bounds, as FJMP and the AV2 API compute them (compute_midpoint_line / interp_arc):
/// both bounds are resampled to n points equally spaced in arc length and averaged, with
/// n = min(max_points, max(M, N)) for bounds of M and N distinct points. Unlike interp_arc, zero-length chords
/// (repeated consecutive points) are removed first, so no division by zero can occur.
/// Polylines are metres, one (x, y) row per vertex. Pure functions; thread-safe.

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// `p` without consecutive repeated points (exact equality). Returns a new polyline.
DYNGRAPH_DECL Polyline remove_zero_length_chords(const Polyline& p)
#if DYNGRAPH_FUNCTION_BODIES
{
  // Coefficient loops rather than Eigen row expressions and conservativeResize: every distinct Eigen expression
  // is a tree of templates that a header-only user's file instantiates (docs/performance.md, "Build cost").
  auto repeated = [&](Index i) { return i > 0 && p(i, 0) == p(i - 1, 0) && p(i, 1) == p(i - 1, 1); };
  Index k = 0;
  for (Index i = 0; i < p.rows(); ++i) k += repeated(i) ? 0 : 1;
  Polyline out(k, 2);
  k = 0;
  for (Index i = 0; i < p.rows(); ++i)
    if (!repeated(i)) {
      out(k, 0) = p(i, 0);
      out(k, 1) = p(i, 1);
      ++k;
    }
  return out;
}
#else
;
#endif

/// `n` >= 2 points equally spaced in arc length along `p` (at least 2 distinct consecutive points, no
/// zero-length chords), first and last point kept exactly. Throws dyngraph::Error if p has fewer than 2 points,
/// a zero-length chord, or n < 2.
DYNGRAPH_DECL Polyline resample_by_arc_length(const Polyline& p, Index n)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (p.rows() < 2 || n < 2) throw Error("resample_by_arc_length: need at least 2 points and n >= 2");
  const Index m = p.rows();
  std::vector<double> cum(static_cast<std::size_t>(m), 0.0);
  for (Index i = 1; i < m; ++i) {
    const double d = std::hypot(p(i, 0) - p(i - 1, 0), p(i, 1) - p(i - 1, 1));
    if (d == 0.0) throw Error("resample_by_arc_length: zero-length chord at point " + std::to_string(i));
    cum[static_cast<std::size_t>(i)] = cum[static_cast<std::size_t>(i - 1)] + d;
  }
  const double total = cum.back();
  Polyline out(n, 2);
  for (Index j = 0; j < 2; ++j) {
    out(0, j) = p(0, j);
    out(n - 1, j) = p(m - 1, j);
  }
  Index seg = 1;
  for (Index k = 1; k < n - 1; ++k) {
    const double s = total * static_cast<double>(k) / static_cast<double>(n - 1);
    while (seg < m - 1 && cum[static_cast<std::size_t>(seg)] < s) ++seg;
    const double a = cum[static_cast<std::size_t>(seg - 1)], b = cum[static_cast<std::size_t>(seg)];
    const double u = (s - a) / (b - a);
    out(k, 0) = p(seg - 1, 0) + u * (p(seg, 0) - p(seg - 1, 0));
    out(k, 1) = p(seg - 1, 1) + u * (p(seg, 1) - p(seg - 1, 1));
  }
  return out;
}
#else
;
#endif

/// Centreline of a lane from its left and right bound (same direction). Repeated points are removed first; if
/// one bound is then a single point, the centre is the midpoint of that point with every point of the other
/// bound. The result has no zero-length chords. Throws dyngraph::Error if both bounds collapse to single points
/// or the result has fewer than 2 distinct points.
DYNGRAPH_DECL Polyline midpoint_centerline(const Polyline& left, const Polyline& right, Index max_points = 10)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Polyline l = remove_zero_length_chords(left), r = remove_zero_length_chords(right);
  if (l.rows() == 0 || r.rows() == 0) throw Error("midpoint_centerline: a bound has no points");
  Polyline c;
  if (l.rows() == 1 || r.rows() == 1) {
    const Polyline& single = l.rows() == 1 ? l : r;
    const Polyline& other = l.rows() == 1 ? r : l;
    c.resize(other.rows(), 2);
    for (Index i = 0; i < other.rows(); ++i)
      for (Index j = 0; j < 2; ++j) c(i, j) = 0.5 * (single(0, j) + other(i, j));
  } else {
    const Index n = std::min(max_points, std::max(l.rows(), r.rows()));
    const Polyline a = resample_by_arc_length(l, n), b = resample_by_arc_length(r, n);
    c.resize(n, 2);
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j < 2; ++j) c(i, j) = 0.5 * (a(i, j) + b(i, j));
  }
  c = remove_zero_length_chords(c);
  if (c.rows() < 2) throw Error("midpoint_centerline: the bounds give fewer than 2 distinct centre points");
  return c;
}
#else
;
#endif

}  // namespace dyngraph::forecast
