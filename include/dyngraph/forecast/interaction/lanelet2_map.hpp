#pragma once
/// \file
/// lanelet2 `.osm` maps <-> LaneMap.
///
/// Reading: node lat/lon are projected to local metres with a LocalProjector (default origin (0, 0): UTM zone
/// 31 minus E(0, 0), the INTERACTION frame of the tracks). Every relation tagged type=lanelet becomes a lane
/// (subtype road/highway/play_street/emergency_lane or none: Vehicle; bus_lane: Bus; bicycle_lane: Bike;
/// other: Unknown), except subtype crosswalk/walkway, which become Crosswalks (edge1 = left, edge2 = right).
/// A lane's direction is its left way's direction; the right way is used reversed if it runs the other way
/// (end points matched). Bounds keep their way's points and id (LaneBoundary::source_id) and get their mark and
/// colour from the way's tags (lanelet2_line_types.hpp). Centrelines: midpoint_centerline(left, right, 10).
/// Topology, between lanes of the same type: B succeeds A if A's left and right bounds end at the nodes where
/// B's bounds start (lanelet2 `follows`); A is B's left neighbour if A's right bound is B's left bound, the same
/// way used in the same direction (lanelet2 `leftOf`); can_change_left/right come from the shared bound's line
/// type. is_intersection stays false and speed_limit empty: lanelet2 maps carry neither as lanelet tags.
///
/// Writing: the inverse. Shared points (bitwise-equal coordinates) become one node, bounds with the same
/// source_id one way; nodes are inverse-projected with the same projector. Centrelines are not stored (lanelet2
/// has none) and are recomputed on reading; drivable areas are not written.

#include <algorithm>
#include <bit>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>
#include <unordered_map>
#include <span>
#include <utility>
#include <vector>

#include "dyngraph/forecast/csv.hpp"
#include "dyngraph/forecast/geo/local_projector.hpp"
#include "dyngraph/forecast/interaction/centerline.hpp"
#include "dyngraph/forecast/interaction/lanelet2_line_types.hpp"
#include "dyngraph/forecast/interaction/osm_document.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/atomic_file.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/input_file.hpp"

