#pragma once
/// \file
/// Argoverse 2 static maps (`log_map_archive_<id>.json`, nlohmann-json) as a LaneMap.
///
/// - Lane segments -> Lane: id, lane_type (VEHICLE/BIKE/BUS), left/right boundary polylines, mark types
///   (DASHED_WHITE -> Dashed + White, DOUBLE_SOLID_YELLOW -> DoubleSolid + Yellow, DASH_SOLID_* -> DashedSolid,
///   SOLID_DASH_* -> SolidDashed, SOLID_BLUE -> Solid + Blue, NONE -> None, UNKNOWN -> Unknown), neighbours,
///   predecessors, successors, is_intersection. Points are {x, y, z} in the city frame (the frame of the
///   tracks); z is dropped. Lanes, crosswalks and drivable areas are sorted by id.
/// - Centerline: the file's `centerline` (forecasting maps have one) with repeated consecutive points removed.
///   Without one, av2-api's compute_midpoint_line with 10 points: both bounds resampled to 10 points equally
///   spaced in arc length and averaged (after removing repeated points, which av2's interp_arc would divide by);
///   if a bound is a single point, the midpoints of that point with every point of the other bound.
/// - Lane change: can_change_left is true when the lane has a left neighbour in the map and its left bound may
///   be crossed from right to left (interaction::lane_change_allowed: dashed, double dashed and NONE may be
///   crossed; DASH_SOLID only from its left side, SOLID_DASH only from its right side; solid, double solid and
///   UNKNOWN may not); can_change_right likewise for the right bound crossed from left to right.
/// - References to lanes outside the archive: AV2 log maps are cut around the scenario, so lanes legitimately
///   name predecessors, successors and neighbours that the file does not contain. They are dropped (neighbours
///   reset to none) and counted in MapStats, so LaneMap::validate() keeps meaning "no dangling reference".
///
/// Bad input throws InputError naming the file, the byte offset (JSON syntax errors) or the JSON path of the
/// field (e.g. `lane_segments[205119120].left_lane_mark_type`) and what was expected. Thread safety: pure.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_set>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "dyngraph/forecast/interaction/centerline.hpp"
#include "dyngraph/forecast/interaction/lanelet2_line_types.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/input_file.hpp"
#include "dyngraph/util/json_input.hpp"

namespace dyngraph::forecast::av2 {

/// What map reading dropped.
struct MapStats {
  Index dangling_references = 0;  ///< predecessor/successor/neighbour ids not in the file, removed
};

/// av2-api's NUM_CENTERLINE_INTERP_PTS.
inline constexpr Index centerline_points = 10;

/// The AV2 mark type spelling (e.g. "DASH_SOLID_YELLOW") as mark and colour; nullopt if unknown.
DYNGRAPH_DECL std::optional<std::pair<LaneMark, MarkColor>> lane_mark_from_av2(std::string_view s)
#if DYNGRAPH_FUNCTION_BODIES
{
  if (s == "NONE") return std::pair{LaneMark::None, MarkColor::Unknown};
  if (s == "UNKNOWN") return std::pair{LaneMark::Unknown, MarkColor::Unknown};
  if (s == "SOLID_BLUE") return std::pair{LaneMark::Solid, MarkColor::Blue};
  const std::size_t cut = s.rfind('_');
  if (cut == std::string_view::npos) return std::nullopt;
  const std::string_view pattern = s.substr(0, cut), colour = s.substr(cut + 1);
  MarkColor c;
  if (colour == "WHITE") c = MarkColor::White;
  else if (colour == "YELLOW") c = MarkColor::Yellow;
  else return std::nullopt;
  if (pattern == "DASHED") return std::pair{LaneMark::Dashed, c};
  if (pattern == "SOLID") return std::pair{LaneMark::Solid, c};
  if (pattern == "DOUBLE_DASH") return std::pair{LaneMark::DoubleDashed, c};
  if (pattern == "DOUBLE_SOLID") return std::pair{LaneMark::DoubleSolid, c};
  if (pattern == "DASH_SOLID") return std::pair{LaneMark::DashedSolid, c};
  if (pattern == "SOLID_DASH") return std::pair{LaneMark::SolidDashed, c};
  return std::nullopt;
}
#else
;
#endif

/// av2-api's compute_midpoint_line(left, right, 10), without its division by zero on repeated points (see the
/// file comment). Throws dyngraph::Error if a bound is empty or the result has fewer than 2 distinct points.
inline Polyline av2_midpoint_line(const Polyline& left, const Polyline& right) {
  const Polyline l = remove_zero_length_chords(left), r = remove_zero_length_chords(right);
  if (l.rows() < 2 || r.rows() < 2) return midpoint_centerline(l, r);  // the single-point rule
  Polyline c = 0.5 * (resample_by_arc_length(l, centerline_points) + resample_by_arc_length(r, centerline_points));
  c = remove_zero_length_chords(c);
  if (c.rows() < 2) throw Error("av2_midpoint_line: the bounds give fewer than 2 distinct centre points");
  return c;
}

namespace detail {

using Json = nlohmann::json;

/// Reads fields of one JSON document, naming the file and the JSON path in errors.
struct JsonFields {
  const std::string& file;

