# ctest script (tests/train/mpi/mpi.cmake): MPIRUN (a list: mpirun and its flags up to the rank count), PROGRAM
# (test_mpi_fit), WORK_DIR.
#   1. 2 ranks train run "killed"; rank 1 kills itself in step 8: the job must end within the timeout, non-zero, with
#      messages naming the dead rank (mpirun) and the step (the surviving rank's note).
#   2. Resuming "killed" with 2 ranks from its last checkpoint (step 6) ends equal, bit for bit, to run "whole",
#      trained by 2 ranks without interruption.
#   3. A copy of the step-12 run resumed with 1 rank for more steps says that the data order changed.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})

function(run_job expect_success out_var)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err TIMEOUT 60)
  set(text "${out}${err}")
  if(rc MATCHES "timeout" OR rc MATCHES "Process terminated due to timeout")
    message(FATAL_ERROR "did not end within 60 s: ${ARGN}\n${text}")
  endif()
  if(expect_success AND NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${text}")
  elseif(NOT expect_success AND rc EQUAL 0)
    message(FATAL_ERROR "succeeded although a rank was killed: ${ARGN}\n${text}")
  endif()
  set(${out_var} "${text}" PARENT_SCOPE)
endfunction()

function(expect_in text pattern what)
  string(REGEX MATCH "${pattern}" found "${text}")
  if(NOT found)
    message(FATAL_ERROR "expected ${what} (/${pattern}/) in:\n${text}")
  endif()
endfunction()

run_job(FALSE killed ${MPIRUN} 2 ${PROGRAM} train ${WORK_DIR}/killed 21)
expect_in("${killed}" "rank 1[^\n]*(signal 9|Killed)" "the launcher naming the killed rank")
expect_in("${killed}" "rank 0: ended by the launcher during step 8" "the surviving rank naming the step")

run_job(TRUE resumed ${MPIRUN} 2 ${PROGRAM} train ${WORK_DIR}/killed)
expect_in("${resumed}" "resuming [^\n]* at step 6" "the resume from the checkpoint of step 6")
run_job(TRUE whole ${MPIRUN} 2 ${PROGRAM} train ${WORK_DIR}/whole)
run_job(TRUE compared ${PROGRAM} compare ${WORK_DIR}/killed ${WORK_DIR}/whole)
message(STATUS "${compared}")

file(COPY ${WORK_DIR}/whole/ DESTINATION ${WORK_DIR}/one_rank)
run_job(TRUE one_rank ${MPIRUN} 1 ${PROGRAM} train ${WORK_DIR}/one_rank 0 15)
expect_in("${one_rank}" "the data order changed: the checkpoint was written by 2 rank\\(s\\), this run has 1"
          "the changed-rank-count note")
expect_in("${one_rank}" "trained to step 15" "the resumed run with 1 rank")
