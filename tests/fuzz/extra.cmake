# libFuzzer programs (DYNGRAPH_BUILD_FUZZERS, clang only; ./dev fuzz): fuzz_<target> for every reader of
# fuzz/fuzz_targets.hpp, and fuzz_write_seeds, which writes their seed corpora. They live in fuzz/targets/,
# outside this folder's glob: the folder's own *.cpp form the regression suite test_fuzz, built by every test
# build (gcc included), which replays fuzz/regressions/ through the same targets.
if(DYNGRAPH_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "DYNGRAPH_BUILD_FUZZERS needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_library(dyngraph_fuzz_support INTERFACE)
  target_link_libraries(dyngraph_fuzz_support INTERFACE dyngraph::forecast dyngraph_warnings)
  target_include_directories(dyngraph_fuzz_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})

  add_custom_target(dyngraph_fuzzers)
  add_executable(fuzz_write_seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/targets/write_seeds.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)  # where the seed files are
  target_link_libraries(fuzz_write_seeds PRIVATE dyngraph_fuzz_support)
  add_dependencies(dyngraph_fuzzers fuzz_write_seeds)
  # The readers are compiled once, with libFuzzer's coverage instrumentation; each program adds its name.
  add_library(dyngraph_fuzz_main OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/targets/fuzz_main.cpp)
  target_link_libraries(dyngraph_fuzz_main PRIVATE dyngraph_fuzz_support)
  target_compile_options(dyngraph_fuzz_main PRIVATE -fsanitize=fuzzer-no-link)
  foreach(target IN ITEMS challenge_csv track_csv submission_csv lanelet2_osm parquet av2_scenario av2_map
                          av2_predictions safetensors checkpoint)
    add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/targets/target_name.cpp
                                  $<TARGET_OBJECTS:dyngraph_fuzz_main>)
    target_link_libraries(fuzz_${target} PRIVATE dyngraph_fuzz_support)
    target_compile_definitions(fuzz_${target} PRIVATE DYNGRAPH_FUZZ_TARGET="${target}")
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
    add_dependencies(dyngraph_fuzzers fuzz_${target})
  endforeach()
endif()
