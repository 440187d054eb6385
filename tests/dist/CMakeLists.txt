# test_dist runs under mpirun on 2 ranks (oversubscribed: the CI machine may have fewer cores),
# and once more as a single process; the abort test checks that a failing rank ends the job.
set(nasrl_mpirun ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe)
execute_process(COMMAND id -u OUTPUT_VARIABLE nasrl_uid OUTPUT_STRIP_TRAILING_WHITESPACE)
if(nasrl_uid STREQUAL "0")
  list(APPEND nasrl_mpirun --allow-run-as-root)
endif()

# A Catch2 filter of negations alone would include hidden tests: exclude the abort test by name.
set(nasrl_dist_filter "~[.abort]${nasrl_test_filter}")
add_test(NAME dist_2_ranks COMMAND ${nasrl_mpirun} $<TARGET_FILE:test_dist> ${nasrl_dist_filter})
add_test(NAME dist_1_rank COMMAND test_dist ${nasrl_dist_filter})
# Passes when the job exits non-zero and printed the failing rank's message.
add_test(NAME dist_abort
         COMMAND sh -c "\"$0\" \"$@\" > dist_abort.log 2>&1; status=$?; cat dist_abort.log; \
test $status -ne 0 && grep -q 'rank 1 of 2 failed: deliberate failure for the test' dist_abort.log"
                 ${nasrl_mpirun} $<TARGET_FILE:test_dist> "[.abort]")
# Open MPI's plugins leak at exit (unloaded before LeakSanitizer runs, so no suppression file can
# name them): the sanitizer CI keeps ASan's other checks but not leak detection for these tests.
set_tests_properties(dist_2_ranks dist_1_rank dist_abort PROPERTIES TIMEOUT 600
                     WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
                     ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
