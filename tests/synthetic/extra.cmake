# End-to-end test of `progd generate` and `progd inspect`: generate into a scratch directory, inspect it, check
# the counts.
dyngraph_progd_cli_test(synthetic_cli ${CMAKE_CURRENT_SOURCE_DIR}/synthetic/cli/test_cli.cpp)
