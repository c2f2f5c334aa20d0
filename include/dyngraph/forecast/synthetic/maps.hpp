#pragma once
/// \file
/// The five procedural map kinds of the synthetic data set, after the scene kinds INTERACTION covers:
/// an unsignalised four-way intersection (main road east-west, minor road north-south, left/straight/right
/// connectors), a single-lane roundabout with four arms, a highway on-ramp with an acceleration lane, a two-lane
/// road with a bend, and a two-way street with two zebra crossings. Right-hand traffic, lanes 3.5 m wide.
/// Each map sits around its own non-zero origin (about 1000 m) in the dataset frame. Pure functions.

#include <array>
#include <numbers>
#include <optional>
#include <string>
#include <string_view>

#include "dyngraph/forecast/synthetic/map_builder.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::synthetic {

enum class MapKind { Intersection, Roundabout, Merge, LaneChange, Crosswalk };

inline constexpr std::array<MapKind, 5> kAllMapKinds = {MapKind::Intersection, MapKind::Roundabout, MapKind::Merge,
                                                         MapKind::LaneChange, MapKind::Crosswalk};

/// The command-line spelling: intersection, roundabout, merge, lanechange, crosswalk.
DYNGRAPH_DECL std::string_view kind_name(MapKind k)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (k) {
    case MapKind::Intersection: return "intersection";
    case MapKind::Roundabout: return "roundabout";
    case MapKind::Merge: return "merge";
    case MapKind::LaneChange: return "lanechange";
    case MapKind::Crosswalk: return "crosswalk";
  }
  return "intersection";
}
#else
;
#endif

/// Parses a command-line spelling; nullopt if unknown.
inline std::optional<MapKind> map_kind_from_name(std::string_view s) {
  for (MapKind k : kAllMapKinds)
    if (kind_name(k) == s) return k;
  return std::nullopt;
}

/// The map (and scenario) name used for files: SYN_Intersection, SYN_Roundabout, SYN_Merging, SYN_LaneChange,
/// SYN_Crosswalk.
DYNGRAPH_DECL std::string map_name(MapKind k)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (k) {
    case MapKind::Intersection: return "SYN_Intersection";
    case MapKind::Roundabout: return "SYN_Roundabout";
    case MapKind::Merge: return "SYN_Merging";
    case MapKind::LaneChange: return "SYN_LaneChange";
    case MapKind::Crosswalk: return "SYN_Crosswalk";
  }
  return "SYN_Intersection";
}
#else
;
#endif

/// Lane width of every synthetic lane, metres.
inline constexpr double kLaneWidth = 3.5;

