# Python cross-check of the safetensors reader and writer (torch from the Debian interpreter python3-torch
# installs into; the first python3 on PATH may lack torch).
set(DYNGRAPH_TORCH_PYTHON /usr/bin/python3 CACHE FILEPATH "Python interpreter that can import torch")
add_executable(safetensors_tool ${CMAKE_CURRENT_SOURCE_DIR}/io/python/safetensors_tool.cpp)
target_link_libraries(safetensors_tool PRIVATE dyngraph::dyngraph dyngraph_warnings)
add_test(NAME io_safetensors_python
  COMMAND ${DYNGRAPH_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/io/python/check_safetensors.py
          $<TARGET_FILE:safetensors_tool> ${CMAKE_CURRENT_BINARY_DIR}/io_safetensors_python)