namespace dyngraph::forecast::interaction {

namespace detail {
/// A lanelet bound while building: its way, whether it is used reversed, its points and end node ids.
struct OrientedBound {
  const OsmWay* way = nullptr;
  bool reversed = false;
  Polyline points;
  std::int64_t front_node = 0, back_node = 0;
};

/// `xy[k]`: the local position of `doc.nodes[k]`. Throws InputError for a node reference that is not in `doc`
/// (parse_osm has rejected those already; this is for documents built by hand).
inline OrientedBound oriented_bound(const OsmDocument& doc, const OsmWay& way, bool reversed,
                                    const std::vector<Eigen::Vector2d>& xy) {
  OrientedBound b;
  b.way = &way;
  b.reversed = reversed;
  const auto n = static_cast<Index>(way.node_refs.size());
  b.points.resize(n, 2);
  for (Index i = 0; i < n; ++i) {
    const std::int64_t ref = way.node_refs[static_cast<std::size_t>(reversed ? n - 1 - i : i)];
    const OsmNode* node = doc.node(ref);
    if (!node)
      dyngraph::detail::throw_input_error(doc.file, InputError::Location::at_line(way.line), {"way ", way.id, " nd"},
                                          {"references node ", ref, ", which does not exist"});
    b.points.row(i) = xy[static_cast<std::size_t>(node - doc.nodes.data())].transpose();
  }
  b.front_node = way.node_refs[reversed ? way.node_refs.size() - 1 : 0];
  b.back_node = way.node_refs[reversed ? 0 : way.node_refs.size() - 1];
  return b;
}

inline LaneType lane_type_from_subtype(const std::string* subtype) {
  if (!subtype || *subtype == "road" || *subtype == "highway" || *subtype == "play_street" ||
      *subtype == "emergency_lane")
    return LaneType::Vehicle;
  if (*subtype == "bus_lane") return LaneType::Bus;
  if (*subtype == "bicycle_lane") return LaneType::Bike;
  if (*subtype == "crosswalk" || *subtype == "walkway") return LaneType::Crosswalk;
  return LaneType::Unknown;
}

inline const char* subtype_for_lane_type(LaneType t) {
  switch (t) {
    case LaneType::Vehicle: return "road";
    case LaneType::Bus: return "bus_lane";
    case LaneType::Bike: return "bicycle_lane";
    case LaneType::Crosswalk: return "crosswalk";
    case LaneType::Unknown: return "unknown";
  }
  return "unknown";
}
}  // namespace detail

/// Most lanelets that may start at one pair of bound nodes (lanelet2 `follows`: each lanelet ending there links
/// to all of them). Real splits have 2-5; the limit keeps successor links linear in the number of lanelets.
inline constexpr std::size_t kMaxLaneletsSharingStart = 64;

/// Builds the LaneMap of a parsed lanelet2 document (see the file comment). `name` becomes LaneMap::name.
/// Throws InputError naming the file, the relation's line and "relation ID left|right" for a lanelet without
/// exactly one left and one right way member, or with a bound of fewer than 2 distinct points, and for more
/// than kMaxLaneletsSharingStart lanelets starting at the same two nodes; the returned map
/// is validated (LaneMap::validate()).
DYNGRAPH_DECL LaneMap lane_map_from_osm(const OsmDocument& doc, const geo::LocalProjector& projector, std::string name)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::vector<Eigen::Vector2d> xy;  // per node of doc.nodes, found through doc.node(id)
  xy.reserve(doc.nodes.size());
  for (const OsmNode& n : doc.nodes) {
    try {
      xy.push_back(projector.to_local({n.lat, n.lon}));
    } catch (const Error& e) {
      dyngraph::detail::throw_input_error(doc.file, InputError::Location::at_line(n.line), {"node ", n.id}, {e.what()});
    }
  }
  LaneMap map;
  map.name = std::move(name);
  struct Built {
    detail::OrientedBound left, right;
    std::uint64_t line = 0;  ///< the relation's line
  };
  std::vector<Built> built;
  for (const OsmRelation& rel : doc.relations) {
    const std::string* type = find_tag(rel.tags, "type");
    if (!type || *type != "lanelet") continue;
    const auto at_relation = InputError::Location::at_line(rel.line);
    auto bound = [&](const char* role) -> const OsmWay& {
      const OsmWay* found = nullptr;
      for (const OsmMember& m : rel.members) {
        if (m.role != role) continue;
        if (m.type != "way")
          dyngraph::detail::throw_input_error(doc.file, at_relation, {"relation ", rel.id, " ", role},
                                              {"the ", role, " member must be a way, found a ", m.type});
        if (found)
          dyngraph::detail::throw_input_error(doc.file, at_relation, {"relation ", rel.id, " ", role},
                                              {"a lanelet needs exactly one ", role, " bound, found several"});
        found = doc.way(m.ref);
      }
      if (!found)
        dyngraph::detail::throw_input_error(
            doc.file, at_relation, {"relation ", rel.id, " ", role},
            {"a lanelet needs a ", role, " bound (member type=\"way\" role=\"", role, "\")"});
      if (found->node_refs.size() < 2)
        dyngraph::detail::throw_input_error(doc.file, at_relation, {"relation ", rel.id, " ", role},
                                            {"bound way ", found->id, " has fewer than 2 nodes"});
      return *found;
    };
    const OsmWay& lw = bound("left");
    const OsmWay& rw = bound("right");
    const LaneType lane_type = detail::lane_type_from_subtype(find_tag(rel.tags, "subtype"));
    detail::OrientedBound left = detail::oriented_bound(doc, lw, false, xy);
    detail::OrientedBound right = detail::oriented_bound(doc, rw, false, xy);
    if (lane_type == LaneType::Crosswalk) {
      map.crosswalks.push_back({rel.id, std::move(left.points), std::move(right.points)});
      continue;
    }
    const auto& L = left.points;
    const auto& R = right.points;
    const double same = (L.row(0) - R.row(0)).norm() + (L.row(L.rows() - 1) - R.row(R.rows() - 1)).norm();
    const double flipped = (L.row(0) - R.row(R.rows() - 1)).norm() + (L.row(L.rows() - 1) - R.row(0)).norm();
    if (flipped < same) right = detail::oriented_bound(doc, rw, true, xy);
    Lane lane;
    lane.id = rel.id;
    lane.type = lane_type;
    for (auto [b, out] : {std::pair{&left, &lane.left}, std::pair{&right, &lane.right}}) {
      if (remove_zero_length_chords(b->points).rows() < 2)
        dyngraph::detail::throw_input_error(doc.file, at_relation,
                                            {"relation ", rel.id, b == &left ? " left" : " right"},
                                            {"bound way ", b->way->id, " has fewer than 2 distinct points"});
      out->points = b->points;
      out->mark = lane_mark_from_tags(b->way->tags);
      out->color = mark_color_from_tags(b->way->tags);
      out->source_id = b->way->id;
    }
    try {
      lane.centerline = midpoint_centerline(left.points, right.points, 10);
    } catch (const Error& e) {
      dyngraph::detail::throw_input_error(doc.file, at_relation, {"relation ", rel.id}, {e.what()});
    }
    map.lanes.push_back(std::move(lane));
    built.push_back({std::move(left), std::move(right), rel.line});
  }

