# A separate project that uses dyngraph exactly as a user's project would, in either of two ways:
#   installed:        cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/where/dyngraph/is/installed
#   as a subproject:  cmake -S examples/consumer -B build-consumer -DDYNGRAPH_SOURCE_DIR=/path/to/dyngraph
cmake_minimum_required(VERSION 3.22)
project(dyngraph_consumer LANGUAGES CXX)
if(DYNGRAPH_SOURCE_DIR)
  add_subdirectory(${DYNGRAPH_SOURCE_DIR} dyngraph)
else()
  find_package(dyngraph 0.1 CONFIG REQUIRED)
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dyngraph::dyngraph)
# The ProgD model as another forecasting project would use it (compiles the whole network: a minute on 2 cores).
option(CONSUMER_WITH_PROGD "Also build the ProgD consumer" ON)
if(CONSUMER_WITH_PROGD)
  add_executable(consumer_progd progd_main.cpp)
  target_link_libraries(consumer_progd PRIVATE dyngraph::progd)
endif()
