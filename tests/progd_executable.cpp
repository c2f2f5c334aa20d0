// progd_executable() of test_support.hpp, from the build's definition (dyngraph_progd_cli_test).
#include "test_support.hpp"

namespace dyngraph::testing {

const char* progd_executable() { return PROGD_EXECUTABLE; }

}  // namespace dyngraph::testing
