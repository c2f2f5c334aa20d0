# Included by tests/train/extra.cmake when DYNGRAPH_MPI is on. Open MPI refuses to run as root unless told it may
# (CI containers run as root), and --oversubscribe lets 2 ranks share fewer cores.
add_executable(test_mpi_fit ${CMAKE_CURRENT_SOURCE_DIR}/train/mpi/mpi_fit.cpp)
target_link_libraries(test_mpi_fit PRIVATE dyngraph::mpi dyngraph_warnings)
dyngraph_test_link_compiled(train test_mpi_fit)
target_include_directories(test_mpi_fit PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
set(dyngraph_mpirun ${MPIEXEC_EXECUTABLE} --oversubscribe ${MPIEXEC_NUMPROC_FLAG})
set(dyngraph_mpi_env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1)
if(DYNGRAPH_SANITIZE)
  # Open MPI leaks at exit inside its own libraries (tests/lsan_suppressions.txt). Its plugins are unloaded and built
  # without frame pointers, so only the slow unwinder records an allocation's stack back to a named library.
  list(APPEND dyngraph_mpi_env ASAN_OPTIONS=fast_unwind_on_malloc=0
    LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan_suppressions.txt)
endif()

# 3 ranks as well: with 2 the sum of two slices is the same in any order, with 3 only the rank order matches.
add_test(NAME mpi_same_as_threads COMMAND ${dyngraph_mpirun} 2 $<TARGET_FILE:test_mpi_fit> same-as-threads)
add_test(NAME mpi_same_as_threads_3 COMMAND ${dyngraph_mpirun} 3 $<TARGET_FILE:test_mpi_fit> same-as-threads)
# A rank killed in step 8 ends the job (bounded by the script's timeout), the checkpoint of step 6 resumes and
# the run ends equal to an uninterrupted one; resuming with 1 rank says the data order changed.
add_test(NAME mpi_kill_and_resume
  COMMAND ${CMAKE_COMMAND}
    "-DMPIRUN=${dyngraph_mpirun}"
    -DPROGRAM=$<TARGET_FILE:test_mpi_fit>
    -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/mpi_kill_and_resume
    -P ${CMAKE_CURRENT_SOURCE_DIR}/train/mpi/kill_and_resume.cmake)
set_tests_properties(mpi_same_as_threads mpi_same_as_threads_3 mpi_kill_and_resume PROPERTIES ENVIRONMENT "${dyngraph_mpi_env}" TIMEOUT 120)

# progd train under mpirun: a data folder without cases fails at start on every rank with the folder named.
if(DYNGRAPH_BUILD_PROGD)
  set(empty_data ${CMAKE_CURRENT_BINARY_DIR}/mpi_empty_data)
  file(MAKE_DIRECTORY ${empty_data})
  add_test(NAME mpi_progd_empty_data
    COMMAND ${dyngraph_mpirun} 2 $<TARGET_FILE:progd> train --data ${empty_data} --config small --threads 1
      --out ${CMAKE_CURRENT_BINARY_DIR}/mpi_empty_data_run --cache none)
  set_tests_properties(mpi_progd_empty_data PROPERTIES ENVIRONMENT "${dyngraph_mpi_env}" TIMEOUT 60
    PASS_REGULAR_EXPRESSION "progd train: rank [01]: error: [^\n]*mpi_empty_data: no [*][.]csv file found")
endif()
