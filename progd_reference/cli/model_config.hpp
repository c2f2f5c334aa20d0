#pragma once
// The --config argument shared by the commands that build a ProgD model: a preset name or a JSON config file.
#include <filesystem>
#include <string>

#include "dyngraph/forecast/csv.hpp"
#include "progd/config.hpp"

namespace progd::cli {

/// A preset (interaction, av2, small) or, if `argument` names a regular file, the config it holds
/// (docs/progd.md). Throws dyngraph::Error on an unknown preset and InputError on a bad file.
inline Config config_argument(const std::string& argument) {
  const std::filesystem::path path = argument;
  return std::filesystem::is_regular_file(path)
             ? config_from_json_text(dyngraph::forecast::read_text_file(path), path.string())
             : preset(argument);
}

}  // namespace progd::cli
