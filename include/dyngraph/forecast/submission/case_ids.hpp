#pragma once
/// \file
/// Canonical spelling of case and track ids when matching submissions to ground truth: writers such as FJMP's
/// emit integer ids as floats ("12.0"), readers keep ids as strings ("12").

#include "dyngraph/util/compiled_functions.hpp"
#include <charconv>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

namespace dyngraph::forecast {

/// "12.0" and "12" give "12"; anything that is not an integer written in decimal is returned unchanged.
DYNGRAPH_DECL std::string canonical_id(std::string_view id)
#if DYNGRAPH_FUNCTION_BODIES
{
  std::string_view digits = id;
  if (const auto dot = id.find('.'); dot != std::string_view::npos) {
    const std::string_view frac = id.substr(dot + 1);
    if (frac.empty() || frac.find_first_not_of('0') != std::string_view::npos) return std::string(id);
    digits = id.substr(0, dot);
  }
  std::int64_t v = 0;
  const auto [end, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
  if (digits.empty() || ec != std::errc() || end != digits.data() + digits.size()) return std::string(id);
  return std::to_string(v);
}
#else
;
#endif

/// Remembers the first spelling of each canonical id, to catch two spellings of one id ("1" and "1.0") that
/// would otherwise silently become two cases or tracks, or overwrite each other when matched.
class IdSpellings {
public:
  /// The earlier spelling that names the same id as `id` but differs from it, or nullopt (new id, or the same
  /// spelling again).
  std::optional<std::string> conflict(std::string_view id) {
    const auto [it, inserted] = first_.try_emplace(canonical_id(id), id);
    if (inserted || it->second == id) return std::nullopt;
    return it->second;
  }

private:
  std::unordered_map<std::string, std::string> first_;
};

}  // namespace dyngraph::forecast
