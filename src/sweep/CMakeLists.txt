# src/sweep: bhlsim sweep: the sweep file and its cases, the output directory, the local and
# Slurm executors, the database (store.c: the only SQLite user), plots. A layer of its own
# (tools/layers.txt) that uses common only (JSON, hashes, atomic files, output safety, plots):
# it runs the simulation only through the bhlsim binary, so it links nothing of the simulation.
bhl_layer(sweep spec.c dir.c exec.c slurm.c store.c report.c)
target_link_libraries(bhl_sweep PRIVATE PkgConfig::SQLITE3)
