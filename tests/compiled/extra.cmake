# dyngraph::compiled: the instantiation lists cover every Scalar template of the modules it compiles.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME compiled_instantiation_lists
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compiled/check_instantiation_lists.py ${PROJECT_SOURCE_DIR})
# The forecast functions dyngraph::compiled compiles once: bodies guarded, each compiled in one library object.
add_test(NAME compiled_function_bodies
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/compiled/check_compiled_functions.py ${PROJECT_SOURCE_DIR})
