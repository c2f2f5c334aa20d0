# Each bench/bench_*.cpp is one Google Benchmark program. ./dev bench builds and runs them all.
find_package(benchmark REQUIRED)
add_subdirectory(build_cost)
add_custom_target(dyngraph_benchmarks)
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS bench_sources)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE dyngraph::progd_compiled dyngraph_warnings benchmark::benchmark_main)
  target_compile_definitions(${name} PRIVATE DYNGRAPH_DATA_DIR="${DYNGRAPH_DATA_DIR}")
  add_dependencies(dyngraph_benchmarks ${name})
endforeach()

# Training over MPI (dyngraph::mpi): run by bench/mpi/scaling.sh, not by ./dev bench.
if(DYNGRAPH_MPI)
  add_subdirectory(mpi)
endif()
