# End-to-end test of the progd predict / metrics / plot commands on a hand-written challenge CSV
# (submission/data/TestMerge_val.csv).
dyngraph_progd_cli_test(submission_cli ${CMAKE_CURRENT_SOURCE_DIR}/submission/cli/test_cli.cpp)
