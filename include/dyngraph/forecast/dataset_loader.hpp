#pragma once
/// \file
/// Loading a data set as Scenarios with their maps attached, for training and prediction.
///  - INTERACTION: a CSV file or a directory searched recursively for *.csv, in path order. Files named
///    `vehicle_tracks_NNN.csv` / `pedestrian_tracks_NNN.csv` are raw recordings: the two files of one NNN in
///    one directory are cut together into 4 s cases (interaction::cut_into_cases, stride 40 frames), location =
///    the directory name, case ids `NNN_1`, `NNN_2`, ... (unique across the recordings of a location). Every
///    other *.csv is a challenge CSV (read_challenge_csv). The map of a location is `maps/<location>.osm` in
///    the CSV's directory or the nearest ancestor that has one (find_lanelet2_map): the layout of the
///    INTERACTION release (`maps/` beside `recorded_trackfiles/`, `train/`, `val/`) and of `progd generate`.
///    Each map file is read once and shared by all its cases.
///  - AV2: a scenario directory (`<id>/scenario_<id>.parquet` + `log_map_archive_<id>.json`), a directory of
///    them, or the parquet file of one (read_av2_scenarios, whose directories attach their log maps).
/// Bad files: by default the first unreadable file throws. Given a `skipped` list, a data file (a CSV, an AV2
/// scenario directory, or the map of a location) that throws InputError is left out instead, its cases with it,
/// and the error (file, line, what was expected) is appended to the list.
/// Pure functions over the files (thread safe if nobody writes the files meanwhile).

#include <algorithm>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "dyngraph/forecast/interaction/challenge_csv.hpp"
#include "dyngraph/forecast/interaction/lanelet2_map.hpp"
#include "dyngraph/forecast/interaction/track_file.hpp"
#include "dyngraph/forecast/lane_map.hpp"
#include "dyngraph/forecast/scenario.hpp"
#include "dyngraph/forecast/submission/av2_evaluation.hpp"
#include "dyngraph/util/compiled_functions.hpp"
#include "dyngraph/util/error.hpp"

namespace dyngraph::forecast {

/// Which data set layout load_scenarios reads.
enum class DatasetFormat { interaction, av2 };

/// The lanelet2 map of INTERACTION `location` for data at `data` (a CSV file or a directory): the first
/// existing `D/maps/<location>.osm`, for D = the data's directory, then each of its ancestors up to the root.
/// nullopt if there is none.
DYNGRAPH_DECL std::optional<std::filesystem::path> find_lanelet2_map(const std::filesystem::path& data,
                                                              const std::string& location)
#if DYNGRAPH_FUNCTION_BODIES
{
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path dir = fs::absolute(fs::is_directory(data, ec) ? data : data.parent_path()).lexically_normal();
  while (true) {
    const fs::path candidate = dir / "maps" / (location + ".osm");
    if (fs::is_regular_file(candidate, ec)) return candidate;
    if (!dir.has_relative_path()) return std::nullopt;  // the root
    dir = dir.parent_path();
  }
}
#else
;
#endif

namespace detail {

/// "NNN" if `file` is named vehicle_tracks_NNN.csv or pedestrian_tracks_NNN.csv (a raw recording), else empty.
inline std::string recording_number(const std::filesystem::path& file) {
  const std::string name = file.filename().string();
  for (const std::string prefix : {"vehicle_tracks_", "pedestrian_tracks_"}) {
    if (name.size() <= prefix.size() + 4 || name.compare(0, prefix.size(), prefix) != 0 ||
        name.compare(name.size() - 4, 4, ".csv") != 0)
      continue;
    const std::string number = name.substr(prefix.size(), name.size() - prefix.size() - 4);
    if (number.find_first_not_of("0123456789") == std::string::npos) return number;
  }
  return {};
}

/// The cases of the recordings among `files`, vehicle and pedestrian files of one (directory, NNN) together.
inline std::vector<std::pair<std::filesystem::path, std::vector<Scenario>>> read_recordings(
    const std::vector<std::filesystem::path>& files, std::vector<InputError>* skipped) {
  std::map<std::pair<std::filesystem::path, std::string>, std::vector<std::filesystem::path>> groups;
  for (const auto& f : files) groups[{f.parent_path(), recording_number(f)}].push_back(f);
  std::vector<std::pair<std::filesystem::path, std::vector<Scenario>>> out;
  for (const auto& [key, group] : groups) {
    std::vector<interaction::RecordedTrack> tracks;
    try {
      for (const auto& f : group) {
        std::vector<interaction::RecordedTrack> more = interaction::read_track_file(f);
        tracks.insert(tracks.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
      }
    } catch (const InputError& e) {
      if (skipped == nullptr) throw;
      skipped->push_back(e);
      continue;
    }
    interaction::CaseCutOptions cut;
    cut.location = key.first.filename().string();
    std::vector<Scenario> cases = interaction::cut_into_cases(tracks, cut);
    for (Scenario& s : cases) s.id = key.second + "_" + s.id;
    out.emplace_back(group.front(), std::move(cases));
  }
  return out;
}

/// INTERACTION: every CSV under `data` with its cases, maps attached (see the file comment).
inline std::vector<Scenario> load_interaction_scenarios(const std::filesystem::path& data,
                                                        std::vector<InputError>* skipped) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::vector<fs::path> challenge, recordings;
  auto add = [&](const fs::path& f) { (recording_number(f).empty() ? challenge : recordings).push_back(f); };
  if (fs::is_regular_file(data, ec)) {
    add(data);
  } else if (fs::is_directory(data, ec)) {
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(data))
      if (e.is_regular_file() && e.path().extension() == ".csv") add(e.path());
  } else {
    throw Error(data.string() + ": no such file or directory");
  }
  if (challenge.empty() && recordings.empty()) throw Error(data.string() + ": no *.csv file found below this directory");
  std::sort(challenge.begin(), challenge.end());
  std::sort(recordings.begin(), recordings.end());
  std::vector<std::pair<fs::path, std::vector<Scenario>>> parts;
  for (const fs::path& f : challenge) {
    try {
      parts.emplace_back(f, interaction::read_challenge_csv(f).cases);
    } catch (const InputError& e) {
      if (skipped == nullptr) throw;
      skipped->push_back(e);
    }
  }
  for (auto& part : read_recordings(recordings, skipped)) parts.push_back(std::move(part));
  std::map<fs::path, std::shared_ptr<const LaneMap>> maps;  // by map file: each read once; null: unreadable
  std::vector<Scenario> out;
  for (auto& [file, cases] : parts)
    for (Scenario& s : cases) {
      const std::optional<fs::path> map_file = find_lanelet2_map(file, s.location);
      if (!map_file)
        throw InputError(file.string(), InputError::Location::none(), "map",
                         "no lanelet2 map for location '" + s.location + "': looked for maps/" + s.location +
                             ".osm in " + fs::absolute(file.parent_path()).lexically_normal().string() +
                             " and each of its ancestors");
      auto [it, inserted] = maps.try_emplace(*map_file);
      if (inserted) {
        try {
          it->second = std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(*map_file));
        } catch (const InputError& e) {
          if (skipped == nullptr) throw;
          skipped->push_back(e);
        }
      }
      if (it->second == nullptr) continue;  // its map was unreadable (recorded once)
      s.map = it->second;
      out.push_back(std::move(s));
    }
  return out;
}

