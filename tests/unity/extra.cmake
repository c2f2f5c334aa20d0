# Unity builds (DYNGRAPH_UNITY_BUILD, cmake/dyngraphUnityBuild.cmake): no two files of one unity-built program (the
# test programs and the progd command) define a function of the same name in the same scope (they would meet in one
# translation unit and overload each other).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME unity_distinct_helper_names
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/unity/check_unity_names.py
    --program ${PROJECT_SOURCE_DIR}/progd_reference/cli ${CMAKE_CURRENT_SOURCE_DIR})
# The check's own cases: clashes it must report, the same names in different namespaces it must not.
add_test(NAME unity_check_names_cases
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/unity/test_check_unity_names.py)
