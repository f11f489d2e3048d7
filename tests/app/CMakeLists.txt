# tests/app: the bhlsim command line as a user meets it
add_test(NAME test_cli COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_cli.sh $<TARGET_FILE:bhlsim>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(test_cli PROPERTIES LABELS "app;bad-input" TIMEOUT 120)
add_test(NAME test_session COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_session.sh
         $<TARGET_FILE:bhlsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(test_session PROPERTIES LABELS "app;net" TIMEOUT 120 RUN_SERIAL TRUE)
bhl_test(test_checkpoint_button SOURCES test_checkpoint_button.c LABELS "app;net"
         ARGS $<TARGET_FILE:bhlsim>)
set_tests_properties(test_checkpoint_button PROPERTIES RUN_SERIAL TRUE TIMEOUT 120)
add_test(NAME test_auth COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/test_auth.sh $<TARGET_FILE:bhlsim>
         ${PROJECT_SOURCE_DIR})
set_tests_properties(test_auth PROPERTIES LABELS "app;net;bad-input" TIMEOUT 120 RUN_SERIAL TRUE)
# the keyboard bridge puts its terminal back on every way out (a pty, a job-control shell)
bhl_test(test_keyboard_tty SOURCES test_keyboard_tty.c LABELS "app;safety"
         ARGS $<TARGET_FILE:bhlsim>)
set_tests_properties(test_keyboard_tty PROPERTIES TIMEOUT 120)
# the option parser: every kind of value, the refusals, --help from the same table; the
# verbs' ranges against the scenario format's
bhl_test(test_opts SOURCES test_opts.c LABELS "app;unit;bad-input" ARGS $<TARGET_FILE:bhlsim>)
target_link_libraries(test_opts PRIVATE bhl_app_opts)
