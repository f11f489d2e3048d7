# tests/physics
# mechanism (ODE) tests: synthetic linkages with closed-form kinematics (mech_synth.c)
bhl_test(test_mech_pendulum SOURCES test_mech_pendulum.c mech_synth.c LABELS physics)
bhl_test(test_mech_statics SOURCES test_mech_statics.c mech_synth.c LABELS physics)
bhl_test(test_mech_dynamics SOURCES test_mech_dynamics.c mech_synth.c LABELS physics)
bhl_test(test_mech_cylinder SOURCES test_mech_cylinder.c mech_synth.c LABELS physics)
bhl_test(test_mech_state SOURCES test_mech_state.c mech_synth.c LABELS physics)
bhl_test(test_mech_hmk SOURCES test_mech_hmk.c LABELS physics)
