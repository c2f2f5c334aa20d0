#pragma once
/// \file
/// Plane geometry of the synthetic maps: polyline construction (lines, circular arcs, cubic Hermite curves,
/// offsets) and `LanePath`, an arc-length parametrised centreline that places an agent at (s, d): distance s
/// along the path and lateral offset d (positive to the left), with a heading that varies continuously.
/// Metres and radians. All functions are pure; LanePath is immutable after construction (safe to share).

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/angle.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast::synthetic {

/// A point or direction in the plane, metres.
struct Vec2 {
  double x = 0, y = 0;
};

/// A straight segment from a to b with `segments` + 1 evenly spaced vertices.
DYNGRAPH_DECL Polyline line_points(Vec2 a, Vec2 b, Index segments = 1)
#if DYNGRAPH_FUNCTION_BODIES
{
  Polyline p(segments + 1, 2);
  for (Index i = 0; i < segments; ++i) {
    const double t = static_cast<double>(i) / static_cast<double>(segments);
    p(i, 0) = a.x + t * (b.x - a.x);
    p(i, 1) = a.y + t * (b.y - a.y);
  }
  p.row(segments) << b.x, b.y;  // exact end point
  return p;
}
#else
;
#endif

/// A circular arc around `centre` with this radius from angle `from` to angle `to` (radians; counter-clockwise
/// when to > from, clockwise otherwise) with `segments` + 1 vertices. Concentric arcs with the same angles and
/// segment count have corresponding vertices (lane bounds).
DYNGRAPH_DECL Polyline arc_points(Vec2 centre, double radius, double from, double to, Index segments)
#if DYNGRAPH_FUNCTION_BODIES
{
  Polyline p(segments + 1, 2);
  for (Index i = 0; i <= segments; ++i) {
    const double a = i == segments ? to : from + (to - from) * static_cast<double>(i) / static_cast<double>(segments);
    p(i, 0) = centre.x + radius * std::cos(a);
    p(i, 1) = centre.y + radius * std::sin(a);
  }
  return p;
}
#else
;
#endif

/// Segments for an arc of this radius and sweep with vertices at most `max_step` metres apart (at least 2).
inline Index arc_segments(double radius, double sweep, double max_step = 1.0) {
  return std::max<Index>(2, static_cast<Index>(std::ceil(std::abs(sweep) * radius / max_step)));
}

/// The polyline rotated by `angle` radians about the origin of its frame.
DYNGRAPH_DECL Polyline rotate_points(const Polyline& p, double angle)
#if DYNGRAPH_FUNCTION_BODIES
{
  const double c = std::cos(angle), s = std::sin(angle);
  Polyline out(p.rows(), 2);
  for (Index i = 0; i < p.rows(); ++i) {
    out(i, 0) = c * p(i, 0) - s * p(i, 1);
    out(i, 1) = s * p(i, 0) + c * p(i, 1);
  }
  return out;
}
#else
;
#endif

/// A cubic Hermite curve from `a` leaving with heading `ha` to `b` arriving with heading `hb`; the tangent
/// handles have length `handle` metres. Resampled to vertices about `max_step` metres apart along the curve.
DYNGRAPH_DECL Polyline hermite_points(Vec2 a, double ha, Vec2 b, double hb, double handle, double max_step = 1.0)
#if DYNGRAPH_FUNCTION_BODIES
{
  constexpr Index dense = 200;
  Polyline d(dense + 1, 2);
  const Vec2 p1{a.x + handle * std::cos(ha), a.y + handle * std::sin(ha)};
  const Vec2 p2{b.x - handle * std::cos(hb), b.y - handle * std::sin(hb)};
  for (Index i = 0; i <= dense; ++i) {
    const double t = static_cast<double>(i) / dense, u = 1 - t;
    const double w0 = u * u * u, w1 = 3 * u * u * t, w2 = 3 * u * t * t, w3 = t * t * t;
    d(i, 0) = w0 * a.x + w1 * p1.x + w2 * p2.x + w3 * b.x;
    d(i, 1) = w0 * a.y + w1 * p1.y + w2 * p2.y + w3 * b.y;
  }
  std::vector<double> cum(dense + 1, 0.0);
  for (Index i = 1; i <= dense; ++i) cum[i] = cum[i - 1] + (d.row(i) - d.row(i - 1)).norm();
  const auto n = std::max<Index>(2, static_cast<Index>(std::ceil(cum.back() / max_step)));
  Polyline p(n + 1, 2);
  Index j = 0;
  for (Index i = 0; i <= n; ++i) {
    const double s = cum.back() * static_cast<double>(i) / static_cast<double>(n);
    while (j + 1 < dense && cum[j + 1] < s) ++j;
    const double t = (s - cum[j]) / std::max(cum[j + 1] - cum[j], 1e-12);
    p.row(i) = d.row(j) + std::clamp(t, 0.0, 1.0) * (d.row(j + 1) - d.row(j));
  }
  p.row(0) << a.x, a.y;  // exact end points, so lanes joined here share them bit for bit
  p.row(n) << b.x, b.y;
  return p;
}
#else
;
#endif

/// Concatenates polylines, dropping the first vertex of each piece after the first (pieces must join).
DYNGRAPH_DECL Polyline join_points(const std::vector<Polyline>& pieces)
#if DYNGRAPH_FUNCTION_BODIES
{
  Index rows = 0;
  for (std::size_t i = 0; i < pieces.size(); ++i) rows += pieces[i].rows() - (i ? 1 : 0);
  Polyline out(rows, 2);
  Index r = 0;
  for (std::size_t i = 0; i < pieces.size(); ++i)
    for (Index k = i ? 1 : 0; k < pieces[i].rows(); ++k) out.row(r++) = pieces[i].row(k);
  return out;
}
#else
;
#endif

/// Unit normals (pointing left of the driving direction) at the vertices: the average of the adjacent
/// segment normals. rows x 2.
DYNGRAPH_DECL Polyline vertex_normals(const Polyline& p)
#if DYNGRAPH_FUNCTION_BODIES
{
  const Index n = p.rows();
  Polyline out(n, 2);
  for (Index i = 0; i < n; ++i) {
    const Index a = i == 0 ? 0 : i - 1, b = i == n - 1 ? n - 1 : i + 1;
    const double dx = p(b, 0) - p(a, 0), dy = p(b, 1) - p(a, 1);
    const double len = std::hypot(dx, dy);
    out(i, 0) = -dy / len;
    out(i, 1) = dx / len;
  }
  return out;
}
#else
;
#endif

/// The polyline shifted sideways by `offset` metres (positive to the left) along the vertex normals.
/// On straight pieces and uniformly sampled arcs this is exact (concentric arcs).
inline Polyline offset_points(const Polyline& p, double offset) {
  return p + offset * vertex_normals(p);
}

/// Where a point projects onto a path: arc length s, signed lateral offset d (left positive), distance |d|.
struct PathProjection {
  double s = 0, d = 0;
};

/// A centreline parametrised by arc length. Position at (s, d) is the chord point at s plus d times the
/// interpolated vertex normal; heading is interpolated linearly between vertex headings (continuous in s).
/// Queries take a segment hint (a cached index, updated) so monotone walks cost O(1).
class LanePath {
public:
  LanePath() = default;
  explicit LanePath(Polyline points) : points_(std::move(points)) {
    const Index n = points_.rows();
    if (n < 2) throw GraphError("LanePath: a path needs at least 2 points");
    cum_.assign(static_cast<std::size_t>(n), 0.0);
    heading_.assign(static_cast<std::size_t>(n), 0.0);
    for (Index i = 1; i < n; ++i) {
      cum_[i] = cum_[i - 1] + (points_.row(i) - points_.row(i - 1)).norm();
      if (!(cum_[i] > cum_[i - 1])) throw GraphError("LanePath: consecutive points coincide");
    }
    // Vertex headings: interior vertices bisect their two segments; the end vertices extrapolate the turn of
    // the neighbouring segments (exact on uniformly sampled arcs), so a curve's heading at its first point is
    // its tangent there, not its first chord.
    std::vector<double> seg(static_cast<std::size_t>(n - 1));
    for (Index i = 0; i + 1 < n; ++i)
      seg[i] = std::atan2(points_(i + 1, 1) - points_(i, 1), points_(i + 1, 0) - points_(i, 0));
    for (Index i = 1; i + 1 < n; ++i) heading_[i] = seg[i - 1] + 0.5 * wrap_angle(seg[i] - seg[i - 1]);
    heading_[0] = n > 2 ? seg[0] - 0.5 * wrap_angle(seg[1] - seg[0]) : seg[0];
    heading_[n - 1] = n > 2 ? seg[n - 2] + 0.5 * wrap_angle(seg[n - 2] - seg[n - 3]) : seg[n - 2];
  }

  double length() const { return cum_.back(); }
  const Polyline& points() const { return points_; }

  /// Segment containing arc length s (clamped to the path), starting the search at `hint`.
  Index segment(double s, Index& hint) const {
    const Index last = static_cast<Index>(cum_.size()) - 2;
    Index i = std::clamp<Index>(hint, 0, last);
    while (i < last && cum_[i + 1] <= s) ++i;
    while (i > 0 && cum_[i] > s) --i;
    hint = i;
    return i;
  }

  /// Position and heading at arc length s and lateral offset d. s outside [0, length] extrapolates along the
  /// end tangents.
  void pose(double s, double d, Index& hint, double& x, double& y, double& heading) const {
    const Index i = segment(s, hint);
    const double seg = cum_[i + 1] - cum_[i];
    const double t = (s - cum_[i]) / seg;
    const double tc = std::clamp(t, 0.0, 1.0);
    const double h = heading_[i] + tc * wrap_angle(heading_[i + 1] - heading_[i]);
    x = points_(i, 0) + t * (points_(i + 1, 0) - points_(i, 0)) - d * std::sin(h);
    y = points_(i, 1) + t * (points_(i + 1, 1) - points_(i, 1)) + d * std::cos(h);
    heading = wrap_angle(h);
  }

  /// Nearest point of the path to (x, y) (searching every segment).
  PathProjection project(double x, double y) const {
    PathProjection best;
    double best_squared = std::numeric_limits<double>::infinity();
    for (Index i = 0; i + 1 < points_.rows(); ++i) {
      const double ax = points_(i, 0), ay = points_(i, 1);
      const double ux = points_(i + 1, 0) - ax, uy = points_(i + 1, 1) - ay;
      const double seg_squared = ux * ux + uy * uy;
      const double t = std::clamp(((x - ax) * ux + (y - ay) * uy) / seg_squared, 0.0, 1.0);
      const double px = ax + t * ux - x, py = ay + t * uy - y;
      const double dist_squared = px * px + py * py;
      if (dist_squared < best_squared) {
        best_squared = dist_squared;
        best.s = cum_[i] + t * std::sqrt(seg_squared);
        const double cross = ux * (y - ay) - uy * (x - ax);
        best.d = (cross >= 0 ? 1.0 : -1.0) * std::sqrt(dist_squared);
      }
    }
    return best;
  }

private:
  Polyline points_;
  std::vector<double> cum_;
  std::vector<double> heading_;
};

}  // namespace dyngraph::forecast::synthetic
