# DYNGRAPH_NATIVE_ARCH: the ISA flags of the project's own programs (docs/performance.md, "Instruction set").
# Sets DYNGRAPH_NATIVE_ARCH_FLAGS, which CMakeLists.txt puts on dyngraph_warnings (every project program), never on
# the installed targets.
#
# GCC 12.2 with AVX-512 enabled (-march=native on this project's machines) miscompiles copies of 32- and 64-byte
# constant blocks whose leading elements repeat one value and whose tail is zero: std::vector<int64_t>{3, 3, 0, 0}
# was stored as {3, 3, 3, 3}, at -O2 and -O3. The instruction selector turns the copy into a broadcast of the first
# element after comparing the elements of a constant of another mode than the move's; newer GCC converts the
# constant to the move's mode first. So the ISA flags are probed once, at configure time, with a program that makes
# such copies (cmake/probes/constant_block_copies.cpp); if it fails, the first work-around flag that makes it pass
# is added (-mtune-ctrl=^inter_unit_moves_to_vec: no integer broadcast from a general-purpose register, which is the
# path the wrong broadcast takes), and configuring stops with an error if none does. ctest runs the same program as
# built with the project's flags (tests/CMakeLists.txt, toolchain_constant_block_copies).
set(DYNGRAPH_NATIVE_ARCH_FLAGS "")
if(NOT DYNGRAPH_NATIVE_ARCH)
  return()
endif()
set(DYNGRAPH_NATIVE_ARCH_FLAGS -march=native)
if(CMAKE_CROSSCOMPILING)
  return()
endif()

set(_dyngraph_probe ${CMAKE_CURRENT_LIST_DIR}/probes/constant_block_copies.cpp)
# dyngraph_probe_constant_block_copies(FLAGS RESULT): RESULT is TRUE when the probe, compiled at -O3 with the
# project's CMAKE_CXX_FLAGS and FLAGS (a list), copies every constant block right.
function(dyngraph_probe_constant_block_copies flags result)
  list(JOIN flags " " flags_string)
  separate_arguments(user_flags UNIX_COMMAND "${CMAKE_CXX_FLAGS}")
  # try_run's project sets its own CMAKE_CXX_FLAGS and appends COMPILE_DEFINITIONS to them: the flags go there.
  try_run(run_status compiled ${CMAKE_BINARY_DIR}/dyngraph_probes ${_dyngraph_probe}
    COMPILE_DEFINITIONS -O3 ${user_flags} ${flags}
    CXX_STANDARD 20
    COMPILE_OUTPUT_VARIABLE compile_output
    RUN_OUTPUT_VARIABLE run_output)
  if(NOT compiled)
    message(FATAL_ERROR "DYNGRAPH_NATIVE_ARCH: the probe ${_dyngraph_probe} does not compile with ${flags_string}:\n"
      "${compile_output}")
  endif()
  if(run_status EQUAL 0)
    set(${result} TRUE PARENT_SCOPE)
  else()
    string(STRIP "${run_output}" run_output)
    message(STATUS "DYNGRAPH_NATIVE_ARCH: with ${flags_string}: ${run_output}")
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()

if(NOT DEFINED CACHE{DYNGRAPH_NATIVE_ARCH_WORKAROUND})
  set(workaround "")
  dyngraph_probe_constant_block_copies("${DYNGRAPH_NATIVE_ARCH_FLAGS}" copies_right)
  if(NOT copies_right)
    set(workaround -mtune-ctrl=^inter_unit_moves_to_vec)
    dyngraph_probe_constant_block_copies("${DYNGRAPH_NATIVE_ARCH_FLAGS};${workaround}" copies_right)
    if(NOT copies_right)
      message(FATAL_ERROR "DYNGRAPH_NATIVE_ARCH: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} with "
        "-march=native miscompiles copies of constant blocks (cmake/dyngraphNativeArch.cmake), and "
        "${workaround} does not cure it: configure with -DDYNGRAPH_NATIVE_ARCH=OFF")
    endif()
    message(STATUS "DYNGRAPH_NATIVE_ARCH: ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} miscompiles copies "
      "of constant blocks with -march=native; adding ${workaround}")
  endif()
  set(DYNGRAPH_NATIVE_ARCH_WORKAROUND "${workaround}" CACHE INTERNAL
    "Flags added to -march=native against a miscompile found by cmake/probes/constant_block_copies.cpp")
endif()
list(APPEND DYNGRAPH_NATIVE_ARCH_FLAGS ${DYNGRAPH_NATIVE_ARCH_WORKAROUND})
