# Compile-time schema checks: a typo in a node type or relation must fail to compile with a readable message.
get_target_property(_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
add_test(NAME core_schema_typos_fail_to_compile
  COMMAND ${CMAKE_COMMAND}
    -DCXX=${CMAKE_CXX_COMPILER}
    -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/core/compile_fail/schema_typos.cpp
    "-DINCLUDES=${PROJECT_SOURCE_DIR}/include;${_eigen_includes}"
    -P ${CMAKE_CURRENT_SOURCE_DIR}/core/compile_fail/expect_compile_errors.cmake)
