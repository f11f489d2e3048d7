# tools: benchmarks, generators, designers (each target is a small C program)
function(bhl_tool name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bhl)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
endfunction()

bhl_tool(bench_circuit bench_circuit.c)
bhl_tool(bench_render bench_render.c synth/render_synth.c)
target_include_directories(bench_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/synth)

# mechanism: mesh generator and kinematics designer
bhl_tool(meshgen meshgen.c)
bhl_tool(bench_run bench_run.c)
bhl_tool(kinematics kinematics.c)
bhl_tool(bench_mech bench_mech.c)

# net: real-time behaviour of the UDP server (fake or real machine)
bhl_tool(bench_serve bench_serve.c)
# what authentication costs per datagram and per server step
bhl_tool(bench_mac bench_mac.c)
bhl_tool(validate validate.c validate_feel.c validate_cushion.c)
bhl_tool(soak soak.c)
