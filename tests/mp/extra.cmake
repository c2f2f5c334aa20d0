# End-to-end training of examples/train_particles.cpp with few steps: the validation loss must fall below
# 0.3 x its initial value and below the constant-velocity baseline; the checkpoint must reload.
if(DYNGRAPH_BUILD_EXAMPLES)
  add_test(NAME mp_train_particles
    COMMAND $<TARGET_FILE:train_particles> --steps 300 --threads 2 --check 0.3
            --run-dir ${CMAKE_CURRENT_BINARY_DIR}/mp_train_particles)
endif()
