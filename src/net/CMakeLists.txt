# src/net: the UDP protocol, the real-time server, recordings, operator metrics
target_sources(bhl PRIVATE protocol.c lever.c core.c stats.c recording.c metrics.c fake.c
               server.c client.c machine_sim.c)
