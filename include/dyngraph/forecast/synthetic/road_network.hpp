#pragma once
/// \file
/// A synthetic map ready for simulation: the LaneMap that is written to disk, plus what the simulator derives
/// from it once: arc-length lane paths, right-of-way ranks, routes (lane sequences from an entry to an exit),
/// conflict zones between lanes (merge, diverge, crossing) and crosswalk zones with the pedestrians' walking
/// lines. Built by `MapBuilder::build()` (map_builder.hpp); immutable afterwards and safe to share between
/// threads. Indices are positions in `map.lanes`, not lane ids.

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/synthetic/geometry.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::synthetic {

/// Manoeuvre of a lane through an intersection; ranks straight before right before left at equal road rank.
enum class Maneuver : int { Left = 0, Right = 1, Straight = 2 };

/// What the simulator needs per lane, aligned with `LaneMap::lanes`.
struct LaneInfo {
  LanePath path;          ///< the centreline, arc-length parametrised
  int road_rank = 1;      ///< right of way of the road: higher goes first (main road, circulating lane)
  Maneuver maneuver = Maneuver::Straight;
  bool dead_end = false;  ///< no successor and no exit: vehicles must leave it by a lane change (on-ramp)
  double speed_limit = 13.9;  ///< m/s

  /// Right-of-way rank at a conflict: road rank first, then the manoeuvre.
  int priority() const { return road_rank * 10 + static_cast<int>(maneuver); }
};

/// Kind of interaction between two lanes whose centrelines come close.
enum class ConflictKind { Merge, Diverge, Cross };

/// A conflict zone on one lane with another. The core [core_from, core_to] is the arc-length interval of this
/// lane whose centreline points lie within kConflictDistance of the other lane's centreline; [from, to] is the
/// core widened by kConflictMargin (clamped to the lane), the stretch where a vehicle's body can reach into
/// the core. `other_*` are the same intervals on the other lane.
struct Conflict {
  Index other = 0;
  ConflictKind kind = ConflictKind::Cross;
  double from = 0, to = 0;
  double other_from = 0, other_to = 0;
  double core_from = 0, core_to = 0;
  double other_core_from = 0, other_core_to = 0;
};

/// A lane sequence from an entry lane (no predecessor) to an exit lane (no successor).
struct Route {
  std::vector<Index> lanes;
  std::vector<double> offsets;  ///< arc length of the start of each lane along the route
  double length = 0;
  bool dead_end = false;  ///< the last lane is a dead end

  /// Position of `lane` in the route at or after `from`, or -1.
  Index find(Index lane, Index from = 0) const {
    for (auto i = static_cast<std::size_t>(from); i < lanes.size(); ++i)
      if (lanes[i] == lane) return static_cast<Index>(i);
    return -1;
  }
};

/// A crosswalk as pedestrians use it: the walking line from one kerb to the other (either direction).
struct WalkLine {
  Index crosswalk = 0;  ///< position in `LaneMap::crosswalks`
  Vec2 a, b;            ///< kerb end points, metres
};

/// Where a lane crosses a crosswalk: arc-length interval on the lane, widened by the clearance.
struct CrosswalkZone {
  Index walk = 0;  ///< position in `RoadNetwork::walks`
  double from = 0, to = 0;
  double walk_at = 0;  ///< where the lane centre crosses the walking line, metres from its end `a`
};

/// Everything the simulator reads about a map.
struct RoadNetwork {
  LaneMap map;
  std::vector<LaneInfo> lanes;                           ///< aligned with map.lanes
  std::vector<std::vector<Conflict>> conflicts;          ///< per lane
  std::vector<std::vector<CrosswalkZone>> crosswalk_zones;  ///< per lane
  std::vector<Route> routes;
  std::vector<Index> sources;                            ///< entry lanes
  std::vector<std::vector<Index>> routes_from;           ///< per entry (aligned with sources): route indices
  std::vector<std::vector<Index>> routes_through;        ///< per lane: routes containing it
  std::vector<WalkLine> walks;
};

namespace detail {

/// Arc-length interval [from, to] of lane `a` whose points lie within `threshold` of lane `b`; false if none.
inline bool close_interval(const LanePath& a, const LanePath& b, double threshold, double step, double& from,
                           double& to) {
  bool found = false;
  const auto n = std::max<Index>(2, static_cast<Index>(std::ceil(a.length() / step)));
  Index hint = 0;
  for (Index i = 0; i <= n; ++i) {
    const double s = a.length() * static_cast<double>(i) / static_cast<double>(n);
    double x, y, h;
    a.pose(s, 0.0, hint, x, y, h);
    if (std::abs(b.project(x, y).d) < threshold) {
      if (!found) from = s;
      to = s;
      found = true;
    }
  }
  return found;
}

inline bool shares(const std::vector<std::int64_t>& u, const std::vector<std::int64_t>& v) {
  for (auto a : u)
    if (std::find(v.begin(), v.end(), a) != v.end()) return true;
  return false;
}

inline bool contains(const std::vector<std::int64_t>& u, std::int64_t x) {
  return std::find(u.begin(), u.end(), x) != u.end();
}

inline bool point_in_quad(const Crosswalk& c, double x, double y) {
  // The quad edge1[0], edge1[last], edge2[last], edge2[0]; convex by construction, either orientation.
  const double px[4] = {c.edge1(0, 0), c.edge1(c.edge1.rows() - 1, 0), c.edge2(c.edge2.rows() - 1, 0), c.edge2(0, 0)};
  const double py[4] = {c.edge1(0, 1), c.edge1(c.edge1.rows() - 1, 1), c.edge2(c.edge2.rows() - 1, 1), c.edge2(0, 1)};
  int sign = 0;
  for (int k = 0; k < 4; ++k) {
    const int l = (k + 1) % 4;
    const double cross = (px[l] - px[k]) * (y - py[k]) - (py[l] - py[k]) * (x - px[k]);
    const int sg = cross > 0 ? 1 : (cross < 0 ? -1 : 0);
    if (sg == 0) continue;
    if (sign == 0) sign = sg;
    else if (sg != sign) return false;
  }
  return true;
}

}  // namespace detail

/// Distance between lane centrelines below which two vehicles on them can touch: two 2.5 m wide trucks
/// collide below (2.5 + 2.5) / sqrt(3.8) = 2.56 m under the INTERACTION circle model.
inline constexpr double kConflictDistance = 2.6;
/// A conflict interval is widened by this much on each side: the half length of the longest vehicle, so a
/// vehicle whose centre is outside the widened zone cannot reach into the core zone.
inline constexpr double kConflictMargin = 6.5;
/// Clearance before and after a crosswalk strip that a stopped vehicle keeps (metres).
inline constexpr double kCrosswalkClearance = 1.5;

/// Derives paths, routes, conflicts and crosswalk zones from `net.map` and the per-lane ranks already in
/// `net.lanes` (paths are rebuilt from the centrelines). Assigns every derived member.
DYNGRAPH_DECL void derive_network(RoadNetwork& net)
#if DYNGRAPH_FUNCTION_BODIES
{
  net.map.validate();
  const auto& L = net.map.lanes;
  const Index n = static_cast<Index>(L.size());
  for (Index i = 0; i < n; ++i) net.lanes[i].path = LanePath(L[i].centerline);

  // Conflicts between every pair of vehicle lanes that are not directly consecutive.
  net.conflicts.assign(static_cast<std::size_t>(n), {});
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) {
      if (i == j || detail::contains(L[i].successors, L[j].id) || detail::contains(L[i].predecessors, L[j].id))
        continue;
      double a0 = 0, a1 = 0, b0 = 0, b1 = 0;
      if (!detail::close_interval(net.lanes[i].path, net.lanes[j].path, kConflictDistance, 0.5, a0, a1)) continue;
      if (!detail::close_interval(net.lanes[j].path, net.lanes[i].path, kConflictDistance, 0.5, b0, b1)) continue;
      Conflict c;
      c.other = j;
      const double la = net.lanes[i].path.length(), lb = net.lanes[j].path.length();
      if (detail::shares(L[i].successors, L[j].successors) && a1 >= la - 0.5 && b1 >= lb - 0.5)
        c.kind = ConflictKind::Merge;
      else if (detail::shares(L[i].predecessors, L[j].predecessors) && a0 <= 0.5 && b0 <= 0.5)
        c.kind = ConflictKind::Diverge;
      else
        c.kind = ConflictKind::Cross;
      c.from = std::max(0.0, a0 - kConflictMargin);
      c.to = std::min(la, a1 + kConflictMargin);
      c.other_from = std::max(0.0, b0 - kConflictMargin);
      c.other_to = std::min(lb, b1 + kConflictMargin);
      c.core_from = a0;
      c.core_to = a1;
      c.other_core_from = b0;
      c.other_core_to = b1;
      net.conflicts[i].push_back(c);
    }

  // Routes: depth-first from every entry, never revisiting a lane (a roundabout is a cycle).
  net.routes.clear();
  net.sources.clear();
  net.routes_from.clear();
  for (Index i = 0; i < n; ++i) {
    if (L[i].type != LaneType::Vehicle || !L[i].predecessors.empty()) continue;
    net.sources.push_back(i);
    net.routes_from.emplace_back();
    std::vector<Index> stack_path{i};
    auto dfs = [&](auto&& self) -> void {
      const Lane& last = L[stack_path.back()];
      if (last.successors.empty()) {
        Route r;
        r.lanes = stack_path;
        for (Index k : r.lanes) {
          r.offsets.push_back(r.length);
          r.length += net.lanes[k].path.length();
        }
        r.dead_end = net.lanes[stack_path.back()].dead_end;
        net.routes_from.back().push_back(static_cast<Index>(net.routes.size()));
        net.routes.push_back(std::move(r));
        return;
      }
      for (auto succ : last.successors) {
        const Index k = *net.map.index_of(succ);
        if (std::find(stack_path.begin(), stack_path.end(), k) != stack_path.end()) continue;
        stack_path.push_back(k);
        self(self);
        stack_path.pop_back();
      }
    };
    dfs(dfs);
  }
  net.routes_through.assign(static_cast<std::size_t>(n), {});
  for (std::size_t r = 0; r < net.routes.size(); ++r)
    for (Index k : net.routes[r].lanes) net.routes_through[k].push_back(static_cast<Index>(r));

  // Crosswalk zones: where each lane's centreline runs inside a crosswalk quad, widened by the clearance.
  net.crosswalk_zones.assign(static_cast<std::size_t>(n), {});
  for (std::size_t w = 0; w < net.walks.size(); ++w) {
    const Crosswalk& cw = net.map.crosswalks[static_cast<std::size_t>(net.walks[w].crosswalk)];
    for (Index i = 0; i < n; ++i) {
      const LanePath& p = net.lanes[i].path;
      bool found = false;
      double from = 0, to = 0;
      Index hint = 0;
      for (double s = 0; s <= p.length(); s += 0.25) {
        double x, y, h;
        p.pose(s, 0.0, hint, x, y, h);
        if (detail::point_in_quad(cw, x, y)) {
          if (!found) from = s;
          to = s;
          found = true;
        }
      }
      if (!found) continue;
      double x, y, h;
      p.pose(0.5 * (from + to), 0.0, hint, x, y, h);
      const WalkLine& wl = net.walks[w];
      const double len = std::hypot(wl.b.x - wl.a.x, wl.b.y - wl.a.y);
      const double walk_at = ((x - wl.a.x) * (wl.b.x - wl.a.x) + (y - wl.a.y) * (wl.b.y - wl.a.y)) / len;
      net.crosswalk_zones[i].push_back({static_cast<Index>(w), std::max(0.0, from - kCrosswalkClearance),
                                        std::min(p.length(), to + kCrosswalkClearance), walk_at});
    }
  }
}
#else
;
#endif

}  // namespace dyngraph::forecast::synthetic
