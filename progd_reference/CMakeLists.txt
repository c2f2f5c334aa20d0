# The `progd` command line (the model itself is the header-only target dyngraph::progd, defined at the top level
# so that it is installed with the package).
# cli/cmd_*.cpp each define one subcommand and register it (see cli/command.hpp), so adding a subcommand means
# adding one file.
file(GLOB progd_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(progd ${progd_cli_sources})
target_include_directories(progd PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(progd PRIVATE dyngraph::progd dyngraph_warnings)