  [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
    throw InputError(file, InputError::Location::none(), path, problem);
  }
  const Json& member(const Json& obj, const char* key, const std::string& path) const {
    if (!obj.is_object()) fail(path, "expected an object");
    auto it = obj.find(key);
    if (it == obj.end()) fail(path + "." + key, "missing");
    return *it;
  }
  std::int64_t integer(const Json& v, const std::string& path) const {
    if (!v.is_number_integer()) fail(path, "expected an integer, got " + std::string(v.type_name()));
    return v.get<std::int64_t>();
  }
  std::optional<std::int64_t> optional_integer(const Json& obj, const char* key, const std::string& path) const {
    auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) return std::nullopt;
    return integer(*it, path + "." + key);
  }
  std::vector<std::int64_t> integers(const Json& v, const std::string& path) const {
    if (!v.is_array()) fail(path, "expected an array of integers, got " + std::string(v.type_name()));
    std::vector<std::int64_t> out;
    for (std::size_t i = 0; i < v.size(); ++i) out.push_back(integer(v[i], path + "[" + std::to_string(i) + "]"));
    return out;
  }
  const std::string& string(const Json& v, const std::string& path) const {
    if (!v.is_string()) fail(path, "expected a string, got " + std::string(v.type_name()));
    return v.get_ref<const std::string&>();
  }
  /// A list of {x, y[, z]} points with at least `min_points` entries.
  Polyline points(const Json& v, const std::string& path, Index min_points) const {
    if (!v.is_array()) fail(path, "expected an array of points, got " + std::string(v.type_name()));
    if (static_cast<Index>(v.size()) < min_points)
      fail(path, std::to_string(v.size()) + " point(s), expected at least " + std::to_string(min_points));
    Polyline p(static_cast<Index>(v.size()), 2);
    for (std::size_t i = 0; i < v.size(); ++i) {
      const std::string at = path + "[" + std::to_string(i) + "]";
      for (int d = 0; d < 2; ++d) {
        const Json& c = member(v[i], d == 0 ? "x" : "y", at);
        if (!c.is_number()) fail(at + (d == 0 ? ".x" : ".y"), "expected a number");
        const double value = c.get<double>();
        if (!std::isfinite(value)) fail(at + (d == 0 ? ".x" : ".y"), "not finite");
        p(static_cast<Index>(i), d) = value;
      }
    }
    return p;
  }
  /// The object `top[key]`, a map from id strings to objects.
  const Json& section(const Json& top, const char* key) const {
    const Json& s = member(top, key, "");
    if (!s.is_object()) fail(key, "expected an object keyed by id");
    return s;
  }
};

inline LaneType lane_type_from_av2(const JsonFields& f, const std::string& s, const std::string& path) {
  if (s == "VEHICLE") return LaneType::Vehicle;
  if (s == "BIKE") return LaneType::Bike;
  if (s == "BUS") return LaneType::Bus;
  f.fail(path, "'" + s + "', expected VEHICLE, BIKE or BUS");
}

inline Lane read_lane(const JsonFields& f, const Json& j, const std::string& path) {
  Lane lane;
  lane.id = f.integer(f.member(j, "id", path), path + ".id");
  lane.type = lane_type_from_av2(f, f.string(f.member(j, "lane_type", path), path + ".lane_type"), path + ".lane_type");
  lane.left.points = f.points(f.member(j, "left_lane_boundary", path), path + ".left_lane_boundary", 1);
  lane.right.points = f.points(f.member(j, "right_lane_boundary", path), path + ".right_lane_boundary", 1);
  for (auto [bound, key] : {std::pair{&lane.left, "left_lane_mark_type"}, std::pair{&lane.right, "right_lane_mark_type"}}) {
    const std::string& s = f.string(f.member(j, key, path), path + "." + key);
    const auto mark = lane_mark_from_av2(s);
    if (!mark) f.fail(path + "." + key, "'" + s + "' is not an AV2 lane mark type");
    bound->mark = mark->first;
    bound->color = mark->second;
  }
  lane.left_neighbor = f.optional_integer(j, "left_neighbor_id", path);
  lane.right_neighbor = f.optional_integer(j, "right_neighbor_id", path);
  lane.predecessors = f.integers(f.member(j, "predecessors", path), path + ".predecessors");
  lane.successors = f.integers(f.member(j, "successors", path), path + ".successors");
  const Json& inter = f.member(j, "is_intersection", path);
  if (!inter.is_boolean()) f.fail(path + ".is_intersection", "expected a boolean");
  lane.is_intersection = inter.get<bool>();
  if (auto it = j.find("centerline"); it != j.end()) {
    lane.centerline = remove_zero_length_chords(f.points(*it, path + ".centerline", 2));
    if (lane.centerline.rows() < 2) f.fail(path + ".centerline", "fewer than 2 distinct points");
  } else {
    try {
      lane.centerline = av2_midpoint_line(lane.left.points, lane.right.points);
    } catch (const Error& e) {
      f.fail(path, std::string("no centerline and none can be computed from the bounds: ") + e.what());
    }
  }
  return lane;
}

}  // namespace detail

