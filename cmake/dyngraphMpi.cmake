# --- dyngraph::mpi (optional): train::fit over several processes with MPI (include/dyngraph/distributed/,
# header-only). Its own target, so dyngraph::dyngraph stays free of MPI. DYNGRAPH_MPI defaults to ON when an MPI
# with C bindings is found (Debian: libopenmpi-dev). The deprecated MPI C++ bindings are not used.
set(MPI_CXX_SKIP_MPICXX ON CACHE BOOL "Do not use the deprecated MPI C++ bindings")
find_package(MPI COMPONENTS CXX QUIET)
option(DYNGRAPH_MPI "Build dyngraph::mpi (distributed training over MPI) and its tests" ${MPI_CXX_FOUND})
if(DYNGRAPH_MPI)
  find_package(MPI COMPONENTS CXX REQUIRED)
  add_library(dyngraph_mpi INTERFACE)
  add_library(dyngraph::mpi ALIAS dyngraph_mpi)
  set_target_properties(dyngraph_mpi PROPERTIES EXPORT_NAME mpi)
  target_link_libraries(dyngraph_mpi INTERFACE dyngraph MPI::MPI_CXX)
  install(TARGETS dyngraph_mpi EXPORT dyngraphTargets)
endif()
