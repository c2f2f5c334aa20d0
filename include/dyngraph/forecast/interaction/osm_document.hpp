#pragma once
/// \file
/// OSM XML 0.6 as lanelet2 writes it: nodes (id, lat, lon, tags), ways (node refs, tags) and relations
/// (typed members with roles, tags). parse_osm() checks the structure and every reference; format_osm() writes
/// a document back. This layer knows nothing about lanelets (see lanelet2_map.hpp).
/// Angles in degrees. Value types; no shared state.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <unordered_map>
#include <utility>
#include <vector>

#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"
#include "dyngraph/util/error_message.hpp"
#include "dyngraph/util/xml.hpp"

// Only the bodies of parse_osm and its helpers use pugixml: with dyngraph::compiled, a file that reads maps
// parses the declarations alone (see compiled_functions.hpp).
#if DYNGRAPH_FUNCTION_BODIES
#include <pugixml.hpp>
#endif

namespace dyngraph::forecast::interaction {

/// Key/value tags of an element, in file order.
using OsmTags = std::vector<std::pair<std::string, std::string>>;

/// The value of tag `key`, or nullptr.
inline const std::string* find_tag(const OsmTags& tags, std::string_view key) {
  for (const auto& [k, v] : tags)
    if (k == key) return &v;
  return nullptr;
}

struct OsmNode {
  std::int64_t id = 0;
  double lat = 0, lon = 0;  ///< degrees
  OsmTags tags;
  std::uint64_t line = 0;  ///< 1-based line of the element in its file (0 if built in memory)
};

struct OsmWay {
  std::int64_t id = 0;
  std::vector<std::int64_t> node_refs;
  OsmTags tags;
  std::uint64_t line = 0;
};

/// A relation member: type is "node", "way" or "relation".
struct OsmMember {
  std::string type;
  std::int64_t ref = 0;
  std::string role;
};

struct OsmRelation {
  std::int64_t id = 0;
  std::vector<OsmMember> members;
  OsmTags tags;
  std::uint64_t line = 0;
};

/// A parsed OSM file. Lookups by id are O(1) after index() (parse_osm calls it).
struct OsmDocument {
  std::string file;  ///< for error messages
  std::vector<OsmNode> nodes;
  std::vector<OsmWay> ways;
  std::vector<OsmRelation> relations;

