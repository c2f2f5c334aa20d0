# End-to-end tests of the progd command line: predict / metrics / plot on a hand-written challenge CSV
# (submission/data/TestMerge_val.csv), help and bad arguments, and eval / predict / plot with a run folder.
# A separate executable, so test_submission does not need progd built.
file(GLOB submission_cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/submission/cli/*.cpp)
dyngraph_progd_cli_test(submission_cli ${submission_cli_sources})
