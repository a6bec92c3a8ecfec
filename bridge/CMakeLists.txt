# bridge/: real e-pucks. Protocol codecs (no I/O), links and link workers, motion and safety
# (time passed in), the e-puck emulator, the bridge node. Imports simulator's kinematics.
brids_library(brids_bridge_protocol
  SOURCES protocol/codec.cpp protocol/epuck1.cpp protocol/epuck2.cpp protocol/actuator_board.cpp
  DEPS brids_config)

brids_library(brids_epuck_emulation
  SOURCES emulator/emulated_epuck.cpp
  DEPS brids_bridge_protocol brids_kinematics)

brids_test(brids_bridge_unit_tests
  SOURCES protocol/protocol_test.cpp
  DEPS brids_epuck_emulation LABEL unit)
