# The reference user file of `./dev build-cost` (see reference_forecaster.cpp), twice: against the header-only
# targets, and with the optional compiled instantiations (dyngraph::compiled). The compiled variant is part of
# the normal build, so the file keeps compiling; the header-only one is built only by ./dev build-cost.
foreach(variant IN ITEMS header_only compiled)
  set(name build_cost_reference_${variant})
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/reference_forecaster.cpp)
  target_link_libraries(${name} PRIVATE dyngraph::forecast dyngraph_warnings)
  # A user's file as users build it: Eigen's own product kernels, even when the project's programs hand their
  # products to OpenBLAS (DYNGRAPH_EIGEN_BLAS), which would leave those kernels out of the file. (-U comes after
  # the target's -D definitions on the command line.)
  target_compile_options(${name} PRIVATE -UEIGEN_USE_BLAS)
  if(variant STREQUAL "compiled")
    target_link_libraries(${name} PRIVATE dyngraph::compiled)
  else()
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL ON)
  endif()
endforeach()
