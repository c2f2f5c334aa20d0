# Test layout: every folder tests/<module>/ holds doctest files for one module of include/dyngraph/ (or of
# progd_reference/). All .cpp files of a folder build into one executable test_<module> (few translation
# units, so builds stay quick on two cores) and run as one ctest entry. A folder may add an optional
# extra.cmake for tests that are not doctest suites (install round trips, Python oracles).
find_package(doctest REQUIRED)

# Like the project's other programs, the test programs link dyngraph::compiled (the float and double templates
# and the forecast readers are compiled once, not in every test file), except the suites listed here, which keep
# plain header-only use tested: odr (every public header in two translation units) and nn (the layers and the
# operations they call, instantiated in the test itself). The install test's consumers and the fuzzers are
# header-only too. Extra programs of a folder (extra.cmake) follow their folder, except nn's PyTorch parity program,
# which links dyngraph::compiled (tests/nn/extra.cmake).
set(DYNGRAPH_HEADER_ONLY_TEST_SUITES odr nn)
# dyngraph_test_link_compiled(MODULE TARGET): links dyngraph::compiled into TARGET unless MODULE is header-only.
function(dyngraph_test_link_compiled module target)
  if(NOT module IN_LIST DYNGRAPH_HEADER_ONLY_TEST_SUITES)
    target_link_libraries(${target} PRIVATE dyngraph::compiled)
  endif()
endfunction()

# The build's absolute paths are defined for test_support.cpp and progd_executable.cpp only (see test_support.hpp):
# the other test objects stay free of them, so a clone in another folder gets ccache hits.
set_source_files_properties(test_support.cpp PROPERTIES COMPILE_DEFINITIONS
  "DYNGRAPH_DATA_DIR=\"${DYNGRAPH_DATA_DIR}\";DYNGRAPH_TEST_SOURCE_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}\"")
add_library(dyngraph_test_main STATIC main.cpp test_support.cpp)
target_link_libraries(dyngraph_test_main PUBLIC doctest::doctest dyngraph::forecast dyngraph_warnings)
target_include_directories(dyngraph_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# With DYNGRAPH_UNITY_BUILD, a suite's files are compiled as unity translation units (cmake/dyngraphUnityBuild.cmake),
# except in the suites listed here: odr compiles every public header in two translation units, which one unity
# translation unit would not test.
set(DYNGRAPH_SEPARATE_TRANSLATION_UNIT_SUITES odr)
function(dyngraph_test_suite module)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${module})
  if(module IN_LIST DYNGRAPH_SEPARATE_TRANSLATION_UNIT_SUITES)
    target_sources(test_${module} PRIVATE ${sources})
  else()
    dyngraph_target_sources(test_${module} ${CMAKE_CURRENT_SOURCE_DIR} ${sources})
  endif()
  target_link_libraries(test_${module} PRIVATE dyngraph_test_main ${ARGN})
  dyngraph_test_link_compiled(${module} test_${module})
  add_test(NAME ${module} COMMAND test_${module})
endfunction()

# The Python oracles (PyTorch parity, safetensors, torch.optim) need an interpreter that can import torch.
if(NOT DEFINED DYNGRAPH_TORCH_PYTHON)
  # The first python3 that can import torch, searched on PATH and then in the system prefixes' bin folders
  # (the Debian python3-torch interpreter is often not the first python3 on PATH).
  string(REPLACE ":" ";" path_dirs "$ENV{PATH}")
  set(candidates "")
  foreach(dir IN LISTS path_dirs CMAKE_SYSTEM_PREFIX_PATH)
    if(IS_ABSOLUTE "${dir}" AND EXISTS "${dir}/python3")
      list(APPEND candidates "${dir}/python3")
    elseif(EXISTS "${dir}/bin/python3")
      list(APPEND candidates "${dir}/bin/python3")
    endif()
  endforeach()
  set(torch_python python3)
  foreach(py IN LISTS candidates)
    execute_process(COMMAND ${py} -c "import torch.nn" RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
    if(rc EQUAL 0)
      set(torch_python ${py})
      break()
    endif()
  endforeach()
  set(DYNGRAPH_TORCH_PYTHON ${torch_python} CACHE FILEPATH "Python interpreter that can import torch")
endif()

# Misuse must fail to compile with a readable message.
# dyngraph_expect_compile_errors(NAME SOURCE "DEFINE|message" ...): SOURCE compiles with -DCONTROL and fails with
# each DEFINE, printing its message. Other suites reuse it.
get_target_property(_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
function(dyngraph_expect_compile_errors name source)
  list(JOIN ARGN "##" cases)  # a list separator that survives add_test
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND}
      -DCXX=${CMAKE_CXX_COMPILER}
      -DSOURCE=${source}
      "-DINCLUDES=${PROJECT_SOURCE_DIR}/include;${_eigen_includes}"
      "-DCASES=${cases}"
      -P ${PROJECT_SOURCE_DIR}/tests/core/compile_fail/expect_compile_errors.cmake)
