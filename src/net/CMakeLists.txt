# src/net: sources of the bhl library
