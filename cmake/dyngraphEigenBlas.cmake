# DYNGRAPH_EIGEN_BLAS: whether Eigen hands the float and double products of the project's own programs to OpenBLAS
# (EIGEN_USE_BLAS; docs/performance.md, "Eigen's kernels or OpenBLAS"). OFF (the default) keeps Eigen's kernels,
# ON requires OpenBLAS, AUTO (what ./dev configures) measures both at configure time on this machine, with the ISA
# flags of the project's programs, and keeps whichever is faster at ProgD's product shapes
# (cmake/probes/gemm_eigen_or_openblas.cpp): on one AVX-512 machine Eigen's kernels were faster, on an AVX2 one
# OpenBLAS by 1.3-1.7x. The choice is measured once per build directory and cached
# (DYNGRAPH_EIGEN_BLAS_MEASURED); delete it from the cache to measure again.
#
# Sets DYNGRAPH_USE_OPENBLAS (TRUE or FALSE) for CMakeLists.txt, which then links OpenBLAS into the project's
# programs and its compiled libraries, never into the header-only targets.
set(DYNGRAPH_EIGEN_BLAS OFF CACHE STRING
  "Eigen's matrix products in the project's own programs through OpenBLAS: OFF, ON or AUTO (measured)")
set_property(CACHE DYNGRAPH_EIGEN_BLAS PROPERTY STRINGS OFF ON AUTO)
set(DYNGRAPH_USE_OPENBLAS FALSE)
if(NOT DYNGRAPH_EIGEN_BLAS)
  return()
endif()

set(BLA_VENDOR OpenBLAS)
if(DYNGRAPH_EIGEN_BLAS STREQUAL "AUTO")
  find_package(BLAS)
  if(NOT BLAS_FOUND)
    message(STATUS "DYNGRAPH_EIGEN_BLAS=AUTO: OpenBLAS not found (Debian: libopenblas-pthread-dev); Eigen's kernels")
    return()
  endif()
else()
  find_package(BLAS REQUIRED)
endif()

if(DYNGRAPH_EIGEN_BLAS STREQUAL "AUTO" AND NOT CMAKE_CROSSCOMPILING)
  if(NOT DEFINED CACHE{DYNGRAPH_EIGEN_BLAS_MEASURED})
    separate_arguments(user_flags UNIX_COMMAND "${CMAKE_CXX_FLAGS}")
    get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
    try_run(run_status compiled ${CMAKE_BINARY_DIR}/dyngraph_probes
      ${CMAKE_CURRENT_LIST_DIR}/probes/gemm_eigen_or_openblas.cpp
      COMPILE_DEFINITIONS -O3 -DNDEBUG ${user_flags} ${DYNGRAPH_NATIVE_ARCH_FLAGS}
      CMAKE_FLAGS "-DINCLUDE_DIRECTORIES=${eigen_includes}"
      LINK_LIBRARIES ${BLAS_LIBRARIES}
      CXX_STANDARD 20
      COMPILE_OUTPUT_VARIABLE compile_output
      RUN_OUTPUT_VARIABLE run_output)
    if(NOT compiled OR NOT run_status EQUAL 0)
      message(FATAL_ERROR "DYNGRAPH_EIGEN_BLAS=AUTO: the probe cmake/probes/gemm_eigen_or_openblas.cpp failed "
        "(${run_status}):\n${compile_output}\n${run_output}\nconfigure with -DDYNGRAPH_EIGEN_BLAS=OFF or ON")
    endif()
    string(REGEX MATCH "ratio ([0-9.]+)" ratio_line "${run_output}")
    set(ratio ${CMAKE_MATCH_1})
    # OpenBLAS only when it is clearly faster: a tie keeps Eigen's kernels, which need no library.
    if(ratio GREATER_EQUAL 1.1)
      set(choice ON)
    else()
      set(choice OFF)
    endif()
    file(WRITE ${CMAKE_BINARY_DIR}/dyngraph_probes/gemm_eigen_or_openblas.txt "${run_output}")
    message(STATUS "DYNGRAPH_EIGEN_BLAS=AUTO: Eigen's time / OpenBLAS's time at ProgD's shapes: ${ratio} "
      "(geometric mean; per shape in dyngraph_probes/gemm_eigen_or_openblas.txt); using ${choice}")
    set(DYNGRAPH_EIGEN_BLAS_MEASURED ${choice} CACHE INTERNAL
      "DYNGRAPH_EIGEN_BLAS=AUTO's measured choice (cmake/probes/gemm_eigen_or_openblas.cpp)")
  endif()
  if(NOT DYNGRAPH_EIGEN_BLAS_MEASURED)
    return()
  endif()
endif()
set(DYNGRAPH_USE_OPENBLAS TRUE)
