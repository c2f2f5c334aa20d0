# End-to-end training of examples/progressive_particles.cpp with few steps: the validation loss must fall below
# 0.3 x its initial value and below constant-velocity extrapolation.
if(DYNGRAPH_BUILD_EXAMPLES)
  add_test(NAME progressive_particles
    COMMAND $<TARGET_FILE:progressive_particles> --steps 400 --check 0.3
            --svg ${CMAKE_CURRENT_BINARY_DIR}/progressive_particles.svg)
endif()
