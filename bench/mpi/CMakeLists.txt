# Benchmarks of training over MPI (dyngraph::mpi): plain programs run under mpirun by bench/mpi/scaling.sh.
add_executable(bench_mpi_allreduce allreduce.cpp)
target_link_libraries(bench_mpi_allreduce PRIVATE dyngraph::mpi dyngraph_warnings)
