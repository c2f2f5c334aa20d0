#pragma once
/// \file
/// Builds a synthetic map from shared boundary lines, the way lanelet2 maps are made: a lane is a pair of lines
/// (left, right, both in the driving direction), its centreline is the midpoint of its bounds, same-direction
/// neighbours share the line between them, and lanes joined end to start share their end points bit for bit
/// (`connect` snaps them). The two directions of a two-way road each have their own centre line over the same
/// points (`reversed_line`): lanelet2 takes a lane's direction from its left bound, so one way cannot be the
/// left bound of both. Coordinates are given in a local frame and shifted by `origin`
/// when the map is built, so maps sit around INTERACTION-like offsets (about 1000 m) in the dataset frame.
/// Not thread-safe while building; `build()` returns an independent RoadNetwork.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "dyngraph/forecast/synthetic/road_network.hpp"

namespace dyngraph::forecast::synthetic {

/// Properties of a lane given when it is added.
struct LaneSpec {
  int road_rank = 1;
  Maneuver maneuver = Maneuver::Straight;
  bool is_intersection = false;
  bool dead_end = false;
  double speed_limit = 13.9;  ///< m/s
};

/// Which lane moves its end points when two lanes are connected.
enum class Snap { Next, Previous };

class MapBuilder {
public:
  MapBuilder(std::string name, Vec2 origin) : name_(std::move(name)), origin_(origin) {}

  /// Adds a boundary line (local frame) with its mark; returns its index.
  Index line(Polyline points, LaneMark mark) {
    lines_.push_back({std::move(points), mark});
    return static_cast<Index>(lines_.size()) - 1;
  }

  /// A new line over the points of `line` in reverse order, with the same mark (the other direction's bound).
  Index reversed_line(Index line_index) {
    return line(lines_[line_index].points.colwise().reverse().eval(), lines_[line_index].mark);
  }

  /// Adds a lane bounded by two lines in its driving direction with the same number of vertices. Returns the
  /// lane index.
  Index lane(Index left, Index right, LaneSpec spec) {
    if (lines_[left].points.rows() != lines_[right].points.rows())
      throw GraphError("MapBuilder '" + name_ + "': lane bounds with different vertex counts");
    lanes_.push_back({left, right, spec, {}, {}, {}, {}});
    return static_cast<Index>(lanes_.size()) - 1;
  }

  /// A lane between two new lines offset +-width/2 from `centre`, with the given marks.
  Index lane_from_centre(const Polyline& centre, double width, LaneMark left_mark, LaneMark right_mark,
                         LaneSpec spec) {
    const Index l = line(offset_points(centre, width / 2), left_mark);
    const Index r = line(offset_points(centre, -width / 2), right_mark);
    return lane(l, r, spec);
  }

  /// Makes `next` a successor of `prev`, and moves the end points of one of them onto the other's.
  void connect(Index prev, Index next, Snap snap = Snap::Next) {
    lanes_[prev].successors.push_back(next);
    lanes_[next].predecessors.push_back(prev);
    for (int side = 0; side < 2; ++side) {
      auto& pa = lines_[side ? lanes_[prev].right : lanes_[prev].left].points;
      auto& pb = lines_[side ? lanes_[next].right : lanes_[next].left].points;
      if (snap == Snap::Next) pb.row(0) = pa.row(pa.rows() - 1);
      else pa.row(pa.rows() - 1) = pb.row(0);
    }
  }

  /// Declares `left` and `right` side by side in the same direction; they must share the line between them.
  /// Lane changes across it are allowed when its mark is dashed.
  void neighbours(Index left, Index right) {
    if (lanes_[left].right != lanes_[right].left)
      throw GraphError("MapBuilder '" + name_ + "': neighbour lanes do not share their boundary line");
    lanes_[left].right_neighbor = right;
    lanes_[right].left_neighbor = left;
  }

  /// Adds a crosswalk between two edge lines and a walking line across it (local frame).
  void crosswalk(Polyline edge1, Polyline edge2, Vec2 kerb_a, Vec2 kerb_b) {
    crosswalks_.push_back({std::move(edge1), std::move(edge2), kerb_a, kerb_b});
  }

  /// The map with ids (lanes 1000 + i, lines 5000 + i, crosswalks 9000 + i) and derived simulation data.
  RoadNetwork build() const {
    RoadNetwork net;
    net.map.name = name_;
    const Eigen::RowVector2d shift(origin_.x, origin_.y);
    auto placed = [&](Index line_index) {
      Polyline p = lines_[line_index].points;
      p.rowwise() += shift;
      return p;
    };
    for (std::size_t i = 0; i < lanes_.size(); ++i) {
      const LaneDraft& d = lanes_[i];
      Lane lane;
      lane.id = lane_id(static_cast<Index>(i));
      lane.type = LaneType::Vehicle;
      lane.left = {placed(d.left), lines_[d.left].mark, MarkColor::White, line_id(d.left)};
      lane.right = {placed(d.right), lines_[d.right].mark, MarkColor::White, line_id(d.right)};
      lane.centerline = 0.5 * (lane.left.points + lane.right.points);
      for (Index p : d.predecessors) lane.predecessors.push_back(lane_id(p));
      for (Index s : d.successors) lane.successors.push_back(lane_id(s));
      if (d.left_neighbor) {
        lane.left_neighbor = lane_id(*d.left_neighbor);
        lane.can_change_left = lines_[d.left].mark == LaneMark::Dashed;
      }
      if (d.right_neighbor) {
        lane.right_neighbor = lane_id(*d.right_neighbor);
        lane.can_change_right = lines_[d.right].mark == LaneMark::Dashed;
      }
      lane.is_intersection = d.spec.is_intersection;
      lane.speed_limit = d.spec.speed_limit;
      net.map.lanes.push_back(std::move(lane));
      LaneInfo info;
      info.road_rank = d.spec.road_rank;
      info.maneuver = d.spec.maneuver;
      info.dead_end = d.spec.dead_end;
      info.speed_limit = d.spec.speed_limit;
      net.lanes.push_back(std::move(info));
    }
    for (std::size_t c = 0; c < crosswalks_.size(); ++c) {
      Crosswalk cw;
      cw.id = 9000 + static_cast<std::int64_t>(c);
      cw.edge1 = crosswalks_[c].edge1;
      cw.edge1.rowwise() += shift;
      cw.edge2 = crosswalks_[c].edge2;
      cw.edge2.rowwise() += shift;
      net.map.crosswalks.push_back(std::move(cw));
      const Vec2 a{crosswalks_[c].a.x + origin_.x, crosswalks_[c].a.y + origin_.y};
      const Vec2 b{crosswalks_[c].b.x + origin_.x, crosswalks_[c].b.y + origin_.y};
      net.walks.push_back({static_cast<Index>(c), a, b});
    }
    derive_network(net);
    return net;
  }

  static std::int64_t lane_id(Index i) { return 1000 + i; }
  static std::int64_t line_id(Index i) { return 5000 + i; }

private:
  struct LineDraft {
    Polyline points;
    LaneMark mark;
  };
  struct LaneDraft {
    Index left, right;
    LaneSpec spec;
    std::vector<Index> predecessors, successors;
    std::optional<Index> left_neighbor, right_neighbor;
  };
  struct CrosswalkDraft {
    Polyline edge1, edge2;
    Vec2 a, b;
  };

  std::string name_;
  Vec2 origin_;
  std::vector<LineDraft> lines_;
  std::vector<LaneDraft> lanes_;
  std::vector<CrosswalkDraft> crosswalks_;
};

}  // namespace dyngraph::forecast::synthetic