/// AV2: read_av2_scenarios, except that a parquet file outside its scenario directory (no map) is an error.
inline std::vector<Scenario> load_av2_scenarios(const std::filesystem::path& data, std::vector<InputError>* skipped) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::is_regular_file(data, ec)) {
    const fs::path dir = fs::absolute(data).parent_path();
    const std::string id = dir.filename().string();
    if (!is_av2_scenario_directory(dir) || data.filename() != "scenario_" + id + ".parquet")
      throw InputError(data.string(), InputError::Location::none(), "map",
                       "no log map: expected the file as <id>/scenario_<id>.parquet beside <id>/log_map_archive_<id>.json");
    return {av2::read_scenario_directory(dir)};
  }
  if (skipped == nullptr || !fs::is_directory(data, ec) || is_av2_scenario_directory(data)) return read_av2_scenarios(data);
  std::vector<fs::path> dirs;
  for (const fs::directory_entry& e : fs::directory_iterator(data))
    if (e.is_directory() && is_av2_scenario_directory(e.path())) dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  std::vector<Scenario> out;
  for (const fs::path& d : dirs) {
    try {
      out.push_back(av2::read_scenario_directory(d));
    } catch (const InputError& e) {
      skipped->push_back(e);
    }
  }
  if (dirs.empty()) return read_av2_scenarios(data);  // its error for a folder without scenarios
  return out;
}

}  // namespace detail

/// Every scenario of the data set at `data`, maps attached (see the file comment), in path order. Throws
/// InputError naming the file for unreadable data and, for a missing INTERACTION map, naming the CSV and the
/// place looked for; dyngraph::Error if `data` does not exist or holds no data file. With `skipped`, bad data
/// files are left out and listed there instead (see the file comment).
inline std::vector<Scenario> load_scenarios(const std::filesystem::path& data, DatasetFormat format,
                                            std::vector<InputError>* skipped = nullptr) {
  return format == DatasetFormat::interaction ? detail::load_interaction_scenarios(data, skipped)
                                              : detail::load_av2_scenarios(data, skipped);
}

}  // namespace dyngraph::forecast
