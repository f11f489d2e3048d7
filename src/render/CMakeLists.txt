# src/render: sources of the bhl library
target_sources(bhl PRIVATE mesh_import.c)
