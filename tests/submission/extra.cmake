# End-to-end test of the progd predict / metrics / plot commands on a hand-written challenge CSV
# (submission/data/TestMerge_val.csv). A separate executable, so test_submission does not need progd built.
if(DYNGRAPH_BUILD_PROGD)
  add_executable(test_submission_cli ${CMAKE_CURRENT_SOURCE_DIR}/submission/cli/test_cli.cpp)
  target_link_libraries(test_submission_cli PRIVATE dyngraph_test_main)
  target_compile_definitions(test_submission_cli PRIVATE PROGD_EXECUTABLE="$<TARGET_FILE:progd>")
  add_dependencies(test_submission_cli progd)
  add_test(NAME submission_cli COMMAND test_submission_cli)
endif()
