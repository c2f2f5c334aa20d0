// The paths of test_support.hpp, from the build's definitions (tests/CMakeLists.txt).
#include "test_support.hpp"

namespace dyngraph::testing {

std::filesystem::path data_dir() { return std::filesystem::path(DYNGRAPH_DATA_DIR); }
std::filesystem::path test_source_dir() { return std::filesystem::path(DYNGRAPH_TEST_SOURCE_DIR); }

}  // namespace dyngraph::testing
