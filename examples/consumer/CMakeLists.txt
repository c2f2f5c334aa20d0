# A separate project that uses an installed dyngraph, exactly as a user's project would.
#   cmake -S examples/consumer -B build-consumer -DCMAKE_PREFIX_PATH=/where/dyngraph/is/installed
cmake_minimum_required(VERSION 3.22)
project(dyngraph_consumer LANGUAGES CXX)
find_package(dyngraph 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dyngraph::dyngraph)