namespace detail {

inline constexpr double kPi = std::numbers::pi;

/// Intersection: box half size 9.5 m, arms 70 m. Arm k enters heading k * 90 degrees (0 = from the west).
inline RoadNetwork intersection_map() {
  constexpr double W = kLaneWidth, B = 9.5, La = 70.0;
  MapBuilder b(map_name(MapKind::Intersection), {1000.0, 1000.0});
  std::array<Index, 4> in{}, out{};
  for (int k = 0; k < 4; ++k) {
    const double th = k * kPi / 2;
    const bool main = k % 2 == 0;
    const LaneSpec arm{main ? 2 : 1, Maneuver::Straight, false, false, 13.9};
    const Index centre = b.line(rotate_points(line_points({-B - La, 0}, {-B, 0}, 7), th), LaneMark::Solid);
    const Index border_in = b.line(rotate_points(line_points({-B - La, -W}, {-B, -W}, 7), th), LaneMark::RoadBorder);
    const Index border_out = b.line(rotate_points(line_points({-B, W}, {-B - La, W}, 7), th), LaneMark::RoadBorder);
    in[k] = b.lane(centre, border_in, arm);
    out[k] = b.lane(b.reversed_line(centre), border_out, arm);
  }
  for (int k = 0; k < 4; ++k) {
    const double th = k * kPi / 2;
    const int road = k % 2 == 0 ? 2 : 1;
    struct Turn {
      int to;
      Maneuver m;
      Polyline centre;
      double speed;
    };
    const Turn turns[3] = {
        {(k + 2) % 4, Maneuver::Straight, line_points({-B, -W / 2}, {B, -W / 2}, 8), 12.0},
        {(k + 1) % 4, Maneuver::Right, arc_points({-B, -B}, B - W / 2, kPi / 2, 0.0, arc_segments(B, kPi / 2)), 6.0},
        {(k + 3) % 4, Maneuver::Left, arc_points({-B, B}, B + W / 2, -kPi / 2, 0.0, arc_segments(B + W, kPi / 2)), 8.0},
    };
    for (const Turn& t : turns) {
      const Index c = b.lane_from_centre(rotate_points(t.centre, th), W, LaneMark::Virtual, LaneMark::Virtual,
                                         {road, t.m, true, false, t.speed});
      b.connect(in[k], c, Snap::Next);
      b.connect(c, out[t.to], Snap::Previous);
    }
  }
  return b.build();
}

/// Roundabout: circulating lane of centre radius 16 m, counter-clockwise; arms at 0, 90, 180, 270 degrees with
/// 56 m approach lanes; entries join 28 degrees after the arm, exits leave 28 degrees before it.
inline RoadNetwork roundabout_map() {
  constexpr double W = kLaneWidth, Rc = 16.0, Ra = Rc + 14.0, La = 56.0, delta = 28.0 * kPi / 180;
  MapBuilder b(map_name(MapKind::Roundabout), {1050.0, 980.0});
  const LaneSpec circ{2, Maneuver::Straight, true, false, 8.3};
  const LaneSpec arm{1, Maneuver::Straight, false, false, 13.9};
  const LaneSpec link{1, Maneuver::Right, true, false, 8.3};
  std::array<Index, 4> arm_seg{}, main_seg{}, in{}, out{}, entry{}, exit{};
  auto circle_lane = [&](double from, double to, LaneMark outer) {
    const Index n = arc_segments(Rc + W / 2, to - from, 1.5);
    const Index inner = b.line(arc_points({0, 0}, Rc - W / 2, from, to, n), LaneMark::RoadBorder);
    const Index outer_line = b.line(arc_points({0, 0}, Rc + W / 2, from, to, n), outer);
    return b.lane(inner, outer_line, circ);
  };
  for (int k = 0; k < 4; ++k) {
    const double phi = k * kPi / 2;
    arm_seg[k] = circle_lane(phi - delta, phi + delta, LaneMark::Virtual);
    main_seg[k] = circle_lane(phi + delta, phi + kPi / 2 - delta, LaneMark::RoadBorder);
    // Arm road along +x before rotation: the in-lane (heading -x) runs on the +y side.
    const Index centre = b.line(rotate_points(line_points({Ra + La, 0}, {Ra, 0}, 7), phi), LaneMark::Solid);
    const Index border_in = b.line(rotate_points(line_points({Ra + La, W}, {Ra, W}, 7), phi), LaneMark::RoadBorder);
    const Index border_out = b.line(rotate_points(line_points({Ra, -W}, {Ra + La, -W}, 7), phi), LaneMark::RoadBorder);
    in[k] = b.lane(centre, border_in, arm);
    out[k] = b.lane(b.reversed_line(centre), border_out, arm);
    const Vec2 in_end{Ra * std::cos(phi) - W / 2 * std::sin(phi), Ra * std::sin(phi) + W / 2 * std::cos(phi)};
    const Vec2 join{Rc * std::cos(phi + delta), Rc * std::sin(phi + delta)};
    const Vec2 leave{Rc * std::cos(phi - delta), Rc * std::sin(phi - delta)};
    const Vec2 out_start{Ra * std::cos(phi) + W / 2 * std::sin(phi), Ra * std::sin(phi) - W / 2 * std::cos(phi)};
    const double chord_in = std::hypot(join.x - in_end.x, join.y - in_end.y);
    const double chord_out = std::hypot(out_start.x - leave.x, out_start.y - leave.y);
    entry[k] = b.lane_from_centre(hermite_points(in_end, phi + kPi, join, phi + delta + kPi / 2, 0.4 * chord_in),
                                  W, LaneMark::RoadBorder, LaneMark::RoadBorder, link);
    exit[k] = b.lane_from_centre(hermite_points(leave, phi - delta + kPi / 2, out_start, phi, 0.4 * chord_out), W,
                                 LaneMark::RoadBorder, LaneMark::RoadBorder, link);
  }
  for (int k = 0; k < 4; ++k) {
    b.connect(arm_seg[k], main_seg[k], Snap::Next);
    b.connect(main_seg[k], arm_seg[(k + 1) % 4], Snap::Next);
  }
  for (int k = 0; k < 4; ++k) {
    b.connect(main_seg[(k + 3) % 4], exit[k], Snap::Next);
    b.connect(entry[k], main_seg[k], Snap::Previous);
    b.connect(in[k], entry[k], Snap::Next);
    b.connect(exit[k], out[k], Snap::Previous);
  }
  return b.build();
}

/// On-ramp: a two-lane main road (0..320 m) with a 120 m acceleration lane on the right from 120 m; the ramp
/// comes in from the south-west at 12 degrees and bends onto the acceleration lane, which ends (a dead end).
inline RoadNetwork merge_map() {
  constexpr double W = kLaneWidth;
  MapBuilder b(map_name(MapKind::Merge), {900.0, 950.0});
  const double xs[4] = {0.0, 120.0, 240.0, 320.0};
  const LaneSpec main{1, Maneuver::Straight, false, false, 25.0};
  std::array<Index, 3> right{}, left{};
  Index accel_left_line = 0;
  for (int k = 0; k < 3; ++k) {
    const Index n = static_cast<Index>((xs[k + 1] - xs[k]) / 10);
    const Index lb = b.line(line_points({xs[k], W}, {xs[k + 1], W}, n), LaneMark::RoadBorder);
    const Index mid = b.line(line_points({xs[k], 0}, {xs[k + 1], 0}, n), LaneMark::Dashed);
    const Index rb = b.line(line_points({xs[k], -W}, {xs[k + 1], -W}, n), k == 1 ? LaneMark::Dashed : LaneMark::RoadBorder);
    left[k] = b.lane(lb, mid, main);
    right[k] = b.lane(mid, rb, main);
    b.neighbours(left[k], right[k]);
    if (k == 1) accel_left_line = rb;
    if (k > 0) {
      b.connect(left[k - 1], left[k]);
      b.connect(right[k - 1], right[k]);
    }
  }
  const Index accel_border = b.line(line_points({xs[1], -2 * W}, {xs[2], -2 * W}, 12), LaneMark::RoadBorder);
  const Index accel = b.lane(accel_left_line, accel_border, {1, Maneuver::Straight, false, true, 25.0});
  b.neighbours(right[1], accel);
  constexpr double R = 200.0, turn = 12.0 * kPi / 180;
  const Vec2 centre{xs[1], -1.5 * W - R};
  const Polyline bend = arc_points(centre, R, kPi / 2 + turn, kPi / 2, arc_segments(R, turn, 4.0));
  const Vec2 bend_start{bend(0, 0), bend(0, 1)};
  const Vec2 lead_start{bend_start.x - 60 * std::cos(turn), bend_start.y - 60 * std::sin(turn)};
  const Index ramp = b.lane_from_centre(join_points({line_points(lead_start, bend_start, 6), bend}), W,
                                        LaneMark::RoadBorder, LaneMark::RoadBorder, {1, Maneuver::Straight, false, false, 20.0});
  b.connect(ramp, accel, Snap::Previous);
  return b.build();
}

/// Two-lane road (same direction, dashed between the lanes): 120 m straight, a 15 degree left bend of radius
/// 400 m, then 100 m straight.
inline RoadNetwork lane_change_map() {
  constexpr double W = kLaneWidth, R = 400.0, turn = 15.0 * kPi / 180;
  MapBuilder b(map_name(MapKind::LaneChange), {950.0, 1020.0});
  const Vec2 bend_end{120 + R * std::sin(turn), R - R * std::cos(turn)};
  const Polyline pieces[3] = {
      line_points({0, 0}, {120, 0}, 12),
      arc_points({120, R}, R, -kPi / 2, -kPi / 2 + turn, arc_segments(R, turn, 4.0)),
      line_points(bend_end, {bend_end.x + 100 * std::cos(turn), bend_end.y + 100 * std::sin(turn)}, 10),
  };
  const LaneSpec spec{1, Maneuver::Straight, false, false, 22.0};
  Index prev_left = -1, prev_right = -1;
  for (const Polyline& mid_points : pieces) {
    const Index lb = b.line(offset_points(mid_points, W), LaneMark::RoadBorder);
    const Index mid = b.line(mid_points, LaneMark::Dashed);
    const Index rb = b.line(offset_points(mid_points, -W), LaneMark::RoadBorder);
    const Index l = b.lane(lb, mid, spec), r = b.lane(mid, rb, spec);
    b.neighbours(l, r);
    if (prev_left >= 0) {
      b.connect(prev_left, l);
      b.connect(prev_right, r);
    }
    prev_left = l;
    prev_right = r;
  }
  return b.build();
}

/// Two-way street 240 m long (one lane each way, solid centre line) with zebra crossings 4 m wide at 76 m and
/// 166 m; pedestrians and cyclists walk from kerb to kerb (2.5 m beyond the road edge).
inline RoadNetwork crosswalk_map() {
  constexpr double W = kLaneWidth;
  MapBuilder b(map_name(MapKind::Crosswalk), {1020.0, 940.0});
  const LaneSpec spec{1, Maneuver::Straight, false, false, 11.1};
  const double xs[3] = {0.0, 120.0, 240.0};
  std::array<Index, 2> east{}, west{};
  for (int k = 0; k < 2; ++k) {
    const Index centre = b.line(line_points({xs[k], 0}, {xs[k + 1], 0}, 12), LaneMark::Solid);
    const Index south = b.line(line_points({xs[k], -W}, {xs[k + 1], -W}, 12), LaneMark::RoadBorder);
    const Index north = b.line(line_points({xs[k + 1], W}, {xs[k], W}, 12), LaneMark::RoadBorder);
    east[k] = b.lane(centre, south, spec);
    west[k] = b.lane(b.reversed_line(centre), north, spec);
  }
  b.connect(east[0], east[1]);
  b.connect(west[1], west[0]);
  for (double x0 : {76.0, 166.0}) {
    b.crosswalk(line_points({x0, -W}, {x0, W}), line_points({x0 + 4, -W}, {x0 + 4, W}), {x0 + 2, -W - 2.5},
                {x0 + 2, W + 2.5});
  }
  return b.build();
}

}  // namespace detail

/// Builds the map of this kind (deterministic: the same kind always gives the same map).
DYNGRAPH_DECL RoadNetwork make_map(MapKind kind)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (kind) {
    case MapKind::Intersection: return detail::intersection_map();
    case MapKind::Roundabout: return detail::roundabout_map();
    case MapKind::Merge: return detail::merge_map();
    case MapKind::LaneChange: return detail::lane_change_map();
    case MapKind::Crosswalk: return detail::crosswalk_map();
  }
  return detail::intersection_map();
}
#else
;
#endif

}  // namespace dyngraph::forecast::synthetic
