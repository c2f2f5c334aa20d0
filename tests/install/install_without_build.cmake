# cmake -P script: the README's install-only path. Configure SOURCE_DIR without the tests, examples, benchmarks and
# progd in WORK_DIR/build, install it into WORK_DIR/prefix without building anything, then configure a consumer
# of the package: the header-only targets must load (every file the package names is installed), the compiled
# libraries must be absent. Fails on any step that fails.
file(REMOVE_RECURSE ${WORK_DIR})
function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
endfunction()
run_step("configure" ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -G ${GENERATOR}
  -DCMAKE_BUILD_TYPE=Release -DDYNGRAPH_BUILD_TESTS=OFF -DDYNGRAPH_BUILD_EXAMPLES=OFF
  -DDYNGRAPH_BUILD_BENCHMARKS=OFF -DDYNGRAPH_BUILD_PROGD=OFF)
run_step("install without a build" ${CMAKE_COMMAND} --install ${WORK_DIR}/build --prefix ${WORK_DIR}/prefix)
file(WRITE ${WORK_DIR}/consumer/CMakeLists.txt [=[
cmake_minimum_required(VERSION 3.22)
project(header_only_consumer LANGUAGES CXX)
find_package(dyngraph CONFIG REQUIRED)
foreach(target dyngraph::dyngraph dyngraph::forecast dyngraph::progd)
  if(NOT TARGET ${target})
    message(FATAL_ERROR "the installed package has no ${target}")
  endif()
endforeach()
foreach(target dyngraph::compiled dyngraph::progd_compiled)
  if(TARGET ${target})
    message(FATAL_ERROR "${target} was installed without being built")
  endif()
endforeach()
]=])
run_step("configure the consumer" ${CMAKE_COMMAND} -S ${WORK_DIR}/consumer -B ${WORK_DIR}/consumer/build
  -G ${GENERATOR} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
