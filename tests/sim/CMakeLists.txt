# tests/sim: the co-simulation against the thesis, determinism, outputs
bhl_test(test_validation SOURCES test_validation.c LABELS "physics;scenario")
