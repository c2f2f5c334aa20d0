// The paths of test_support.hpp, from the build's definitions (tests/CMakeLists.txt), and ScratchDir.
#include "test_support.hpp"

#include <random>
#include <system_error>

namespace dyngraph::testing {

std::filesystem::path data_dir() { return std::filesystem::path(DYNGRAPH_DATA_DIR); }
std::filesystem::path test_source_dir() { return std::filesystem::path(DYNGRAPH_TEST_SOURCE_DIR); }

ScratchDir::ScratchDir(const std::string& tag) {
  std::random_device rd;
  path_ = std::filesystem::temp_directory_path() / ("dyngraph-" + tag + "-" + std::to_string(rd()));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace dyngraph::testing
