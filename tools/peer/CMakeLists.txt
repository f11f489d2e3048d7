# tools/peer: bhlsim against MuJoCo, side by side (docs/performance.md).  Built only when
# libmujoco-dev is installed (tools/setup.sh --peer); the product never links MuJoCo.
add_library(bhl_peer STATIC peer_mjcf.c peer_history.c peer_mujoco.c peer_replay.c peer_rss.c)
target_include_directories(bhl_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_include_directories(bhl_peer SYSTEM PRIVATE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(bhl_peer PUBLIC bhl ${MUJOCO_LIBRARY} Threads::Threads m)

# MuJoCo's renderer on OSMesa: only bench_peer links it
add_library(bhl_peer_gl STATIC peer_gl.c)
target_include_directories(bhl_peer_gl SYSTEM PRIVATE ${MUJOCO_INCLUDE_DIR})
target_link_libraries(bhl_peer_gl PUBLIC bhl_peer PkgConfig::OSMESA)

add_executable(bench_peer bench_peer.c)
target_link_libraries(bench_peer PRIVATE bhl_peer_gl)
# one replay alone in its process, for its peak memory (no GL linked)
add_executable(peer_mem peer_mem.c)
target_link_libraries(peer_mem PRIVATE bhl_peer)

# the MJCF generator: body count, total mass, a static hold, pin loads against our statics
add_executable(test_peer test_peer.c)
target_link_libraries(test_peer PRIVATE bhl_peer)
add_test(NAME peer_mjcf COMMAND test_peer ${PROJECT_SOURCE_DIR}/assets/machines/hmk102b.json
         ${CMAKE_CURRENT_BINARY_DIR}/test_peer_out)
set_tests_properties(peer_mjcf PROPERTIES LABELS peer)
