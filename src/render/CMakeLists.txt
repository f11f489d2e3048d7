# src/render: sources of the bhl library
