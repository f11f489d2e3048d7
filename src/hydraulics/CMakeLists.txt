# src/hydraulics: component laws and the loader circuit (CVODES behind integrator.c)
target_sources(bhl PRIVATE fluid.c orifice.c pump.c engine.c line.c cylinder.c circuit.c
               integrator.c hbench.c steady.c)
