# The ProgD suite includes the model's headers through its target, as a consumer would.
target_link_libraries(test_progd PRIVATE dyngraph::progd)

