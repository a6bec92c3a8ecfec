# The "emulated real" deployment (deploy/config/emulated_real.pbtxt) over real processes
# (brids_launch, the emulators, the bridge, the world-only simulator, the tracker, the agents,
# the coordinator), loopback-only, domain ids 154..157. RUN_SERIAL: the watchdog test's budget
# (timeout + 100 ms; measured 1.00-1.02 s of 1.1 s) is a real-time one.
brids_test(brids_emulated_real_tests SOURCES emulated_real_test.cpp
  DEPS brids_lockstep_support LABEL integration TIMEOUT 200 RUN_SERIAL)
add_dependencies(brids_emulated_real_tests brids_launch brids_agent brids_simulator
  brids_coordinator brids_tracker brids_bridge brids_epuck_emulator)
