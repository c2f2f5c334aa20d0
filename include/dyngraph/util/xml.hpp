#pragma once
/// \file
/// Escaping text for XML attribute values and character data (used by the OSM and SVG writers).

#include <string>
#include <string_view>

namespace dyngraph {

/// Appends `s` to `out` with &, <, > and " replaced by their entities.
inline void append_xml_escaped(std::string& out, std::string_view s) {
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
}

}  // namespace dyngraph
