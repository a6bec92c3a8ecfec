# The bridge against the e-puck emulator over real ptys / loopback TCP; DDS domains 150..153
# (154..159: tests/integration/emulated_real).
brids_test(brids_bridge_integration_tests
  SOURCES bridge_pty_test.cpp
  DEPS brids_bridge_link brids_epuck_emulation brids_dds LABEL integration TIMEOUT 120)
add_dependencies(brids_bridge_integration_tests brids_bridge)
