# The bridge against the e-puck emulator over real ptys / loopback TCP; DDS domains 150..153
# (154..159: tests/integration/emulated_real).
brids_test(brids_bridge_integration_tests
  SOURCES bridge_pty_test.cpp
  DEPS brids_bridge_link brids_epuck_emulation brids_dds LABEL integration TIMEOUT 120)
add_dependencies(brids_bridge_integration_tests brids_bridge)
# The bridge's safety checks against faults from a stand-in pose source (frozen, stale, future,
# outside the arena), the brids_bridge process on a pty emulator, and the world-only simulator
# dropping a gone emulator's robot; DDS domains 114..117. RUN_SERIAL: stop-time budgets are
# real-time ones, and the last two tests share domain 117.
brids_test(brids_bridge_safety_tests SOURCES bridge_safety_test.cpp
  DEPS brids_epuck_emulation brids_lockstep_support LABEL integration TIMEOUT 180 RUN_SERIAL)
add_dependencies(brids_bridge_safety_tests brids_bridge brids_simulator)
