# The ProgD suite includes the model's headers through its target, as a consumer would, with the model's float
# instantiations compiled once (dyngraph::progd_compiled) like the progd command.
target_link_libraries(test_progd PRIVATE dyngraph::progd_compiled)

# The PyTorch twin (bench/peer/progd_torch.py) as the oracle of the whole model: progd_twin_reference writes a
# batch, the weights and the C++ outputs, loss and gradients; check_twin.py runs the twin on the same files and
# compares. One ctest entry per group of cases (see check_twin.py); a missing torch makes them fail, never skip.
add_executable(progd_twin_reference ${CMAKE_CURRENT_SOURCE_DIR}/progd/twin/reference.cpp
                                    ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp)  # where the data is
target_link_libraries(progd_twin_reference PRIVATE dyngraph::progd_compiled dyngraph_warnings)
target_include_directories(progd_twin_reference PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
foreach(group IN ITEMS interaction ablations)
  add_test(NAME progd_torch_twin_${group}
    COMMAND ${DYNGRAPH_TORCH_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/progd/twin/check_twin.py
      --reference $<TARGET_FILE:progd_twin_reference> --twin ${PROJECT_SOURCE_DIR}/bench/peer/progd_torch.py
      --work ${CMAKE_CURRENT_BINARY_DIR}/progd_twin_${group} --group ${group})
  # Each case runs the 21.3 M-parameter model forward and backward twice (C++ and torch): minutes when loaded.
  set_tests_properties(progd_torch_twin_${group} PROPERTIES TIMEOUT 3000)
endforeach()

# progd train end to end (kill -9 and --resume).
dyngraph_progd_cli_test(progd_train_cli ${CMAKE_CURRENT_SOURCE_DIR}/progd/cli/test_train_cli.cpp)

# progd bench: the edge counts and training-step phases it reports.
dyngraph_progd_cli_test(progd_bench_cli ${CMAKE_CURRENT_SOURCE_DIR}/progd/cli/test_bench_cli.cpp)
