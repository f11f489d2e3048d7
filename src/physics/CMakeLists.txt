# src/physics: sources of the bhl library
target_sources(bhl PRIVATE mech.c)
target_sources(bhl PRIVATE kin.c massprops.c)
