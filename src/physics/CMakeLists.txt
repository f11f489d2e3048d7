# src/physics: sources of the bhl library
