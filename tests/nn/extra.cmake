# PyTorch parity of the nn layers. nn_torch_oracle runs tests/nn/torch_oracle.py, which writes torch's
# weights, inputs, outputs and gradients into the build tree (a fixture); nn_torch_parity (tests/nn/parity/)
# loads them and compares. A missing interpreter or torch makes nn_torch_oracle fail, never skip.
if(NOT DEFINED DYNGRAPH_TORCH_PYTHON)
  # The first python3 that can import torch, searched on PATH and then in the system prefixes' bin folders
  # (the Debian python3-torch interpreter is often not the first python3 on PATH).
  string(REPLACE ":" ";" path_dirs "$ENV{PATH}")
  set(candidates "")
  foreach(dir IN LISTS path_dirs CMAKE_SYSTEM_PREFIX_PATH)
    if(IS_ABSOLUTE "${dir}" AND EXISTS "${dir}/python3")
      list(APPEND candidates "${dir}/python3")
    elseif(EXISTS "${dir}/bin/python3")
      list(APPEND candidates "${dir}/bin/python3")
    endif()
  endforeach()
  set(torch_python python3)
  foreach(py IN LISTS candidates)
    execute_process(COMMAND ${py} -c "import torch.nn" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(torch_python ${py})
      break()
    endif()
  endforeach()
  set(DYNGRAPH_TORCH_PYTHON ${torch_python} CACHE FILEPATH "Python interpreter that can import torch")
endif()

set(nn_oracle_file ${CMAKE_CURRENT_BINARY_DIR}/nn_torch_oracle.safetensors)
add_test(NAME nn_torch_oracle
  COMMAND ${DYNGRAPH_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/nn/torch_oracle.py ${nn_oracle_file})
set_tests_properties(nn_torch_oracle PROPERTIES FIXTURES_SETUP nn_torch_oracle_file)

add_executable(test_nn_torch_parity ${CMAKE_CURRENT_SOURCE_DIR}/nn/parity/torch_parity.cpp)
target_link_libraries(test_nn_torch_parity PRIVATE dyngraph_test_main)
target_compile_definitions(test_nn_torch_parity PRIVATE DYNGRAPH_TORCH_ORACLE_FILE="${nn_oracle_file}")
add_test(NAME nn_torch_parity COMMAND test_nn_torch_parity)
set_tests_properties(nn_torch_parity PROPERTIES FIXTURES_REQUIRED nn_torch_oracle_file)
