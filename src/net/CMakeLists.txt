# src/net: the UDP protocol, the real-time server, recordings, operator metrics
target_sources(bhl PRIVATE protocol.c lever.c core.c stats.c client.c)