  // follows: successors start at the nodes where a lane's bounds end. Lanelets grouped by a key as sorted
  // (key, lanelet) pairs, a group being an equal range in lanelet order: the sort's instantiations are shared by
  // both groupings and cost less code than a std::map of vectors.
  using Keyed = std::pair<std::pair<std::int64_t, std::int64_t>, std::size_t>;
  std::vector<Keyed> by_start, by_right_way;  // (left front node, right front node); (right way id, reversed)
  for (std::size_t i = 0; i < built.size(); ++i) {
    by_start.push_back({{built[i].left.front_node, built[i].right.front_node}, i});
    by_right_way.push_back({{built[i].right.way->id, built[i].right.reversed ? 1 : 0}, i});
  }
  std::sort(by_start.begin(), by_start.end());
  std::sort(by_right_way.begin(), by_right_way.end());
  auto group = [](const std::vector<Keyed>& keyed, std::pair<std::int64_t, std::int64_t> key) {
    const auto first = std::lower_bound(keyed.begin(), keyed.end(), Keyed{key, 0});
    const auto last = std::upper_bound(first, keyed.end(), Keyed{key, std::numeric_limits<std::size_t>::max()});
    return std::span<const Keyed>(first, last);
  };
  // Each lanelet ending at a node pair links to every lanelet starting there: bounding the group bounds the links
  // by kMaxLaneletsSharingStart x lanelets (20,000 lanelets on one node pair would make 4e8). The error names the
  // first lanelet, in document order, beyond the limit of its group.
  std::size_t over_limit = built.size();
  for (std::size_t g = 0; g + kMaxLaneletsSharingStart < by_start.size(); ++g)
    if (by_start[g + kMaxLaneletsSharingStart].first == by_start[g].first)
      over_limit = std::min(over_limit, by_start[g + kMaxLaneletsSharingStart].second);
  if (over_limit < built.size()) {
    const Built& b = built[over_limit];
    dyngraph::detail::throw_input_error(
        doc.file, InputError::Location::at_line(b.line), {"relation ", map.lanes[over_limit].id},
        {"more than ", kMaxLaneletsSharingStart, " lanelets start at nodes ", b.left.front_node, " and ",
         b.right.front_node, " (kMaxLaneletsSharingStart; a road splits into a few lanes, not hundreds)"});
  }
  for (std::size_t i = 0; i < built.size(); ++i) {
    Lane& a = map.lanes[i];
    for (const auto& [key, j] : group(by_start, {built[i].left.back_node, built[i].right.back_node})) {
      Lane& b = map.lanes[j];
      if (j == i || b.type != a.type) continue;
      a.successors.push_back(b.id);
      b.predecessors.push_back(a.id);
    }
  }
  for (std::size_t j = 0; j < built.size(); ++j) {
    Lane& b = map.lanes[j];
    for (const auto& [key, i] : group(by_right_way, {built[j].left.way->id, built[j].left.reversed ? 1 : 0})) {
      Lane& a = map.lanes[i];  // a.right == b.left: a is left of b
      if (i == j || a.type != b.type || b.left_neighbor || a.right_neighbor) continue;
      b.left_neighbor = a.id;
      a.right_neighbor = b.id;
      // b crosses to the left of the line if it uses the way forward; a crosses to the right of it.
      b.can_change_left = lane_change_allowed(b.left.mark, !built[j].left.reversed);
      a.can_change_right = lane_change_allowed(a.right.mark, built[i].right.reversed);
      break;
    }
  }
  map.validate();
  return map;
}
#else
;
#endif

