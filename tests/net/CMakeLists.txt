# tests/net: protocol, lever mapping, server state machine, recordings, metrics, live loopback
bhl_test(test_net_protocol SOURCES test_net_protocol.c LABELS net unit)
bhl_test(test_net_lever SOURCES test_net_lever.c LABELS net unit bad-input)
bhl_test(test_net_core SOURCES test_net_core.c LABELS net unit)
