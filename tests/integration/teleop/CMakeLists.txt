# tests/integration/teleop: the formation demo (on the free-running simulator, and through the
# bridge to 10 e-puck emulators) and teleop (on a real pty), real processes on loopback;
# domain ids 20..24 (20..39 reserved).
brids_test(brids_teleop_integration_tests SOURCES teleop_formation_test.cpp
  DEPS brids_lockstep_support brids_formation_control brids_teleop_console util
  LABEL integration TIMEOUT 200)
add_dependencies(brids_teleop_integration_tests
  brids_simulator brids_agent brids_coordinator brids_formation brids_teleop
  brids_launch brids_bridge brids_epuck_emulator)