  /// Rebuilds the id indices. Throws InputError on a duplicate id within one element type.
  void index() {
    node_index_.clear();
    way_index_.clear();
    relation_index_.clear();
    build(nodes, node_index_, "node");
    build(ways, way_index_, "way");
    build(relations, relation_index_, "relation");
  }
  const OsmNode* node(std::int64_t id) const { return lookup(nodes, node_index_, id); }
  const OsmWay* way(std::int64_t id) const { return lookup(ways, way_index_, id); }
  const OsmRelation* relation(std::int64_t id) const { return lookup(relations, relation_index_, id); }

private:
  template <class T>
  void build(const std::vector<T>& items, std::unordered_map<std::int64_t, std::size_t>& idx, const char* what) {
    idx.reserve(items.size());
    for (std::size_t i = 0; i < items.size(); ++i)
      if (!idx.emplace(items[i].id, i).second)
        dyngraph::detail::throw_input_error(file, InputError::Location::at_line(items[i].line),
                                            {what, " ", items[i].id}, {"duplicate ", what, " id"});
  }
  template <class T>
  static const T* lookup(const std::vector<T>& items, const std::unordered_map<std::int64_t, std::size_t>& idx,
                         std::int64_t id) {
    auto it = idx.find(id);
    return it == idx.end() ? nullptr : &items[it->second];
  }
  std::unordered_map<std::int64_t, std::size_t> node_index_, way_index_, relation_index_;
};

namespace detail {
/// Maps byte offsets of a buffer to 1-based line numbers.
class LineIndex {
public:
  explicit LineIndex(std::string_view text) {
    for (std::size_t i = 0; i < text.size(); ++i)
      if (text[i] == '\n') newlines_.push_back(i);
  }
  std::uint64_t line_of(std::ptrdiff_t offset) const {
    if (offset < 0) return 0;
    return static_cast<std::uint64_t>(std::lower_bound(newlines_.begin(), newlines_.end(),
                                                       static_cast<std::size_t>(offset)) - newlines_.begin()) + 1;
  }

private:
  std::vector<std::size_t> newlines_;
};

#if DYNGRAPH_FUNCTION_BODIES
/// The element an attribute belongs to, for error messages ("node", "way 10", "way 10 nd", ...; no id while the
/// id itself is parsed): the checks pass these parts, and the text is built only when a message is.
struct OsmElement {
  const char* kind;
  std::optional<std::int64_t> id;
  const char* child = nullptr;
};

[[noreturn, gnu::cold, gnu::noinline]] inline void throw_osm_error(const std::string& file, std::uint64_t line,
                                                                   const OsmElement& el, const char* attr,
                                                                   std::initializer_list<dyngraph::detail::MessagePiece> problem) {
  std::string field = el.kind;
  if (el.id) field += " " + std::to_string(*el.id);
  if (el.child) field += std::string(" ") + el.child;
  if (attr) field += std::string(" ") + attr;
  throw InputError(file, InputError::Location::at_line(line), std::move(field), dyngraph::detail::message(problem));
}

template <class T>
T parse_osm_number(const pugi::xml_node& node, const char* attr, const std::string& file, std::uint64_t line,
                   const OsmElement& el) {
  const pugi::xml_attribute a = node.attribute(attr);
  if (!a) throw_osm_error(file, line, el, attr, {"missing attribute"});
  const std::string_view s = a.value();
  T v{};
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (s.empty() || ec != std::errc() || end != s.data() + s.size())
    throw_osm_error(file, line, el, attr, {"'", s, "' is not a valid number"});
  if constexpr (std::is_floating_point_v<T>)
    if (!std::isfinite(v)) throw_osm_error(file, line, el, attr, {"'", s, "' is not finite"});
  return v;
}

/// Appends the tag (k, v). The reader and the writers add tags through this one call, so that a file including
/// them instantiates one OsmTags::emplace_back rather than one per pair of argument types.
inline void add_osm_tag(OsmTags& tags, const char* k, const char* v) { tags.emplace_back(k, v); }

inline OsmTags parse_osm_tags(const pugi::xml_node& node, const std::string& file, const LineIndex& lines,
                              const OsmElement& el) {
  OsmTags tags;
  for (pugi::xml_node t : node.children("tag")) {
    const pugi::xml_attribute k = t.attribute("k"), v = t.attribute("v");
    if (!k || !v)
      throw_osm_error(file, lines.line_of(t.offset_debug()), {el.kind, el.id, "tag"}, nullptr,
                      {"a tag needs attributes k and v"});
    add_osm_tag(tags, k.value(), v.value());
  }
  return tags;
}
#endif

inline void append_osm_tags(std::string& out, const OsmTags& tags) {
  for (const auto& [k, v] : tags) {
    out += "    <tag k=\"";
    append_xml_escaped(out, k);
    out += "\" v=\"";
    append_xml_escaped(out, v);
    out += "\" />\n";
  }
}
}  // namespace detail

/// Parses OSM XML held in memory; `file` names it in errors. Throws InputError naming file, line and element
/// (e.g. "way 10 nd") for: malformed XML, a root other than <osm>, missing or malformed id/lat/lon/ref
/// attributes, latitudes outside [-90, 90] or longitudes outside [-180, 180], duplicate ids, a way that
/// references a missing node, and a relation member (node, way or relation) that does not exist.
DYNGRAPH_DECL OsmDocument parse_osm(std::string_view xml, std::string file)
#if DYNGRAPH_FUNCTION_BODIES
{
  OsmDocument doc;
  doc.file = std::move(file);
  const detail::LineIndex lines(xml);
  pugi::xml_document x;
  const pugi::xml_parse_result res = x.load_buffer(xml.data(), xml.size(), pugi::parse_default, pugi::encoding_utf8);
  if (!res)
    throw InputError(doc.file, InputError::Location::at_line(lines.line_of(res.offset)), "xml", res.description());
  const pugi::xml_node root = x.child("osm");
  if (!root) throw InputError(doc.file, InputError::Location::at_line(1), "osm", "the root element must be <osm>");
  auto line_of = [&](const pugi::xml_node& n) { return lines.line_of(n.offset_debug()); };
  for (pugi::xml_node el : root.children()) {
    const std::string_view name = el.name();
    const std::uint64_t line = line_of(el);
    if (name == "node") {
      OsmNode& n = doc.nodes.emplace_back();
      n.line = line;
      n.id = detail::parse_osm_number<std::int64_t>(el, "id", doc.file, line, {"node", std::nullopt});
      const detail::OsmElement what{"node", n.id};
      n.lat = detail::parse_osm_number<double>(el, "lat", doc.file, line, what);
      n.lon = detail::parse_osm_number<double>(el, "lon", doc.file, line, what);
      if (std::abs(n.lat) > 90.0) detail::throw_osm_error(doc.file, line, what, "lat", {"outside [-90, 90] degrees"});
      if (std::abs(n.lon) > 180.0)
        detail::throw_osm_error(doc.file, line, what, "lon", {"outside [-180, 180] degrees"});
      n.tags = detail::parse_osm_tags(el, doc.file, lines, what);
    } else if (name == "way") {
      OsmWay& w = doc.ways.emplace_back();
      w.line = line;
      w.id = detail::parse_osm_number<std::int64_t>(el, "id", doc.file, line, {"way", std::nullopt});
      for (pugi::xml_node nd : el.children("nd"))
        w.node_refs.push_back(
            detail::parse_osm_number<std::int64_t>(nd, "ref", doc.file, line_of(nd), {"way", w.id, "nd"}));
      w.tags = detail::parse_osm_tags(el, doc.file, lines, {"way", w.id});
    } else if (name == "relation") {
      OsmRelation& r = doc.relations.emplace_back();
      r.line = line;
      r.id = detail::parse_osm_number<std::int64_t>(el, "id", doc.file, line, {"relation", std::nullopt});
      const detail::OsmElement what{"relation", r.id, "member"};
      for (pugi::xml_node m : el.children("member")) {
        OsmMember& mem = r.members.emplace_back();
        mem.type = m.attribute("type").value();
        mem.role = m.attribute("role").value();
        mem.ref = detail::parse_osm_number<std::int64_t>(m, "ref", doc.file, line_of(m), what);
        if (mem.type != "node" && mem.type != "way" && mem.type != "relation")
          detail::throw_osm_error(doc.file, line_of(m), what, nullptr,
                                  {"type '", mem.type, "', expected node, way or relation"});
      }
      r.tags = detail::parse_osm_tags(el, doc.file, lines, {"relation", r.id});
    }
  }
  doc.index();
  for (const OsmWay& w : doc.ways)
    for (std::int64_t ref : w.node_refs)
      if (!doc.node(ref))
        dyngraph::detail::throw_input_error(doc.file, InputError::Location::at_line(w.line), {"way ", w.id, " nd"},
                                            {"references node ", ref, ", which does not exist"});
  for (const OsmRelation& r : doc.relations)
    for (const OsmMember& m : r.members) {
      const bool found = m.type == "node" ? doc.node(m.ref) != nullptr
                         : m.type == "way" ? doc.way(m.ref) != nullptr
                                           : doc.relation(m.ref) != nullptr;
      if (!found)
        dyngraph::detail::throw_input_error(
            doc.file, InputError::Location::at_line(r.line), {"relation ", r.id, " member"},
            {"references ", m.type, " ", m.ref, " (role '", m.role, "'), which does not exist"});
    }
  return doc;
}
#else
;
#endif

/// Formats a document as OSM XML 0.6: nodes, then ways, then relations, in vector order. Latitudes and
/// longitudes are written with `decimals` digits after the point (default 12, about 0.1 micrometre), so a
/// coordinate that went through a projection round trip prints identically again.
DYNGRAPH_DECL std::string format_osm(const OsmDocument& doc, int decimals = 12)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string out = "<?xml version=\"1.0\"?>\n<osm version=\"0.6\" generator=\"dyngraph\">\n";
  auto number = [&](double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, decimals);
    out.append(buf, r.ptr);
  };
  for (const OsmNode& n : doc.nodes) {
    out += "  <node id=\"" + std::to_string(n.id) + "\" visible=\"true\" version=\"1\" lat=\"";
    number(n.lat);
    out += "\" lon=\"";
    number(n.lon);
    if (n.tags.empty()) {
      out += "\" />\n";
      continue;
    }
    out += "\">\n";
    detail::append_osm_tags(out, n.tags);
    out += "  </node>\n";
  }
  for (const OsmWay& w : doc.ways) {
    out += "  <way id=\"" + std::to_string(w.id) + "\" visible=\"true\" version=\"1\">\n";
    for (std::int64_t ref : w.node_refs) out += "    <nd ref=\"" + std::to_string(ref) + "\" />\n";
    detail::append_osm_tags(out, w.tags);
    out += "  </way>\n";
  }
  for (const OsmRelation& r : doc.relations) {
    out += "  <relation id=\"" + std::to_string(r.id) + "\" visible=\"true\" version=\"1\">\n";
    for (const OsmMember& m : r.members) {
      out += "    <member type=\"" + m.type + "\" ref=\"" + std::to_string(m.ref) + "\" role=\"";
      append_xml_escaped(out, m.role);
      out += "\" />\n";
    }
    detail::append_osm_tags(out, r.tags);
    out += "  </relation>\n";
  }
  out += "</osm>\n";
  return out;
}
#else
;
#endif

}  // namespace dyngraph::forecast::interaction
