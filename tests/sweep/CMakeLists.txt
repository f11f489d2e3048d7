# tests/sweep: bhlsim sweep (label sweep): the sweep file and its cases, bad sweep files, a local
# sweep against direct runs, resuming after kills, failing cases, and a real single-node Slurm
bhl_test(test_sweep_spec SOURCES test_sweep_spec.c LABELS "sweep;unit")
target_link_libraries(test_sweep_spec PRIVATE bhl_sweep)
add_test(NAME test_sweep_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_cli.sh
         $<TARGET_FILE:bhlsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(test_sweep_cli PROPERTIES LABELS "sweep;bad-input;app" TIMEOUT 300)
add_test(NAME test_sweep_local COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_local.sh
         $<TARGET_FILE:bhlsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(test_sweep_local PROPERTIES LABELS "sweep;app" TIMEOUT 600)
# a Slurm cluster of this machine alone (root; slurm-wlm and munge): skipped when it cannot be had
add_test(NAME test_sweep_slurm COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_sweep_slurm.sh
         $<TARGET_FILE:bhlsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(test_sweep_slurm PROPERTIES LABELS "sweep;app" TIMEOUT 900
                     SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
# sanitizer builds: Mesa's own OSMesa leaks (tests/render/lsan.supp says which) are not ours
if(BHL_SANITIZE)
  set_tests_properties(test_sweep_cli test_sweep_local test_sweep_slurm PROPERTIES ENVIRONMENT
                       "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/render/lsan.supp:print_suppressions=0")
  # the Slurm test's sanitised run is a minute of waiting for the scheduler (its runs are the
  # local test's); .ci/run's sanitizer stage (-LE slow) leaves it out, ctest -L sweep runs it
  set_tests_properties(test_sweep_slurm PROPERTIES LABELS "sweep;app;slow")
endif()
