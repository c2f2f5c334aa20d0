#pragma once
/// \file
/// One Argoverse 2 scenario directory (`<split>/<id>/scenario_<id>.parquet` + `log_map_archive_<id>.json`)
/// as a Scenario with its map attached.

#include <filesystem>
#include <memory>

#include "dyngraph/forecast/av2/scenario_parquet.hpp"
#include "dyngraph/forecast/av2/static_map.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/util/compiled_functions.hpp"

namespace dyngraph::forecast::av2 {

/// Reads the scenario and the map of directory `dir` (named by the scenario id). Throws InputError as
/// read_scenario and read_map do, or if the two files disagree on the scenario id. Fills `stats` if given.
DYNGRAPH_DECL Scenario read_scenario_directory(const std::filesystem::path& dir, MapStats* stats = nullptr)
#if DYNGRAPH_FUNCTION_BODIES
{
  const std::filesystem::path base = dir.has_filename() ? dir : dir.parent_path();  // "a/b/" names b too
  const std::string id = base.filename().string();
  Scenario s = read_scenario(base / ("scenario_" + id + ".parquet"));
  if (s.id != id)
    throw InputError((base / ("scenario_" + id + ".parquet")).string(), InputError::Location::none(), "scenario_id",
                     "'" + s.id + "' differs from the directory name '" + id + "'");
  s.map = std::make_shared<const LaneMap>(read_map(base / ("log_map_archive_" + id + ".json"), stats));
  return s;
}
#else
;
#endif

}  // namespace dyngraph::forecast::av2