endfunction()

# End-to-end tests of the progd executable: dyngraph_progd_cli_test(NAME SOURCES...) builds the doctest SOURCES into
# test_NAME (with dyngraph::progd_compiled and testing::progd_executable()) and registers ctest entry NAME. A separate executable per suite, so
# the module's own test executable does not need progd built.
set_source_files_properties(progd_executable.cpp PROPERTIES COMPILE_DEFINITIONS "PROGD_EXECUTABLE=\"$<TARGET_FILE:progd>\"")
function(dyngraph_progd_cli_test name)
  if(DYNGRAPH_BUILD_PROGD)
    add_executable(test_${name} ${CMAKE_CURRENT_SOURCE_DIR}/progd_executable.cpp)  # its own object: the path
    dyngraph_target_sources(test_${name} ${CMAKE_CURRENT_SOURCE_DIR} ${ARGN})
    target_link_libraries(test_${name} PRIVATE dyngraph_test_main dyngraph::progd_compiled)
    # The program runs progd, so progd is built first. With Ninja only the link waits for it (a dependency on the
    # file): the objects compile beside progd's, which otherwise made them the last steps of a fresh build
    # (docs/performance.md, "Build cost"). Other generators cannot depend on another folder's file: the target.
    if(CMAKE_GENERATOR MATCHES "Ninja")
      set_property(TARGET test_${name} APPEND PROPERTY LINK_DEPENDS $<TARGET_FILE:progd>)
    else()
      add_dependencies(test_${name} progd)
    endif()
    add_test(NAME ${name} COMMAND test_${name})
  endif()
endfunction()

file(GLOB module_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT module_dirs)
foreach(module IN LISTS module_dirs)
  if(IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${module})
    dyngraph_test_suite(${module})
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/extra.cmake)
      include(${CMAKE_CURRENT_SOURCE_DIR}/${module}/extra.cmake)
    endif()
  endif()
endforeach()

# The compiler check of cmake/dyngraphNativeArch.cmake, built with the project's flags like every program: it fails
# when they would miscompile copies of constant blocks (GCC 12.2 with AVX-512 and no work-around flag).
add_executable(toolchain_constant_block_copies ${PROJECT_SOURCE_DIR}/cmake/probes/constant_block_copies.cpp)
target_link_libraries(toolchain_constant_block_copies PRIVATE dyngraph_warnings)
add_test(NAME toolchain_constant_block_copies COMMAND toolchain_constant_block_copies)

# With the products on OpenBLAS, every program runs it on one thread per caller, whatever the environment says.
if(DYNGRAPH_USE_OPENBLAS)
  add_executable(openblas_one_thread_check openblas_one_thread_check.cpp)
  target_link_libraries(openblas_one_thread_check PRIVATE dyngraph_warnings)
  add_test(NAME openblas_one_thread_per_caller COMMAND openblas_one_thread_check)
  set_tests_properties(openblas_one_thread_per_caller PROPERTIES ENVIRONMENT OPENBLAS_NUM_THREADS=2)
endif()
