#pragma once
/// \file
/// lanelet2 line-string types and subtypes <-> LaneMark, and the lane-change rule lanelet2's traffic rules
/// apply to a shared bound: `line_thin`/`line_thick` + `dashed` (or `dashed_dashed`) may be crossed both ways,
/// `dashed_solid` only from its left side to its right side, `solid_dashed` only from right to left (sides seen
/// along the line's direction); `virtual` bounds may be crossed; `solid`, `solid_solid`, `road_border`,
/// `guard_rail`, `curbstone`, `wall`, `fence`, `stop_line` and unknown types may not.

#include <string>
#include <string_view>
#include <utility>

#include "dyngraph/forecast/interaction/osm_document.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::interaction {

/// The mark of a way from its `type` and `subtype` tags.
DYNGRAPH_DECL LaneMark lane_mark_from_tags(const OsmTags& tags)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::string* type = find_tag(tags, "type");
  const std::string* sub = find_tag(tags, "subtype");
  const std::string_view t = type ? std::string_view(*type) : std::string_view();
  const std::string_view s = sub ? std::string_view(*sub) : std::string_view();
  if (t == "line_thin" || t == "line_thick") {
    if (s == "dashed") return LaneMark::Dashed;
    if (s == "solid") return LaneMark::Solid;
    if (s == "dashed_dashed") return LaneMark::DoubleDashed;
    if (s == "solid_solid") return LaneMark::DoubleSolid;
    if (s == "dashed_solid") return LaneMark::DashedSolid;
    if (s == "solid_dashed") return LaneMark::SolidDashed;
    if (s == "none") return LaneMark::None;
    return LaneMark::Unknown;
  }
  if (t == "virtual") return LaneMark::Virtual;
  if (t == "road_border" || t == "guard_rail" || t == "curbstone" || t == "wall" || t == "fence")
    return LaneMark::RoadBorder;
  if (t == "stop_line") return LaneMark::StopLine;
  return LaneMark::Unknown;
}
#else
;
#endif

/// The colour tag (`color=white|yellow|blue`) of a way.
inline MarkColor mark_color_from_tags(const OsmTags& tags) {
  const std::string* c = find_tag(tags, "color");
  if (!c) return MarkColor::Unknown;
  if (*c == "white") return MarkColor::White;
  if (*c == "yellow") return MarkColor::Yellow;
  if (*c == "blue") return MarkColor::Blue;
  return MarkColor::Unknown;
}

/// Tags that lane_mark_from_tags / mark_color_from_tags map back to (mark, color). Unknown gives no type tag.
DYNGRAPH_DECL OsmTags tags_for_lane_mark(LaneMark mark, MarkColor color)
#if DYNGRAPH_FUNCTION_BODIES
{
  OsmTags tags;
  auto line = [&](const char* subtype) {
    detail::add_osm_tag(tags, "subtype", subtype);
    detail::add_osm_tag(tags, "type", "line_thin");
  };
  switch (mark) {
    case LaneMark::Unknown: break;
    case LaneMark::None: line("none"); break;
    case LaneMark::Virtual: detail::add_osm_tag(tags, "type", "virtual"); break;
    case LaneMark::Dashed: line("dashed"); break;
    case LaneMark::Solid: line("solid"); break;
    case LaneMark::DoubleDashed: line("dashed_dashed"); break;
    case LaneMark::DoubleSolid: line("solid_solid"); break;
    case LaneMark::DashedSolid: line("dashed_solid"); break;
    case LaneMark::SolidDashed: line("solid_dashed"); break;
    case LaneMark::RoadBorder: detail::add_osm_tag(tags, "type", "road_border"); break;
    case LaneMark::StopLine: detail::add_osm_tag(tags, "type", "stop_line"); break;
  }
  switch (color) {
    case MarkColor::Unknown: break;
    case MarkColor::White: detail::add_osm_tag(tags, "color", "white"); break;
    case MarkColor::Yellow: detail::add_osm_tag(tags, "color", "yellow"); break;
    case MarkColor::Blue: detail::add_osm_tag(tags, "color", "blue"); break;
  }
  return tags;
}
#else
;
#endif

/// Whether a line of this mark may be crossed from the side on its right (seen along the line's direction) to
/// the side on its left (`to_left` true), or from left to right (`to_left` false).
DYNGRAPH_DECL bool lane_change_allowed(LaneMark mark, bool to_left)
#if DYNGRAPH_FUNCTION_BODIES
{
  switch (mark) {
    case LaneMark::Dashed:
    case LaneMark::DoubleDashed:
    case LaneMark::Virtual:
    case LaneMark::None: return true;
    case LaneMark::DashedSolid: return !to_left;
    case LaneMark::SolidDashed: return to_left;
    default: return false;
  }
}
#else
;
#endif

}  // namespace dyngraph::forecast::interaction
