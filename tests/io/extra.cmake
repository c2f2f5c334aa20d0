# Python cross-check of the safetensors reader and writer (DYNGRAPH_TORCH_PYTHON: see tests/CMakeLists.txt).
add_executable(safetensors_tool ${CMAKE_CURRENT_SOURCE_DIR}/io/python/safetensors_tool.cpp)
target_link_libraries(safetensors_tool PRIVATE dyngraph::dyngraph dyngraph_warnings)
dyngraph_test_link_compiled(io safetensors_tool)
add_test(NAME io_safetensors_python
  COMMAND ${DYNGRAPH_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/io/python/check_safetensors.py
          $<TARGET_FILE:safetensors_tool> ${CMAKE_CURRENT_BINARY_DIR}/io_safetensors_python)
