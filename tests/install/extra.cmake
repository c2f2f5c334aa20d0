# Installs dyngraph into a scratch prefix, builds examples/consumer against it with find_package, runs it. The
# consumers are built with the suite's build type and flags, so under ./dev sanitize they run sanitized too. There
# the header-only ProgD consumer is left out: its one file took 200+ CPU s to compile with the sanitizers, and the
# same model code runs sanitized in the ProgD suites (through dyngraph::progd_compiled).
string(TOUPPER "${CMAKE_BUILD_TYPE}" consumer_config)
set(consumer_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${consumer_config}}")
set(consumer_with_progd ON)
if(DYNGRAPH_SANITIZE)
  list(JOIN DYNGRAPH_SANITIZER_FLAGS " " sanitizer_flags)
  string(APPEND consumer_flags " ${sanitizer_flags} -fno-omit-frame-pointer")
  set(consumer_with_progd OFF)
endif()
add_test(NAME install_and_consume
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DBUILD_DIR=${PROJECT_BINARY_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_and_consume
    -DGENERATOR=${CMAKE_GENERATOR}
    -DCONSUMER_BUILD_TYPE=${CMAKE_BUILD_TYPE}
    "-DCONSUMER_CXX_FLAGS=${consumer_flags}"
    -DCONSUMER_WITH_PROGD=${consumer_with_progd}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/consume.cmake)
# The README's install-only path: configured without the project's programs, installed with no build (configuring
# only, a few seconds).
add_test(NAME install_without_build
  COMMAND ${CMAKE_COMMAND}
    -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_without_build
    -DGENERATOR=${CMAKE_GENERATOR}
    -P ${CMAKE_CURRENT_SOURCE_DIR}/install/install_without_build.cmake)
