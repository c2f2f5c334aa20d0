# The ProgD reference headers (progd/*.hpp); to be replaced by linking the dyngraph::progd target.
target_include_directories(test_progd PRIVATE ${PROJECT_SOURCE_DIR}/progd_reference/include)
