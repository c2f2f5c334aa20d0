# train::fit over MPI (dyngraph::mpi): a plain program (train/mpi/mpi_fit.cpp) run under mpirun with 2 ranks on this
# machine (shared memory). Without DYNGRAPH_MPI the tests are not registered (docs/training.md).
if(DYNGRAPH_MPI)
  include(${CMAKE_CURRENT_SOURCE_DIR}/train/mpi/mpi.cmake)
endif()
