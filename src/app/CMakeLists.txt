# src/app: the bhlsim command line (one file per verb)
# the option parser (a verb's table: parsing, ranges, --help), a library of its own so that
# tests/app can test it without the verbs
# (part of the app layer: its staged include directory; it links no layer)
add_library(bhl_app_opts STATIC opts.c)
bhl_layer_includes(bhl_app_opts app)
add_executable(bhlsim main.c common.c net_common.c cmd_run.c cmd_check.c cmd_render.c
               cmd_serve.c cmd_replay.c cmd_drive.c cmd_joystick.c cmd_keygen.c)
target_compile_definitions(bhlsim PRIVATE BHL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# the top layer: it may include and link every layer (tools/layers.txt)
bhl_layer_includes(bhlsim app)
target_link_libraries(bhlsim PRIVATE bhl_app_opts)
foreach(u ${BHL_LAYER_USES_app})
  target_link_libraries(bhlsim PRIVATE bhl_${u})
endforeach()
set_target_properties(bhlsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
