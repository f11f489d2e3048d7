# tools: benchmarks, generators, designers
