# bridge/: real e-pucks. Protocol codecs (no I/O), links and link workers, motion and safety
# (time passed in), the e-puck emulator, the bridge node. Imports simulator's kinematics.
brids_library(brids_bridge_protocol
  SOURCES protocol/codec.cpp protocol/epuck1.cpp protocol/epuck2.cpp protocol/actuator_board.cpp
  DEPS brids_config)

brids_library(brids_bridge_link
  SOURCES link/byte_link.cpp link/robot_worker.cpp
  DEPS brids_bridge_protocol brids_kinematics Threads::Threads)

brids_library(brids_bridge_control
  SOURCES control/motion.cpp control/safety.cpp control/tracking.cpp control/geofence.cpp
  DEPS brids_bridge_protocol brids_kinematics)

brids_library(brids_epuck_emulation
  SOURCES emulator/emulated_epuck.cpp emulator/emulator_server.cpp
  DEPS brids_bridge_protocol brids_kinematics Threads::Threads)

# The emulator process is a node (it writes brids/robot_truth for the world-only simulator).
brids_library(brids_epuck_emulator_node SOURCES emulator/emulator_node.cpp
  DEPS brids_epuck_emulation brids_dds)
brids_executable(brids_epuck_emulator SOURCES emulator/emulator_main.cpp
  DEPS brids_epuck_emulator_node)

brids_test(brids_bridge_unit_tests
  SOURCES protocol/protocol_test.cpp control/control_test.cpp control/tracking_test.cpp
  DEPS brids_epuck_emulation brids_bridge_control LABEL unit)

brids_library(brids_bridge_node SOURCES node/bridge_node.cpp
  DEPS brids_bridge_link brids_bridge_control brids_dds)
brids_executable(brids_bridge SOURCES node/bridge_main.cpp DEPS brids_bridge_node)

# A benchmark program, not a test: command->motor latency, round trip, robots served at 10 Hz.
brids_executable(brids_bridge_bench SOURCES bench/bridge_bench.cpp
  DEPS brids_bridge_link brids_epuck_emulation)
