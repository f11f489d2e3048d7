# tests/fault: fault injection (docs/hardening.md, "Fault injection"); every case is a ctest
# test labelled "fault" (ctest -L fault)
set(FAULT_WORK ${CMAKE_CURRENT_BINARY_DIR}/work)

# the numeric families: every numeric leaf of the machine description, of a scenario and of a
# recorded-input CSV set to NaN, +-Inf, 0, a negative and a huge value, through bhlsim run
add_executable(fault_walk fault_walk.c)
foreach(family machine scenario csv)
  foreach(kind nan inf ninf zero negative huge)
    add_test(NAME fault_numbers_${family}_${kind}
             COMMAND fault_walk ${family} ${kind} $<TARGET_FILE:bhlsim> ${PROJECT_SOURCE_DIR}
                     ${FAULT_WORK}/numbers-${family}-${kind})
    # the machine family runs bhlsim once per numeric leaf (~50 s each): slow, so the
    # sanitizer stage of .ci/run (-LE slow) leaves it to the plain build
    if(family STREQUAL "machine")
      set(labels "fault;slow")
    else()
      set(labels "fault")
    endif()
    set_tests_properties(fault_numbers_${family}_${kind} PROPERTIES LABELS "${labels}" TIMEOUT 300)
  endforeach()
endforeach()

# allocation failure at each allocation of every create path
add_executable(fault_alloc fault_alloc.c)
target_link_libraries(fault_alloc PRIVATE bhl ${CMAKE_DL_LIBS})
target_include_directories(fault_alloc PRIVATE ${PROJECT_SOURCE_DIR}/src)
if(BHL_SANITIZE)
  # ASan owns the allocator: fail our own code's allocations through --wrap instead
  target_compile_definitions(fault_alloc PRIVATE FAULT_WRAP)
  target_link_options(fault_alloc PRIVATE
                      -Wl,--wrap=malloc,--wrap=calloc,--wrap=realloc,--wrap=free)
endif()
target_link_options(fault_alloc PRIVATE -rdynamic)
foreach(path model_load scenario_load scenario_load_csv sim_create circuit_create mech_create
             server_create mesh_load renderer_create replay_open)
  add_test(NAME fault_alloc_${path}
           COMMAND fault_alloc ${path} ${PROJECT_SOURCE_DIR} ${FAULT_WORK}/alloc-${path})
  set_tests_properties(fault_alloc_${path} PROPERTIES LABELS "fault" TIMEOUT 300
                       SKIP_RETURN_CODE 77)
endforeach()

# the named cases: the command line against damaged files, forced failures, full disks,
# signals and hostile UDP (one ctest test per case; fault_cases.sh --list names them)
add_executable(fault_tool fault_tool.c)
target_link_libraries(fault_tool PRIVATE bhl)
target_include_directories(fault_tool PRIVATE ${PROJECT_SOURCE_DIR}/src)
execute_process(COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fault_cases.sh --list
                OUTPUT_VARIABLE FAULT_CASES OUTPUT_STRIP_TRAILING_WHITESPACE)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/fault_cases.sh)
string(REPLACE "\n" ";" FAULT_CASES "${FAULT_CASES}")
foreach(case ${FAULT_CASES})
  add_test(NAME fault_${case}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/fault_cases.sh ${case} $<TARGET_FILE:bhlsim>
                   $<TARGET_FILE:fault_tool> ${PROJECT_SOURCE_DIR} ${FAULT_WORK}/${case})
  set_tests_properties(fault_${case} PROPERTIES LABELS "fault" TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()
# the watchdog case times silence in wall time on a paced server: alone, it is not starved
set_tests_properties(fault_udp_silence PROPERTIES RUN_SERIAL TRUE)

# sanitizer builds: Mesa's own OSMesa leaks (tests/render/lsan.supp says which) are not ours
if(BHL_SANITIZE)
  get_property(fault_tests DIRECTORY PROPERTY TESTS)
  set_tests_properties(${fault_tests} PROPERTIES ENVIRONMENT
                       "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/render/lsan.supp:print_suppressions=0")
endif()
