#pragma once
// The cases of a data set (--data, --format) in the groups their submission is written in: INTERACTION, one group
// per scenario (location), written as <location>_sub.csv; Argoverse 2, one group holding every scenario, written
// as av2_predictions.json.
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "cli/args.hpp"
#include "dyngraph/forecast/dataset_loader.hpp"
#include "dyngraph/forecast/submission.hpp"

namespace progd::cli {

struct CaseGroup {
  std::string location;  ///< INTERACTION scenario name; empty for AV2
  std::vector<dyngraph::forecast::Scenario> cases;
};

/// Declares --format on `args`.
inline void declare_format_option(Args& args) { args.choice("format", "data set format", {"interaction", "av2"}, "interaction"); }

inline dyngraph::forecast::DatasetFormat format_of(const Args& args) {
  return args.get("format") == "av2" ? dyngraph::forecast::DatasetFormat::av2 : dyngraph::forecast::DatasetFormat::interaction;
}

/// Reads `data` (INTERACTION: a challenge CSV or a directory of them; AV2: as read_av2_scenarios). With
/// `with_maps`, each INTERACTION location gets maps/<location>.osm found by find_lanelet2_map (read once per
/// location); a location without one is reported on stderr and its cases have no lanes. AV2 scenario
/// directories always bring their log maps.
inline std::vector<CaseGroup> read_case_groups(const std::filesystem::path& data, dyngraph::forecast::DatasetFormat format,
                                               bool with_maps) {
  using namespace dyngraph::forecast;
  std::vector<CaseGroup> groups;
  if (format == DatasetFormat::av2) {
    groups.push_back({"", read_av2_scenarios(data)});
    return groups;
  }
  for (auto& [location, cases] : read_challenge_cases(data)) {
    if (with_maps) {
      std::shared_ptr<const LaneMap> map;
      if (const auto file = find_lanelet2_map(data, location))
        map = std::make_shared<const LaneMap>(interaction::read_lanelet2_osm(*file));
      else
        std::cerr << "progd: no lanelet2 map maps/" << location << ".osm beside " << data.string()
                  << " or in an ancestor directory: its cases have no lanes\n";
      for (Scenario& s : cases) s.map = map;
    }
    groups.push_back({location, std::move(cases)});
  }
  return groups;
}

/// The submission file of a group in output directory `out`.
inline std::filesystem::path submission_file(const std::filesystem::path& out, const CaseGroup& group,
                                             dyngraph::forecast::DatasetFormat format) {
  return out / (format == dyngraph::forecast::DatasetFormat::av2
                    ? std::string("av2_predictions.json")
                    : dyngraph::forecast::interaction_submission_file_name(group.location));
}

}  // namespace progd::cli
