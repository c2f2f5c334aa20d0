# The `progd` command line (the model itself is the header-only target dyngraph::progd, defined at the top level
# so that it is installed with the package; the command links its compiled float instantiations,
# dyngraph::progd_compiled). Options are parsed with CLI11 (Debian libcli11-dev, header-only);
# only the command needs it, not the installed targets.
# cli/cmd_*.cpp each define one subcommand and register it (see cli/command.hpp), so adding a subcommand means
# adding one file. With DYNGRAPH_UNITY_BUILD the files are compiled as one translation unit
# (cmake/dyngraphUnityBuild.cmake; docs/performance.md, "Build cost").
find_package(CLI11 2.1 CONFIG REQUIRED)
file(GLOB progd_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(progd)
dyngraph_target_sources(progd ${CMAKE_CURRENT_SOURCE_DIR} ${progd_cli_sources})
target_include_directories(progd PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(progd PRIVATE PROGD_VERSION="${PROJECT_VERSION}")
target_link_libraries(progd PRIVATE dyngraph::progd_compiled CLI11::CLI11 dyngraph_warnings)

# Under mpirun, progd train shares every batch between the ranks (dyngraph::mpi; docs/training.md).
if(DYNGRAPH_MPI)
  target_link_libraries(progd PRIVATE dyngraph::mpi)
  target_compile_definitions(progd PRIVATE PROGD_WITH_MPI)
endif()
