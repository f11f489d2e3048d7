# tools/peer: bhlsim against MuJoCo, side by side (docs/performance.md).  Built only when
# libmujoco-dev is installed (tools/setup.sh --peer); the product never links MuJoCo.
add_library(bhl_peer STATIC peer_mjcf.c peer_history.c peer_mujoco.c)
target_include_directories(bhl_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(bhl_peer SYSTEM PRIVATE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(bhl_peer PUBLIC bhl ${MUJOCO_LIBRARY} PkgConfig::OSMESA Threads::Threads m)

add_executable(bench_peer bench_peer.c)
target_link_libraries(bench_peer PRIVATE bhl_peer)

# the MJCF generator: body count, total mass, a static hold, pin loads against our statics
add_executable(test_peer test_peer.c)
target_link_libraries(test_peer PRIVATE bhl_peer)
add_test(NAME peer_mjcf COMMAND test_peer ${PROJECT_SOURCE_DIR}/assets/machines/hmk102b.json
         ${CMAKE_CURRENT_BINARY_DIR}/test_peer_out)
set_tests_properties(peer_mjcf PROPERTIES LABELS peer)
