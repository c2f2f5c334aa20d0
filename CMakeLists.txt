cmake_minimum_required(VERSION 3.22)
project(dyngraph VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Header-only C++20 library for discrete-time dynamic heterogeneous graphs")

set(DYNGRAPH_TOP_LEVEL OFF)
if(CMAKE_SOURCE_DIR STREQUAL PROJECT_SOURCE_DIR)
  set(DYNGRAPH_TOP_LEVEL ON)
endif()

option(DYNGRAPH_BUILD_TESTS "Build the test suite" ${DYNGRAPH_TOP_LEVEL})
option(DYNGRAPH_BUILD_EXAMPLES "Build the examples" ${DYNGRAPH_TOP_LEVEL})
option(DYNGRAPH_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${DYNGRAPH_TOP_LEVEL})
option(DYNGRAPH_BUILD_PROGD "Build the ProgD reference model and the progd command" ${DYNGRAPH_TOP_LEVEL})
option(DYNGRAPH_WERROR "Treat warnings in project code as errors" OFF)
option(DYNGRAPH_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer (./dev sanitize)" OFF)
option(DYNGRAPH_BUILD_FUZZERS "Build the libFuzzer targets of tests/fuzz (needs clang; ./dev fuzz)" OFF)
option(DYNGRAPH_NATIVE_ARCH "Build the project's own programs (progd, tests, benchmarks, examples) for this machine's ISA" OFF)
# The compiled libraries (dyngraph::compiled, dyngraph::progd_compiled) are built and installed with the project's
# programs, which link them; a configuration without any (README: tests, examples, benchmarks and progd off)
# installs the header-only targets alone, with no build.
set(dyngraph_default_install_compiled OFF)
if(DYNGRAPH_TOP_LEVEL AND (DYNGRAPH_BUILD_TESTS OR DYNGRAPH_BUILD_EXAMPLES OR DYNGRAPH_BUILD_BENCHMARKS
                           OR DYNGRAPH_BUILD_PROGD))
  set(dyngraph_default_install_compiled ON)
endif()
option(DYNGRAPH_INSTALL_COMPILED "Build and install dyngraph::compiled and dyngraph::progd_compiled"
       ${dyngraph_default_install_compiled})

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(dyngraphDependencies)
if(DYNGRAPH_SANITIZE)
  # Any report aborts the program (-fno-sanitize-recover), so a sanitizer finding fails its test. The install test
  # builds its consumers with the same flags (tests/install/extra.cmake).
  set(DYNGRAPH_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all)
  add_compile_options(${DYNGRAPH_SANITIZER_FLAGS} -fno-omit-frame-pointer)
  add_link_options(${DYNGRAPH_SANITIZER_FLAGS})
endif()

# --- dyngraph::dyngraph: graph core, autodiff, layers, message passing (header-only deps only)
add_library(dyngraph INTERFACE)
add_library(dyngraph::dyngraph ALIAS dyngraph)
target_compile_features(dyngraph INTERFACE cxx_std_20)
target_include_directories(dyngraph INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dyngraph INTERFACE
  Eigen3::Eigen Boost::headers range-v3::range-v3 nanoflann::nanoflann nlohmann_json::nlohmann_json)

# --- dyngraph::forecast: dataset formats need compiled parsers and codecs (pugixml, snappy, zlib, zstd)
add_library(dyngraph_forecast INTERFACE)
add_library(dyngraph::forecast ALIAS dyngraph_forecast)
set_target_properties(dyngraph_forecast PROPERTIES EXPORT_NAME forecast)
target_link_libraries(dyngraph_forecast INTERFACE
  dyngraph pugixml::pugixml Snappy::snappy ZLIB::ZLIB zstd::libzstd_shared)

# --- dyngraph::progd: the ProgD reference model (header-only), built from the library's parts
add_library(dyngraph_progd INTERFACE)
add_library(dyngraph::progd ALIAS dyngraph_progd)
set_target_properties(dyngraph_progd PROPERTIES EXPORT_NAME progd)
target_include_directories(dyngraph_progd INTERFACE
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/progd_reference/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dyngraph_progd INTERFACE dyngraph_forecast)

# --- dyngraph::compiled (optional): the float and double instantiations of the Scalar templates (tape, operations,
# layers, optimizers, checkpoints) and the non-template functions of the forecast headers (readers, lane graph,
# metrics, ...) compiled once into a static library. Linking it defines DYNGRAPH_COMPILED, which turns the
# instantiation lists at the end of those headers into `extern template` declarations (see
# include/dyngraph/util/explicit_instantiation.hpp) and the DYNGRAPH_DECL functions into plain declarations (see
# include/dyngraph/util/compiled_functions.hpp); without it the headers work header-only as before. The project's
# own programs link it (the header-only test suites are listed in tests/CMakeLists.txt).
file(GLOB dyngraph_compiled_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/dyngraph/compiled/*.cpp)
add_library(dyngraph_compiled STATIC)
add_library(dyngraph::compiled ALIAS dyngraph_compiled)
set_target_properties(dyngraph_compiled PROPERTIES EXPORT_NAME compiled POSITION_INDEPENDENT_CODE ON)
target_link_libraries(dyngraph_compiled PUBLIC dyngraph_forecast)
target_compile_definitions(dyngraph_compiled PUBLIC DYNGRAPH_COMPILED)
if(NOT DYNGRAPH_INSTALL_COMPILED)
  set_target_properties(dyngraph_compiled PROPERTIES EXCLUDE_FROM_ALL ON)  # built only when a target links it
endif()

# --- dyngraph::progd_compiled (optional): the float instantiations of the ProgD model's templates
# (network blocks, losses, batch builder) compiled once into a static library, the same pattern as
# dyngraph::compiled (progd/explicit_instantiation.hpp; sources in progd_reference/compiled/). Linking it defines
# PROGD_COMPILED, which turns the lists at the end of the progd headers into `extern template` declarations. The
# project's own ProgD programs link it (the progd command, the ProgD tests, the benchmarks); dyngraph::progd alone
# stays header-only (the install test's ProgD consumer).
file(GLOB dyngraph_progd_compiled_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/progd_reference/compiled/*.cpp)
add_library(dyngraph_progd_compiled STATIC)
add_library(dyngraph::progd_compiled ALIAS dyngraph_progd_compiled)
set_target_properties(dyngraph_progd_compiled PROPERTIES EXPORT_NAME progd_compiled POSITION_INDEPENDENT_CODE ON)
target_link_libraries(dyngraph_progd_compiled PUBLIC dyngraph_progd dyngraph_compiled)
target_compile_definitions(dyngraph_progd_compiled PUBLIC PROGD_COMPILED)
if(NOT DYNGRAPH_INSTALL_COMPILED)
  set_target_properties(dyngraph_progd_compiled PROPERTIES EXCLUDE_FROM_ALL ON)  # built only when a target links it
endif()

include(dyngraphMpi)  # dyngraph::mpi, optional (DYNGRAPH_MPI)
include(dyngraphUnityBuild)  # DYNGRAPH_UNITY_BUILD, dyngraph_target_sources()

# The compiled libraries' sources. With DYNGRAPH_UNITY_BUILD the small ones are one translation unit per library,
# so Eigen, the standard library and the common headers are parsed once instead of once per module
# (docs/performance.md, "Build cost"); the two large objects of dyngraph::compiled (the tape operations, the
# forecast functions) stay separate, so -j2 compiles them beside the rest. progd_reference/compiled/functions.cpp
# comes first in its batch: it defines PROGD_COMPILED_FUNCTION_BODIES before any progd header is read.
set(dyngraph_compiled_large ${PROJECT_SOURCE_DIR}/include/dyngraph/compiled/autodiff.cpp
  ${PROJECT_SOURCE_DIR}/include/dyngraph/compiled/forecast.cpp)
list(REMOVE_ITEM dyngraph_compiled_sources ${dyngraph_compiled_large})
target_sources(dyngraph_compiled PRIVATE ${dyngraph_compiled_large})
dyngraph_target_sources(dyngraph_compiled ${PROJECT_SOURCE_DIR}/include ${dyngraph_compiled_sources})
set(progd_function_bodies ${PROJECT_SOURCE_DIR}/progd_reference/compiled/functions.cpp)
list(REMOVE_ITEM dyngraph_progd_compiled_sources ${progd_function_bodies})
dyngraph_target_sources(dyngraph_progd_compiled ${PROJECT_SOURCE_DIR}/progd_reference
  ${progd_function_bodies} ${dyngraph_progd_compiled_sources})
if(DYNGRAPH_UNITY_BUILD)
  target_include_directories(dyngraph_progd_compiled PRIVATE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/progd_reference>)
endif()

# Warnings for project-owned code (tests, examples, benchmarks, progd); never pushed onto consumers.
add_library(dyngraph_warnings INTERFACE)
target_compile_options(dyngraph_warnings INTERFACE -Wall -Wextra -Wpedantic
  $<$<BOOL:${DYNGRAPH_WERROR}>:-Werror>
  # GCC 12 reports -Wrestrict inside libstdc++'s std::string operator+ at -O2/-O3 (GCC bug 105329).
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-restrict>)
# Every project program links dyngraph_warnings, so each of its translation units gets the same ISA flags (Eigen's
# kernels differ per ISA; mixing them in one program breaks the one-definition rule). Never exported: a consumer
# picks its own ISA (docs/performance.md).
include(dyngraphNativeArch)  # DYNGRAPH_NATIVE_ARCH_FLAGS: -march=native, and a work-around if the compiler needs one
if(DYNGRAPH_NATIVE_ARCH)
  target_compile_options(dyngraph_warnings INTERFACE ${DYNGRAPH_NATIVE_ARCH_FLAGS}
    # GCC 12 reports -Wmaybe-uninitialized inside its own AVX-512 intrinsics (_mm256_undefined_pd, GCC bug 105593).
    $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-maybe-uninitialized>)
endif()
# Eigen's products through OpenBLAS (DYNGRAPH_EIGEN_BLAS: OFF, ON, or AUTO, measured on this machine;
# docs/performance.md, "Eigen's kernels or OpenBLAS"): like the ISA, a choice of the project's own programs only,
# never pushed onto the header-only targets. The compiled libraries are built with it too (they hold the tape
# operations' products), so in the installed package dyngraph::compiled then needs OpenBLAS (dyngraphConfig.cmake
# finds it). Each program gets one BLAS thread per calling thread (cmake/programs/openblas_one_thread.cpp).
include(dyngraphEigenBlas)  # DYNGRAPH_USE_OPENBLAS
if(DYNGRAPH_USE_OPENBLAS)
  target_compile_definitions(dyngraph_warnings INTERFACE EIGEN_USE_BLAS)
  target_link_libraries(dyngraph_warnings INTERFACE BLAS::BLAS)
  add_library(dyngraph_openblas_one_thread OBJECT ${PROJECT_SOURCE_DIR}/cmake/programs/openblas_one_thread.cpp)
  target_sources(dyngraph_warnings INTERFACE  # compiled once, its object linked into every executable
    $<$<STREQUAL:$<TARGET_PROPERTY:TYPE>,EXECUTABLE>:$<TARGET_OBJECTS:dyngraph_openblas_one_thread>>)
  target_link_libraries(dyngraph_compiled PRIVATE $<INSTALL_INTERFACE:BLAS::BLAS>)
  target_link_libraries(dyngraph_progd_compiled PRIVATE $<INSTALL_INTERFACE:BLAS::BLAS>)
endif()
target_link_libraries(dyngraph_compiled PRIVATE $<BUILD_INTERFACE:dyngraph_warnings>)
target_link_libraries(dyngraph_progd_compiled PRIVATE $<BUILD_INTERFACE:dyngraph_warnings>)

# --- install + CMake package
install(TARGETS dyngraph dyngraph_forecast dyngraph_progd EXPORT dyngraphTargets)
if(DYNGRAPH_INSTALL_COMPILED)
  install(TARGETS dyngraph_compiled dyngraph_progd_compiled EXPORT dyngraphTargets)
endif()
install(DIRECTORY include/dyngraph DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY progd_reference/include/progd DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(DYNGRAPH_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/dyngraph)
install(EXPORT dyngraphTargets NAMESPACE dyngraph:: DESTINATION ${DYNGRAPH_CMAKE_DIR})
configure_package_config_file(cmake/dyngraphConfig.cmake.in
  ${PROJECT_BINARY_DIR}/dyngraphConfig.cmake INSTALL_DESTINATION ${DYNGRAPH_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/dyngraphConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${PROJECT_BINARY_DIR}/dyngraphConfig.cmake ${PROJECT_BINARY_DIR}/dyngraphConfigVersion.cmake
  cmake/dyngraphDependencies.cmake DESTINATION ${DYNGRAPH_CMAKE_DIR})

# Real data files live beside the repository (../shared/data); tests and examples read them from there.
set(DYNGRAPH_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Directory with the real data files")

if(DYNGRAPH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(DYNGRAPH_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(DYNGRAPH_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(DYNGRAPH_BUILD_PROGD)
  add_subdirectory(progd_reference)
endif()
