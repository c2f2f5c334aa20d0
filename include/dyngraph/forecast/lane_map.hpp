#pragma once
/// \file
/// The lane map of a scenario: lanes with centrelines, left/right bounds and typed topology, plus crosswalks
/// and drivable areas. One representation for lanelet2 maps (INTERACTION), AV2 static maps and synthetic maps.
/// Coordinates are metres in the dataset's own frame (the frame of the tracks).

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/types.hpp"

namespace dyngraph::forecast {

/// A polyline in metres, one (x, y) row per vertex.
using Polyline = Coordinates;

/// Painted or physical type of a lane bound. Covers lanelet2 line types and AV2 lane mark types.
enum class LaneMark {
  Unknown,
  None,          ///< no marking (AV2 NONE)
  Virtual,       ///< lanelet2 `virtual`: an invisible bound, crossable
  Dashed,        ///< single dashed line: crossable
  Solid,         ///< single solid line: not crossable
  DoubleDashed,  ///< crossable from both sides
  DoubleSolid,   ///< not crossable
  DashedSolid,   ///< dashed on the left side of the line, solid on the right (AV2 DASH_SOLID)
  SolidDashed,   ///< solid on the left side, dashed on the right (AV2 SOLID_DASH)
  RoadBorder,    ///< kerb, road border, guard rail, wall: the end of the drivable surface
  StopLine,
};

/// Colour of a painted mark, where the source says (AV2); Unknown otherwise.
enum class MarkColor { Unknown, White, Yellow, Blue };

/// Kind of a lane.
enum class LaneType { Vehicle, Bike, Bus, Crosswalk, Unknown };

/// One bound of a lane: its polyline, its mark, and the id of the source line (lanelet2 way id; -1 if none),
/// so writers can keep a line shared by two lanelets as one way.
struct LaneBoundary {
  Polyline points;
  LaneMark mark = LaneMark::Unknown;
  MarkColor color = MarkColor::Unknown;
  std::int64_t source_id = -1;
};

/// A lane (lanelet2 lanelet, AV2 lane segment). Topology refers to other lanes by id.
struct Lane {
  std::int64_t id = 0;
  LaneType type = LaneType::Vehicle;
  Polyline centerline;  ///< in driving direction, consecutive points distinct
  LaneBoundary left, right;
  std::vector<std::int64_t> predecessors, successors;
  std::optional<std::int64_t> left_neighbor, right_neighbor;
  bool is_intersection = false;
  bool can_change_left = false;   ///< a lane change to left_neighbor is allowed (from the left bound's mark)
  bool can_change_right = false;  ///< a lane change to right_neighbor is allowed
  std::optional<double> speed_limit;  ///< m/s, where the map says
};

/// A pedestrian crossing as two edges (AV2 form; lanelet2 crosswalk lanelets give their two bounds).
struct Crosswalk {
  std::int64_t id = 0;
  Polyline edge1, edge2;
};

/// A drivable-area polygon (closed implicitly: the last vertex connects to the first).
struct DrivableArea {
  std::int64_t id = 0;
  Polyline boundary;
};

/// Lanes, crosswalks and drivable areas of one map, with lookup by lane id.
/// Value type; the lookup index is rebuilt by `reindex()` (called by `validate()`), so mutate `lanes` freely and
/// call `validate()` before use.
class LaneMap {
public:
  std::string name;  ///< map or location name (INTERACTION scenario name, AV2 city or log id)
  std::vector<Lane> lanes;
  std::vector<Crosswalk> crosswalks;
  std::vector<DrivableArea> drivable_areas;

  /// Position of the lane with this id in `lanes`, if any. Requires an index current with `lanes`.
  std::optional<Index> index_of(std::int64_t lane_id) const {
    auto it = index_.find(lane_id);
    if (it == index_.end()) return std::nullopt;
    return it->second;
  }
  const Lane* find(std::int64_t lane_id) const {
    auto i = index_of(lane_id);
    return i ? &lanes[static_cast<std::size_t>(*i)] : nullptr;
  }

  /// Rebuilds the id index. Throws GraphError on a duplicate lane id.
  void reindex() {
    index_.clear();
    index_.reserve(lanes.size());
    for (std::size_t i = 0; i < lanes.size(); ++i)
      if (!index_.emplace(lanes[i].id, static_cast<Index>(i)).second)
        dyngraph::detail::throw_message<GraphError>({"lane map '", name, "': duplicate lane id ", lanes[i].id});
  }

  /// Reindexes, then checks that every topology reference names an existing lane and every centreline has at
  /// least two finite points. Throws GraphError naming the lane and the dangling reference.
  void validate() {
    reindex();
    auto check_ref = [&](const Lane& lane, std::int64_t ref, std::string_view what) {
      if (!index_.count(ref))
        dyngraph::detail::throw_message<GraphError>(
            {"lane map '", name, "': lane ", lane.id, " has ", what, " ", ref, ", which is not a lane of the map"});
    };
    for (const Lane& lane : lanes) {
      for (auto p : lane.predecessors) check_ref(lane, p, "predecessor");
      for (auto s : lane.successors) check_ref(lane, s, "successor");
      if (lane.left_neighbor) check_ref(lane, *lane.left_neighbor, "left neighbour");
      if (lane.right_neighbor) check_ref(lane, *lane.right_neighbor, "right neighbour");
      if (lane.centerline.rows() < 2)
        dyngraph::detail::throw_message<GraphError>({"lane map '", name, "': lane ", lane.id, " has a centreline with ",
                                                     lane.centerline.rows(), " point(s), expected at least 2"});
      if (!lane.centerline.allFinite())
        dyngraph::detail::throw_message<GraphError>(
            {"lane map '", name, "': lane ", lane.id, " has a non-finite centreline point"});
    }
  }

private:
  std::unordered_map<std::int64_t, Index> index_;
};

}  // namespace dyngraph::forecast
