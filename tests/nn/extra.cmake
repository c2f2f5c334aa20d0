# PyTorch parity of the nn layers. nn_torch_oracle runs tests/nn/torch_oracle.py, which writes torch's
# weights, inputs, outputs and gradients into the build tree (a fixture); nn_torch_parity (tests/nn/parity/)
# loads them and compares. A missing interpreter or torch makes nn_torch_oracle fail, never skip.

set(nn_oracle_file ${CMAKE_CURRENT_BINARY_DIR}/nn_torch_oracle.safetensors)
add_test(NAME nn_torch_oracle
  COMMAND ${DYNGRAPH_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/nn/torch_oracle.py ${nn_oracle_file})
set_tests_properties(nn_torch_oracle PROPERTIES FIXTURES_SETUP nn_torch_oracle_file)

# Unlike the header-only nn suite it links dyngraph::compiled, like the project's programs: the layers' float code
# it compares with torch is then the library's, compiled once (header-only use stays tested by the nn suite).
add_executable(test_nn_torch_parity ${CMAKE_CURRENT_SOURCE_DIR}/nn/parity/torch_parity.cpp)
target_link_libraries(test_nn_torch_parity PRIVATE dyngraph_test_main dyngraph::compiled)
target_compile_definitions(test_nn_torch_parity PRIVATE DYNGRAPH_TORCH_ORACLE_FILE="${nn_oracle_file}")
add_test(NAME nn_torch_parity COMMAND test_nn_torch_parity)
set_tests_properties(nn_torch_parity PROPERTIES FIXTURES_REQUIRED nn_torch_oracle_file)
