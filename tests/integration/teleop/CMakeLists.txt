# tests/integration/teleop: the formation demo (on the free-running simulator, and through the
# bridge to 10 e-puck emulators) and teleop (on a real pty), real processes on loopback;
# domain ids 20..24 (20..39 reserved). RUN_SERIAL: 10 robots' worth of processes whose safety
# margins (the clearance, through the bridge: 115 mm of 100 alone) depend on their control loops
# keeping time; beside another multi-process test on 2 cores they came to 46 mm.
brids_test(brids_teleop_integration_tests SOURCES teleop_formation_test.cpp
  DEPS brids_lockstep_support brids_formation_control brids_teleop_console util
  LABEL integration TIMEOUT 200 RUN_SERIAL)
add_dependencies(brids_teleop_integration_tests
  brids_simulator brids_agent brids_coordinator brids_formation brids_teleop
  brids_launch brids_bridge brids_epuck_emulator)