/// Builds the LaneMap of a parsed AV2 map document. `name` becomes LaneMap::name; `file` names the source
/// in errors. Fills `stats` if given. Throws InputError on a malformed document.
DYNGRAPH_DECL LaneMap map_from_json(const nlohmann::json& doc, const std::string& name, const std::string& file,
                             MapStats* stats = nullptr)
#if DYNGRAPH_FUNCTION_BODIES
{
  const detail::JsonFields f{file};
  LaneMap map;
  map.name = name;
  for (const auto& [key, j] : f.section(doc, "lane_segments").items())
    map.lanes.push_back(detail::read_lane(f, j, "lane_segments[" + key + "]"));
  for (const auto& [key, j] : f.section(doc, "pedestrian_crossings").items()) {
    const std::string path = "pedestrian_crossings[" + key + "]";
    Crosswalk c;
    c.id = f.integer(f.member(j, "id", path), path + ".id");
    c.edge1 = f.points(f.member(j, "edge1", path), path + ".edge1", 2);
    c.edge2 = f.points(f.member(j, "edge2", path), path + ".edge2", 2);
    map.crosswalks.push_back(std::move(c));
  }
  for (const auto& [key, j] : f.section(doc, "drivable_areas").items()) {
    const std::string path = "drivable_areas[" + key + "]";
    DrivableArea a;
    a.id = f.integer(f.member(j, "id", path), path + ".id");
    a.boundary = f.points(f.member(j, "area_boundary", path), path + ".area_boundary", 3);
    map.drivable_areas.push_back(std::move(a));
  }
  auto by_id = [](const auto& a, const auto& b) { return a.id < b.id; };
  std::sort(map.lanes.begin(), map.lanes.end(), by_id);
  std::sort(map.crosswalks.begin(), map.crosswalks.end(), by_id);
  std::sort(map.drivable_areas.begin(), map.drivable_areas.end(), by_id);
  for (std::size_t i = 1; i < map.lanes.size(); ++i)
    if (map.lanes[i].id == map.lanes[i - 1].id)
      f.fail("lane_segments", "two lane segments have id " + std::to_string(map.lanes[i].id));

  std::unordered_set<std::int64_t> ids;
  for (const Lane& lane : map.lanes) ids.insert(lane.id);
  Index dropped = 0;
  auto keep_known = [&](std::vector<std::int64_t>& refs) {
    const std::size_t before = refs.size();
    refs.erase(std::remove_if(refs.begin(), refs.end(), [&](std::int64_t r) { return !ids.count(r); }), refs.end());
    dropped += static_cast<Index>(before - refs.size());
  };
  auto keep_known_neighbor = [&](std::optional<std::int64_t>& n) {
    if (n && !ids.count(*n)) {
      n.reset();
      ++dropped;
    }
  };
  for (Lane& lane : map.lanes) {
    keep_known(lane.predecessors);
    keep_known(lane.successors);
    keep_known_neighbor(lane.left_neighbor);
    keep_known_neighbor(lane.right_neighbor);
    lane.can_change_left = lane.left_neighbor && interaction::lane_change_allowed(lane.left.mark, true);
    lane.can_change_right = lane.right_neighbor && interaction::lane_change_allowed(lane.right.mark, false);
  }
  if (stats) stats->dangling_references = dropped;
  map.validate();
  return map;
}
#else
;
#endif

/// Parses an AV2 map JSON document held in memory; `file` names it in errors, `name` becomes LaneMap::name.
/// Throws InputError if the text is not JSON (with the byte offset) or the map is malformed.
inline LaneMap parse_map(std::string_view text, const std::string& file, const std::string& name,
                         MapStats* stats = nullptr) {
  const nlohmann::json doc = parse_json_input(text, file);
  return read_guarded(file, [&] { return map_from_json(doc, name, file, stats); });
}

/// Reads `log_map_archive_<id>.json`. LaneMap::name is the file name's <id> (the whole stem if it lacks the
/// prefix). Throws InputError if the file cannot be read, is not JSON (with the byte offset) or is malformed.
inline LaneMap read_map(const std::filesystem::path& path, MapStats* stats = nullptr) {
  std::string name = path.stem().string();
  constexpr std::string_view prefix = "log_map_archive_";
  if (name.rfind(prefix, 0) == 0) name.erase(0, prefix.size());
  return parse_map(read_input_file(path), path.string(), name, stats);
}

}  // namespace dyngraph::forecast::av2
