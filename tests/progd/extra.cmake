# The ProgD suite includes the model's headers through its target, as a consumer would.
target_link_libraries(test_progd PRIVATE dyngraph::progd)

# progd train end to end (kill -9 and --resume).
dyngraph_progd_cli_test(progd_train_cli ${CMAKE_CURRENT_SOURCE_DIR}/progd/cli/test_train_cli.cpp)