/// Parses lanelet2 OSM XML held in memory (parse_osm, then lane_map_from_osm).
inline LaneMap parse_lanelet2_osm(std::string_view xml, const std::string& file, std::string name,
                                  const geo::LocalProjector& projector = geo::LocalProjector()) {
  return lane_map_from_osm(parse_osm(xml, file), projector, std::move(name));
}

/// Reads a lanelet2 `.osm` file; LaneMap::name is the file stem (`DR_CHN_Merging_ZS0`).
inline LaneMap read_lanelet2_osm(const std::filesystem::path& path,
                                 const geo::LocalProjector& projector = geo::LocalProjector()) {
  const std::string text = read_text_file(path);
  return read_guarded(path.string(),
                      [&] { return parse_lanelet2_osm(text, path.string(), path.stem().string(), projector); });
}

/// The lanelet2 document of a LaneMap (see the file comment). Relation ids are lane and crosswalk ids; ways keep
/// their source_id where set; other ways and all nodes get fresh ids above every id in use.
/// Throws dyngraph::Error for a lane of type Crosswalk (write crosswalks through LaneMap::crosswalks), a bound
/// with fewer than 2 points, two bounds with one source_id but different points, or a left bound that runs
/// against the stored direction of its shared way (the format cannot say so).
DYNGRAPH_DECL OsmDocument osm_from_lane_map(const LaneMap& map, const geo::LocalProjector& projector)
#if DYNGRAPH_FUNCTION_BODIES
{
  OsmDocument doc;
  std::int64_t next_id = 0;
  for (const Lane& l : map.lanes) next_id = std::max({next_id, l.id, l.left.source_id, l.right.source_id});
  for (const Crosswalk& c : map.crosswalks) next_id = std::max(next_id, c.id);
  ++next_id;
  // Lane bounds without a source id get way ids first, so that a written-and-reread map (whose bounds then all
  // have source ids) numbers its nodes and crosswalk ways exactly as before.
  std::vector<std::int64_t> bound_way_ids;
  for (const Lane& l : map.lanes)
    for (const LaneBoundary* b : {&l.left, &l.right}) bound_way_ids.push_back(b->source_id >= 0 ? b->source_id : next_id++);
  // Points with equal coordinates share a node, numbered at its first visit. The points of all bounds in the
  // order way_for visits them below (each lane's left and right bound, then each crosswalk's edge1 and edge2),
  // keyed by their coordinates' bits (-0 as +0, equal as numbers) with their visit index: sorted, a point's first
  // visit starts its equal range. The pair type and its sort are lane_map_from_osm's, so the writer instantiates
  // no container of its own (a std::map of coordinates would be one more in every file that includes it).
  using Keyed = std::pair<std::pair<std::int64_t, std::int64_t>, std::size_t>;
  auto bits = [](double v) { return std::bit_cast<std::int64_t>(v == 0 ? 0.0 : v); };
  std::vector<Keyed> visits;
  auto add_visits = [&](const Polyline& p) {
    for (Index i = 0; i < p.rows(); ++i) visits.push_back({{bits(p(i, 0)), bits(p(i, 1))}, visits.size()});
  };
  for (const Lane& l : map.lanes) {
    add_visits(l.left.points);
    add_visits(l.right.points);
  }
  for (const Crosswalk& c : map.crosswalks) {
    add_visits(c.edge1);
    add_visits(c.edge2);
  }
  std::sort(visits.begin(), visits.end());
  std::vector<std::size_t> first_visit(visits.size());
  for (std::size_t i = 0; i < visits.size(); ++i)
    first_visit[visits[i].second] =
        i > 0 && visits[i].first == visits[i - 1].first ? first_visit[visits[i - 1].second] : visits[i].second;
  std::vector<std::int64_t> node_at_first_visit(visits.size(), -1);
  std::size_t visit = 0;
  std::unordered_map<std::int64_t, std::size_t> way_of;  // way id -> index in doc.ways
  auto refs_of = [&](const Polyline& p) {
    std::vector<std::int64_t> refs;
    for (Index i = 0; i < p.rows(); ++i, ++visit) {
      std::int64_t& node = node_at_first_visit[first_visit[visit]];
      if (node < 0) {
        node = next_id++;
        const geo::LatLon g = projector.to_geo(Eigen::Vector2d(p(i, 0), p(i, 1)));
        OsmNode& n = doc.nodes.emplace_back();
        n.id = node;
        n.lat = g.lat;
        n.lon = g.lon;
      }
      refs.push_back(node);
    }
    return refs;
  };
  // Adds the way `id` for a bound, or checks it against the way already written under that id
  // (`must_be_forward` for left bounds). id < 0: a fresh id.
  auto way_for = [&](const Polyline& points, std::int64_t id, const OsmTags& tags, bool must_be_forward,
                     const std::string& what) {
    if (points.rows() < 2) dyngraph::detail::throw_message<Error>({"lanelet2 writer: ", what, " has fewer than 2 points"});
    std::vector<std::int64_t> refs = refs_of(points);
    if (auto it = way_of.find(id); id >= 0 && it != way_of.end()) {
      const std::vector<std::int64_t>& stored = doc.ways[it->second].node_refs;
      const bool forward = stored == refs;
      const bool backward = std::equal(stored.begin(), stored.end(), refs.rbegin(), refs.rend());
      if (!forward && !backward)
        dyngraph::detail::throw_message<Error>(
            {"lanelet2 writer: ", what, " shares way ", id, " with another bound but has different points"});
      if (!forward && must_be_forward)
        dyngraph::detail::throw_message<Error>(
            {"lanelet2 writer: ", what, " runs against the direction of its shared way ", id});
      return id;
    }
    if (id < 0) id = next_id++;
    way_of.emplace(id, doc.ways.size());
    OsmWay& w = doc.ways.emplace_back();
    w.id = id;
    w.node_refs = std::move(refs);
    w.tags = tags;
    return id;
  };
  // A lanelet relation (lanes and crosswalks alike) with its left and right way.
  auto add_lanelet = [&](std::int64_t id, std::int64_t left, std::int64_t right, const char* subtype) {
    OsmRelation& r = doc.relations.emplace_back();
    r.id = id;
    for (const auto& [ref, role] : {std::pair{left, "left"}, std::pair{right, "right"}}) {
      OsmMember& m = r.members.emplace_back();
      m.type = "way";
      m.ref = ref;
      m.role = role;
    }
    detail::add_osm_tag(r.tags, "subtype", subtype);
    detail::add_osm_tag(r.tags, "type", "lanelet");
  };
  std::size_t bound_index = 0;
  for (const Lane& l : map.lanes) {
    if (l.type == LaneType::Crosswalk)
      dyngraph::detail::throw_message<Error>(
          {"lanelet2 writer: lane ", l.id, " has type Crosswalk; lanelet2 crosswalks are written from LaneMap::crosswalks"});
    const std::string what = "lane " + std::to_string(l.id);
    const std::int64_t left = way_for(l.left.points, bound_way_ids[bound_index++],
                                      tags_for_lane_mark(l.left.mark, l.left.color), true, what + " left bound");
    const std::int64_t right = way_for(l.right.points, bound_way_ids[bound_index++],
                                       tags_for_lane_mark(l.right.mark, l.right.color), false, what + " right bound");
    add_lanelet(l.id, left, right, detail::subtype_for_lane_type(l.type));
  }
  for (const Crosswalk& c : map.crosswalks) {
    const std::string what = "crosswalk " + std::to_string(c.id);
    const OsmTags tags = tags_for_lane_mark(LaneMark::Virtual, MarkColor::Unknown);
    const std::int64_t e1 = way_for(c.edge1, -1, tags, true, what + " edge1");
    const std::int64_t e2 = way_for(c.edge2, -1, tags, true, what + " edge2");
    add_lanelet(c.id, e1, e2, "crosswalk");
  }
  doc.index();
  return doc;
}
#else
;
#endif

/// The lanelet2 OSM XML of a LaneMap (osm_from_lane_map, then format_osm).
inline std::string format_lanelet2_osm(const LaneMap& map, const geo::LocalProjector& projector = geo::LocalProjector()) {
  return format_osm(osm_from_lane_map(map, projector));
}

/// Writes a LaneMap as a lanelet2 `.osm` file with write_file_atomically.
inline void write_lanelet2_osm(const std::filesystem::path& path, const LaneMap& map,
                               const geo::LocalProjector& projector = geo::LocalProjector()) {
  write_file_atomically(path, format_lanelet2_osm(map, projector));
}

}  // namespace dyngraph::forecast::interaction
