# tests/integration/teleop: the formation demo and teleop (on a real pty) on the free-running
# simulator, real processes on loopback; domain ids 20..23 (20..39 reserved).
brids_test(brids_teleop_integration_tests SOURCES teleop_formation_test.cpp
  DEPS brids_lockstep_support brids_formation_control brids_teleop_console util
  LABEL integration TIMEOUT 200)
add_dependencies(brids_teleop_integration_tests
  brids_simulator brids_agent brids_coordinator brids_formation brids_teleop)
