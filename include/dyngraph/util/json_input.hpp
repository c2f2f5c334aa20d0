#pragma once
/// \file
/// Parsing a JSON document that came from a file: every nlohmann failure (syntax errors with their byte
/// offset, number overflow such as 1e309, invalid UTF-8, a duplicate key) becomes an InputError naming the file.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph {

/// Parses `text` (the bytes of `file` from byte `byte_base` on). Throws InputError (`field`, "invalid JSON: ..."
/// and the byte offset of a syntax error where nlohmann knows it) on any parse failure, and on a key that
/// appears twice in one object (nlohmann would keep the last silently; the JSON standard leaves it undefined).
DYNGRAPH_DECL nlohmann::json parse_json_input(std::string_view text, const std::string& file, std::uint64_t byte_base = 0,
                                              const std::string& field = "json")
#if DYNGRAPH_FUNCTION_BODIES
{
  std::vector<std::unordered_set<std::string>> keys_of_open_objects;
  auto check_keys = [&](int /*depth*/, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::object_start) keys_of_open_objects.emplace_back();
    if (event == Event::object_end) keys_of_open_objects.pop_back();
    if (event == Event::key && !keys_of_open_objects.back().insert(parsed.get<std::string>()).second)
      throw InputError(file, InputError::Location::none(), field,
                       "invalid JSON: key '" + parsed.get<std::string>() + "' appears twice in one object");
    return true;
  };
  try {
    return nlohmann::json::parse(text.begin(), text.end(), check_keys);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(file, InputError::Location::at_byte(byte_base + (e.byte > 0 ? e.byte - 1 : 0)), field,
                     std::string("invalid JSON: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file, InputError::Location::none(), field, std::string("invalid JSON: ") + e.what());
  }
}
#else
;
#endif

}  // namespace dyngraph
