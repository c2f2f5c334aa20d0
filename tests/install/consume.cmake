# cmake -P script: install the build tree into WORK_DIR/prefix, configure + build examples/consumer against
# it in WORK_DIR/consumer (find_package), then again with dyngraph as a subdirectory (add_subdirectory) in
# WORK_DIR/subproject; run both consumers, and fail on any step that fails. Both consumers are built as
# CONSUMER_BUILD_TYPE with CONSUMER_CXX_FLAGS for every configuration (the suite's own build type and flags); the
# ProgD consumer only if CONSUMER_WITH_PROGD.
file(REMOVE_RECURSE ${WORK_DIR})
string(TOUPPER "${CONSUMER_BUILD_TYPE}" consumer_config)
set(consumer_settings -G ${GENERATOR} -DCMAKE_BUILD_TYPE=${CONSUMER_BUILD_TYPE}
  "-DCMAKE_CXX_FLAGS_${consumer_config}=${CONSUMER_CXX_FLAGS}"
  "-DCMAKE_EXE_LINKER_FLAGS=${CONSUMER_CXX_FLAGS}")
function(run_step what)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${what} failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()
run_step("install" ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
if(NOT EXISTS ${WORK_DIR}/prefix/lib/cmake/dyngraph/dyngraphConfigVersion.cmake)
  message(FATAL_ERROR "install did not produce dyngraphConfigVersion.cmake")
endif()
run_step("configure consumer" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer -B ${WORK_DIR}/consumer
  ${consumer_settings} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCONSUMER_WITH_PROGD=${CONSUMER_WITH_PROGD})
run_step("build consumer" ${CMAKE_COMMAND} --build ${WORK_DIR}/consumer)
run_step("run consumer" ${WORK_DIR}/consumer/consumer)
if(NOT step_output MATCHES "consumer ok")
  message(FATAL_ERROR "consumer ran but did not report success:\n${step_output}")
endif()
message(STATUS "find_package: ${step_output}")
if(CONSUMER_WITH_PROGD)
  run_step("run the ProgD consumer" ${WORK_DIR}/consumer/consumer_progd)
  if(NOT step_output MATCHES "progd consumer ok")
    message(FATAL_ERROR "the ProgD consumer ran but did not report success:\n${step_output}")
  endif()
  message(STATUS "find_package (progd): ${step_output}")
endif()

run_step("configure consumer with add_subdirectory" ${CMAKE_COMMAND} -S ${SOURCE_DIR}/examples/consumer
  -B ${WORK_DIR}/subproject ${consumer_settings} -DDYNGRAPH_SOURCE_DIR=${SOURCE_DIR} -DCONSUMER_WITH_PROGD=OFF)
if(EXISTS ${WORK_DIR}/subproject/dyngraph/tests)
  message(FATAL_ERROR "as a subproject, dyngraph must not build its tests")
endif()
run_step("build consumer with add_subdirectory" ${CMAKE_COMMAND} --build ${WORK_DIR}/subproject)
run_step("run consumer built with add_subdirectory" ${WORK_DIR}/subproject/consumer)
if(NOT step_output MATCHES "consumer ok")
  message(FATAL_ERROR "consumer (add_subdirectory) ran but did not report success:\n${step_output}")
endif()
message(STATUS "add_subdirectory: ${step_output}")
