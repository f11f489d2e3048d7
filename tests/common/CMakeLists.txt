# tests/common: helpers shared by test programs
add_library(bhl_testlib STATIC cases.c)
target_include_directories(bhl_testlib PUBLIC ${PROJECT_SOURCE_DIR}/tests
                           PRIVATE ${PROJECT_SOURCE_DIR}/tests/common)
