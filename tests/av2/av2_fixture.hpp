#pragma once
// The real Argoverse 2 scenario the av2 tests read: a folder of the data set's layout under the data directory.
#include <filesystem>
#include <string>

#include "test_support.hpp"

namespace av2_test {

inline const std::string scenario_id = "0a1e6f0a-1817-4a98-b02e-db8c9327d151";

/// The scenario's folder: scenario_<id>.parquet and log_map_archive_<id>.json.
inline std::filesystem::path fixture_dir() {
  return dyngraph::testing::data_dir() / "av2/forecasting_scenarios" / scenario_id;
}

}  // namespace av2_test
