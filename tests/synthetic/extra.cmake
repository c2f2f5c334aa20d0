# End-to-end test of `progd generate` and `progd inspect`: generate into a scratch directory, inspect it, check
# the counts. A separate executable, so test_synthetic does not need progd built.
if(DYNGRAPH_BUILD_PROGD)
  add_executable(test_synthetic_cli ${CMAKE_CURRENT_SOURCE_DIR}/synthetic/cli/test_cli.cpp)
  target_link_libraries(test_synthetic_cli PRIVATE dyngraph_test_main)
  target_compile_definitions(test_synthetic_cli PRIVATE PROGD_EXECUTABLE="$<TARGET_FILE:progd>")
  add_dependencies(test_synthetic_cli progd)
  add_test(NAME synthetic_cli COMMAND test_synthetic_cli)
endif()
