# Unity builds (DYNGRAPH_UNITY_BUILD, cmake/dyngraphUnityBuild.cmake): no two files of one test program define a
# function of the same name at namespace scope (they would meet in one translation unit and overload each other).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME unity_distinct_helper_names
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/unity/check_unity_names.py ${CMAKE_CURRENT_SOURCE_DIR})
