# torch.optim oracle: Python runs Adam, AdamW and SGD on recorded gradients; the C++ side replays them.
add_executable(compare_optimizers ${CMAKE_CURRENT_SOURCE_DIR}/optim/python/compare_optimizers.cpp)
target_link_libraries(compare_optimizers PRIVATE dyngraph::dyngraph dyngraph_warnings)
dyngraph_test_link_compiled(optim compare_optimizers)
add_test(NAME optim_torch_oracle
  COMMAND ${DYNGRAPH_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/optim/python/torch_optim_reference.py
          $<TARGET_FILE:compare_optimizers> ${CMAKE_CURRENT_BINARY_DIR}/optim_torch_oracle)
