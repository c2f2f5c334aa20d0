# End-to-end tests of the progd command line: predict / metrics / plot on a hand-written challenge CSV
# (submission/data/TestMerge_val.csv), help and bad arguments, and eval / predict / plot with a run folder.
# A separate executable, so test_submission does not need progd built.
if(DYNGRAPH_BUILD_PROGD)
  file(GLOB submission_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/submission/cli/*.cpp)
  add_executable(test_submission_cli ${submission_cli_sources})
  target_link_libraries(test_submission_cli PRIVATE dyngraph_test_main dyngraph::progd)
  target_compile_definitions(test_submission_cli PRIVATE PROGD_EXECUTABLE="$<TARGET_FILE:progd>")
  add_dependencies(test_submission_cli progd)
  add_test(NAME submission_cli COMMAND test_submission_cli)
endif()
